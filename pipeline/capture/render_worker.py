"""Stereo snapshots from a View, in this process or in two others.

With two cores, each eye renders (and its image is encoded) in a worker process of its own
while the main process steps the physics to the next samples and writes the recording: the
main process's share (physics and writing) is about a third of the work, so three processes
keep both cores busy. A snapshot depends only on the state it is given, so the workers change
the speed and never the bytes.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from multiprocessing.connection import Connection

import cv2
import numpy as np

try:
    from numpy.lib.array_utils import byte_bounds
except ImportError:  # numpy < 2
    from numpy import byte_bounds

from pipeline.simulation.cameras import EYES
from pipeline.simulation.scene import SceneConfig, View


def _bgr(rgb: np.ndarray) -> np.ndarray:
    """OpenCV's BGR copy of an RGB image. The renderer's (View.look) is a view of an RGBA buffer:
    converting from that buffer takes one pass, against a strided copy (30x slower)."""
    h, w, c = rgb.shape
    if rgb.dtype == np.uint8 and c == 3 and rgb.strides == (4 * w, 4, 1) and isinstance(rgb.base, np.ndarray):
        start = rgb.__array_interface__["data"][0]
        low, high = byte_bounds(rgb.base)
        if low <= start and start + 4 * w * h <= high:  # the pixels' fourth bytes are in the buffer too
            rgba = np.lib.stride_tricks.as_strided(rgb, shape=(h, w, 4), strides=rgb.strides, writeable=False)
            return cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGR)
    return np.ascontiguousarray(rgb[:, :, ::-1])


def encode(rgb: np.ndarray, fmt: str, quality: int) -> bytes:
    bgr = _bgr(rgb)
    if fmt == "png":
        ok, buf = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 3])
    else:
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RuntimeError(f"could not encode an image as {fmt}")
    return buf.tobytes()


class _Duplex:
    """Two one-way pipes as one connection."""

    def __init__(self, rx: Connection, tx: Connection):
        self.rx, self.tx = rx, tx

    def recv(self):
        return self.rx.recv()

    def send(self, obj) -> None:
        self.tx.send(obj)

    def close(self) -> None:
        self.rx.close()
        self.tx.close()


def snapshot(view: View, joints, keys, fmt: str, quality: int, eyes=EYES, ground_truth: bool = True) -> dict:
    """The images of ``eyes`` (encoded), their hand pixels and, if asked, the ground truth;
    ``seconds``: the time spent rendering and encoding them (summed over the eyes)."""
    view.set_state(joints, keys)
    out = {"ground_truth": view.ground_truth()} if ground_truth else {}
    render = encoding = 0.0
    for eye in eyes:
        t0 = time.perf_counter()
        rgb, hand_px, visible = view.look(eye)
        t1 = time.perf_counter()
        out[eye] = {"data": encode(rgb, fmt, quality), "hand_pixels": hand_px, "visible": visible}
        render += t1 - t0
        encoding += time.perf_counter() - t1
    out["seconds"] = {"render": render, "encode": encoding}
    return out


def _merge(shots) -> dict:
    out = {}
    for shot in shots:
        for k, v in shot.items():
            if k != "seconds":
                out[k] = v
    out["seconds"] = {k: sum(s["seconds"][k] for s in shots) for k in ("render", "encode")}
    return out


class InlineRenderer:
    """Renders when asked, in this process."""

    ahead = 0  # snapshots submitted before the first result is asked for

    def __init__(self, config: SceneConfig, fmt: str, quality: int):
        self.view = View(config)
        self.fmt, self.quality = fmt, quality
        self._pending = []

    @property
    def eyes(self):
        return self.view.eyes

    def submit(self, joints, keys) -> None:
        self._pending.append(snapshot(self.view, joints, keys, self.fmt, self.quality))

    def result(self) -> dict:
        return self._pending.pop(0)

    def close(self) -> None:
        self.view.close()


def _serve(conn) -> None:
    config, fmt, quality, eyes, ground_truth = conn.recv()
    view = View(config)
    conn.send(view.eyes)
    while True:
        job = conn.recv()
        if job is None:
            break
        conn.send(snapshot(view, job[0], job[1], fmt, quality, eyes=eyes, ground_truth=ground_truth))
    view.close()
    conn.close()


class _Worker:
    """One render worker: a fresh interpreter (``python -m pipeline.capture.render_worker``),
    not a fork: a forked PyBullet client would share the parent's state, and
    multiprocessing's spawn would re-run the caller's main script."""

    def __init__(self, setup):
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "pipeline.capture.render_worker", str(to_child_r), str(from_child_w), str(os.getpid())],
            pass_fds=(to_child_r, from_child_w), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
        os.close(to_child_r)
        os.close(from_child_w)
        self.tx = Connection(to_child_w, readable=False)
        self.rx = Connection(from_child_r, writable=False)
        self.tx.send(setup)

    def recv(self):
        if not self.rx.poll(120):
            raise RuntimeError("render worker did not answer")
        try:
            return self.rx.recv()
        except EOFError:
            raise RuntimeError(f"render worker exited (code {self.proc.poll()})") from None

    def send(self, obj) -> None:
        try:
            self.tx.send(obj)
        except (BrokenPipeError, OSError):
            raise RuntimeError(f"render worker exited (code {self.proc.poll()})") from None

    def close(self) -> None:
        try:
            self.tx.send(None)
        except (BrokenPipeError, OSError):
            pass
        self.tx.close()
        self.rx.close()  # results not read (a capture stopped early): the worker's send fails, and it exits
        try:  # it exits at once on None; a capture interrupted mid-frame does not wait for it
            self.proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


class ParallelRenderer:
    """Each eye renders in a worker process of its own (the left one's also computes the
    ground truth), up to ``ahead + 1`` snapshots in flight: the main process submits a
    sample's state, steps the physics to the next one, submits it, and only then takes the
    first sample's images."""

    ahead = 1

    def __init__(self, config: SceneConfig, fmt: str, quality: int):
        """Starts the workers; ``eyes`` waits for them to be ready (the caller builds its own
        scene meanwhile)."""
        self._workers = []
        self._eyes = None
        try:
            for eyes, ground_truth in ((("left",), True), (("right",), False)):
                self._workers.append(_Worker((config, fmt, quality, eyes, ground_truth)))
        except BaseException:
            self.close()
            raise

    @property
    def eyes(self):
        if self._eyes is None:
            seen = [w.recv() for w in self._workers]
            if any(not np.allclose(seen[1][n].position, seen[0][n].position) for n in EYES):
                raise RuntimeError("the render workers' eyes differ")
            self._eyes = seen[0]
        return self._eyes

    def submit(self, joints, keys) -> None:
        job = (list(joints), list(keys))
        for w in self._workers:
            w.send(job)

    def result(self) -> dict:
        return _merge([w.recv() for w in self._workers])

    def close(self) -> None:
        for w in self._workers:
            w.close()


def make_renderer(config: SceneConfig, fmt: str, quality: int, parallel: bool):
    return (ParallelRenderer if parallel else InlineRenderer)(config, fmt, quality)


if __name__ == "__main__":
    from pipeline.workers import die_with_parent

    import signal

    die_with_parent(int(sys.argv[3]))  # a capture killed leaves no renderer behind
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the group: the capture closes us
    _serve_fds = (int(sys.argv[1]), int(sys.argv[2]))
    try:
        _serve(_Duplex(Connection(_serve_fds[0], writable=False), Connection(_serve_fds[1], readable=False)))
    except (EOFError, BrokenPipeError):  # the parent closed the pipe or died: nothing to report
        sys.exit(1)
