"""Stereo snapshots from a View, in this process or in a second one.

With two cores, the eyes render (and their images are encoded) in a worker process while the
main process steps the physics to the next sample. A snapshot depends only on the state it
is given, so the worker changes the speed and never the bytes.
"""

from __future__ import annotations

import os
import subprocess
import sys
from multiprocessing.connection import Connection

import cv2
import numpy as np

from pipeline.simulation.cameras import EYES
from pipeline.simulation.scene import SceneConfig, View


def encode(rgb: np.ndarray, fmt: str, quality: int) -> bytes:
    bgr = np.ascontiguousarray(rgb[:, :, ::-1])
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


def snapshot(view: View, joints, keys, fmt: str, quality: int, eyes=EYES) -> dict:
    view.set_state(joints, keys)
    out = {"ground_truth": view.ground_truth()}
    for eye in eyes:
        rgb, hand_px, visible = view.look(eye)
        out[eye] = {"data": encode(rgb, fmt, quality), "hand_pixels": hand_px, "visible": visible}
    return out


class InlineRenderer:
    """Renders when asked, in this process."""

    def __init__(self, config: SceneConfig, fmt: str, quality: int):
        self.view = View(config)
        self.fmt, self.quality = fmt, quality
        self._pending = None

    @property
    def eyes(self):
        return self.view.eyes

    def submit(self, joints, keys) -> None:
        self._pending = snapshot(self.view, joints, keys, self.fmt, self.quality)

    def result(self) -> dict:
        out, self._pending = self._pending, None
        return out

    def close(self) -> None:
        self.view.close()


def _serve(conn) -> None:
    config, fmt, quality = conn.recv()
    view = View(config)
    conn.send(view.eyes)
    while True:
        job = conn.recv()
        if job is None:
            break
        conn.send(snapshot(view, job[0], job[1], fmt, quality, eyes=("right",)))
    view.close()
    conn.close()


class ParallelRenderer:
    """The right eye renders in a worker process while this one renders the left eye, then
    steps the physics; one snapshot in flight at a time.

    The worker is a fresh interpreter (``python -m pipeline.capture.render_worker``), not a
    fork: a forked PyBullet client would share the parent's state, and multiprocessing's
    spawn would re-run the caller's main script.
    """

    def __init__(self, config: SceneConfig, fmt: str, quality: int):
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "pipeline.capture.render_worker", str(to_child_r), str(from_child_w), str(os.getpid())],
            pass_fds=(to_child_r, from_child_w), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
        os.close(to_child_r)
        os.close(from_child_w)
        self._send = Connection(to_child_w, readable=False)
        self._recv_conn = Connection(from_child_r, writable=False)
        self._send.send((config, fmt, quality))
        self.view = View(config)
        self.fmt, self.quality = fmt, quality
        self.eyes = self.view.eyes
        remote = self._recv()
        if any(not np.allclose(remote[n].position, self.eyes[n].position) for n in EYES):
            raise RuntimeError("render worker's eyes differ from this process's")
        self._local = None

    def _recv(self):
        if not self._recv_conn.poll(120):
            raise RuntimeError("render worker did not answer")
        try:
            return self._recv_conn.recv()
        except EOFError:
            raise RuntimeError(f"render worker exited (code {self._proc.poll()})") from None

    def submit(self, joints, keys) -> None:
        self._send.send((list(joints), list(keys)))
        self._local = snapshot(self.view, joints, keys, self.fmt, self.quality, eyes=("left",))

    def result(self) -> dict:
        out, self._local = self._local, None
        out["right"] = self._recv()["right"]
        return out

    def close(self) -> None:
        try:
            self._send.send(None)
        except (BrokenPipeError, OSError):
            pass
        try:  # it exits at once on None; a capture interrupted mid-frame does not wait for it
            self._proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._send.close()
        self._recv_conn.close()
        self.view.close()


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
