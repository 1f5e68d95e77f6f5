"""Capture speed: stereo samples per second, and where the time goes.

    .venv/bin/python benchmarks/capture_speed.py [--samples 300]

(From a second checkout, such as a git worktree, add PYTHONPATH=.: Python puts the script's
directory on sys.path, not the current one, and would measure the installed `pipeline`.)

Runs the babble capture (default params otherwise) with the eyes rendered in this process and
with each eye in a worker process of its own, and prints the rate; per sample the main
process's time stepping the physics, writing the recording and on images (rendering them
itself, or waiting for the workers); per image the time rendering and encoding it; and the
CPU time of every process per sample, which the machine's other users change less than the
rate. Also times one TinyRenderer image (left eye, start pose) of the full robot, of the render
model (the links the eyes can see), of the render model without its shapes out of the eye's
view, and of the robot laid over the still keyboard (scene.StillKeyboard); one PNG encoding at
each compression level; and the writing of the frames a viewer needs per sample (/tf: every
URDF link and the eyes; /joint_states).
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from pipeline.capture import mcap_io
from pipeline.capture.config import from_dict
from pipeline.capture.record import MEASURED_JOINTS, Frames, capture_to, scene_config
from pipeline.simulation import cameras
from pipeline.simulation.piano import _urdf_path
from pipeline.simulation.robot import Robot
from pipeline.simulation.scene import View


def _cpu_seconds() -> float:
    """User and system CPU s of this process and of its children that have exited."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _mean_seconds(fn, repeats: int) -> float:
    fn()  # warm-up
    t = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t) / repeats


def time_one_image(repeats: int = 20) -> tuple[float, float, float, float, np.ndarray]:
    """s per image (left eye, start pose): full robot, render model, render model without the
    shapes out of view, the robot laid over the still keyboard; and that image."""
    cfg = scene_config(from_dict({}))
    view = View(cfg)
    client = p.connect(p.DIRECT)
    full = Robot(client)
    full.reset_pose()
    p.loadURDF(_urdf_path(), basePosition=list(cfg.keyboard_position), useFixedBase=True,
               physicsClientId=client)
    start = [p.getJointState(view.robot.id, j, physicsClientId=view.client)[0] for j in view.mirrored]
    view.set_state(start, [0.0] * len(view.piano.keys))  # the start pose, keys up
    eye = view.eyes["left"]
    out = [_mean_seconds(lambda: cameras.render(eye, c), repeats) for c in (client, view.client)]
    out.append(_mean_seconds(lambda: view.out_of_view.render(eye), repeats))
    view.look("left")  # the keys' state seen once: the next image draws the keyboard alone, then lays over
    out.append(_mean_seconds(lambda: view.still_keyboard.render("left", eye, view.keys), repeats))
    rgb, _, _ = view.look("left")
    p.disconnect(client)
    view.close()
    return out[0], out[1], out[2], out[3], rgb


def time_png_levels(rgb: np.ndarray, repeats: int = 50) -> list[tuple[int, float, int]]:
    """(level, s, bytes) of one PNG encoding at each cv2 compression level 0-4 (the capture's: 3)."""
    bgr = np.ascontiguousarray(rgb[:, :, ::-1])
    out = []
    for level in range(5):
        fn = lambda: cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, level])
        out.append((level, _mean_seconds(fn, repeats), len(fn()[1])))
    return out


def time_viewer_frames(repeats: int = 500) -> tuple[float, float, int, int]:
    """ms per sample writing /tf and /joint_states (all revolute joints), to an in-memory MCAP."""
    import io

    view = View(scene_config(from_dict({})))
    frames = Frames(view.eyes)
    view.close()
    rec = mcap_io.Recording(io.BytesIO())
    joints = [0.1] * len(MEASURED_JOINTS)
    out = []
    for write in (lambda k: frames.write(rec, k, joints),
                  lambda k: rec.proto("/joint_states", mcap_io.joint_states(k, MEASURED_JOINTS, joints, joints, joints,
                                                                            held=frames.held), k)):
        t = time.perf_counter()
        for k in range(repeats):
            write(k)
        out.append((time.perf_counter() - t) / repeats)
    return out[0], out[1], len(frames.tree.joints), len(frames.tree.revolute)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=300)
    args = ap.parse_args()

    full, subset, culled, laid, rgb = time_one_image()
    print(f"one 320x240 TinyRenderer image (left eye, start pose): full robot {full * 1e3:.1f} ms, render model "
          f"{subset * 1e3:.1f} ms, without its shapes out of view {culled * 1e3:.1f} ms, laid over the still "
          f"keyboard {laid * 1e3:.1f} ms")
    print("one PNG encoding: " + ", ".join(f"level {lv} {t * 1e3:.2f} ms {n / 1e3:.1f} kB"
                                           for lv, t, n in time_png_levels(rgb)) + " (the capture's: 3)")
    tf, js, n_tf, n_js = time_viewer_frames()
    print(f"per sample, writing /tf (the URDF's {n_tf} joints, root and eyes): {tf * 1e3:.2f} ms; "
          f"/joint_states ({n_js} joints): {js * 1e3:.2f} ms")
    with tempfile.TemporaryDirectory() as tmp:
        for parallel in (False, True):
            cfg = from_dict({"samples": args.samples, "parallel_render": parallel})
            load_before = os.getloadavg()[0]
            cpu_before = _cpu_seconds()
            stats = capture_to(cfg, Path(tmp) / "bench.mcap")
            cpu = _cpu_seconds() - cpu_before  # the workers have exited: counted as children
            size = (Path(tmp) / "bench.mcap").stat().st_size
            n = stats.samples
            print(f"{'each eye in a worker' if parallel else 'both eyes in-process':21s}: "
                  f"{n / stats.seconds:5.1f} stereo samples/s ({n} samples in {stats.seconds:.1f} s, start-up "
                  f"included; {size / n / 1e3:.1f} kB/sample; 1-min load {load_before:.2f} before, "
                  f"{os.getloadavg()[0]:.2f} after)")
            print(f"{'':23s}per sample: main process physics {stats.physics_seconds / n * 1e3:.1f} ms, writing "
                  f"{stats.write_seconds / n * 1e3:.1f} ms, on images {stats.image_seconds / n * 1e3:.1f} ms "
                  f"({'rendering' if not parallel else 'waiting'}); per image: rendering "
                  f"{stats.render_seconds / n / 2 * 1e3:.1f} ms, encoding {stats.encode_seconds / n / 2 * 1e3:.1f} ms")
            print(f"{'':23s}CPU time, every process, start-up included: {cpu / n * 1e3:.1f} ms per sample "
                  f"(on 2 idle cores at best {2 * n / cpu:.0f} samples/s; less sensitive to the load than the rate)")
    print(f"cores: {len(os.sched_getaffinity(0))}, load average {np.round(os.getloadavg(), 2).tolist()}")


if __name__ == "__main__":
    main()
