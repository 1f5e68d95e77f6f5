"""The babbling capture: babble in the scene and record every sense to one MCAP file.

Timing: sample k is taken at t_k = k / sample_rate (simulated). At t_k the joints, skin and
keys are read, the eyes render, and the command for t_k is computed and sent; then the
physics runs to t_{k+1}, with the command updated at control_rate and MIDI events detected
at every physics step (their log time is the step's time). With the render workers
(``parallel_render``), sample k is written once the physics has reached t_{k+2}, in the same
order as without them: the same bytes.
"""

from __future__ import annotations

import json
import logging
import platform
import time
from collections import deque
from dataclasses import dataclass
from importlib import metadata as importlib_metadata

import numpy as np
import pybullet as p

from pipeline.capture import mcap_io
from pipeline.capture.babbling import Babbler, clip_to_limits
from pipeline.capture.config import BabbleConfig
from pipeline.capture.render_worker import make_renderer
from pipeline.io import atomic_file
from pipeline.layout import JOINTS
from pipeline.simulation import cameras, piano
from pipeline.simulation.link_frames import ROOT_LINK, WORLD, LinkTree, quat_from_matrix
from pipeline.simulation.robot import ARM_JOINTS, MODEL, RENDERED_LINKS, SPEED_LIMIT_DEG_S, WRIST_JOINTS
from pipeline.simulation.scene import Scene, SceneConfig

log = logging.getLogger(__name__)

PACKAGES = ("pybullet", "icub-models", "numpy", "opencv-python-headless", "mcap",
            "mcap-protobuf-support", "foxglove-schemas-protobuf", "protobuf")


def scene_config(cfg: BabbleConfig) -> SceneConfig:
    return SceneConfig(physics_rate=cfg.physics_rate, eye_tilt=cfg.eye_tilt,
                       eye_version=cfg.eye_version, near_plane=cfg.near_plane,
                       far_plane=cfg.far_plane, keyboard_position=tuple(cfg.keyboard_position),
                       touch_threshold=cfg.touch_threshold,
                       fingertip=None if cfg.fingertip is None else tuple(cfg.fingertip))


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in PACKAGES:
        try:
            out[pkg] = importlib_metadata.version(pkg)
        except importlib_metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


@dataclass
class CaptureStats:
    samples: int = 0
    both_in_view: int = 0
    touch: int = 0
    sound: int = 0
    clipped: int = 0
    note_ons: int = 0
    seconds: float = 0.0  # wall time, start-up included
    # where the time went (wall s; time.process_time costs up to 0.1 ms a call here): the main
    # process stepping the physics (reading the sensors included), writing the recording, and
    # on images (rendering them itself, or waiting for the workers'); rendering and encoding
    # the images, both eyes, in whichever process did it
    physics_seconds: float = 0.0
    write_seconds: float = 0.0
    image_seconds: float = 0.0
    render_seconds: float = 0.0
    encode_seconds: float = 0.0

    def count(self, shot: dict, skin: dict, sounding: list, cmd: dict, midi: list) -> None:
        """One sample recorded."""
        self.samples += 1
        gt = shot["ground_truth"]
        self.both_in_view += bool(gt["left"][3] and gt["right"][3])
        self.touch += bool(skin["touch"])
        self.sound += bool(sounding)
        self.clipped += bool(any(cmd["clipped"]))
        self.note_ons += sum(ev.kind == "note_on" for ev in midi)

    def shares(self) -> dict[str, float]:
        n = max(self.samples, 1)
        return {"both_in_view": self.both_in_view / n, "touch": self.touch / n,
                "sound": self.sound / n, "clipped": self.clipped / n}


def ns(t: float) -> int:
    """Seconds -> integer nanoseconds (the recordings' clock)."""
    return int(round(t * 1e9))


URDF_ATTACHMENT = f"{MODEL}.urdf"
# the joints /joint_states measures, in the URDF's names: the four babbling joints (layout.JOINTS
# order), then the wrist; every other revolute joint follows with its (fixed) position only
MEASURED_JOINTS = tuple(ARM_JOINTS[j] for j in JOINTS) + tuple(WRIST_JOINTS)


class Frames:
    """The /tf message of every sample: world -> root_link, each joint of the URDF's tree
    (pipeline/simulation/link_frames.py) and world -> each eye's optical frame. The fixed ones
    are repeated at every sample, so that a viewer that seeks anywhere has the whole tree."""

    def __init__(self, eyes, tree: LinkTree | None = None):
        self.tree = tree or LinkTree()
        self.eyes = [(WORLD, f"{name}_eye", eye.position, quat_from_matrix(eye.rotation)) for name, eye in eyes.items()]
        self.held = [(n, a) for n, a in self.tree.angles(()).items() if n not in MEASURED_JOINTS]

    def write(self, rec: mcap_io.Recording, t_ns: int, moving_rad) -> None:
        """``moving_rad``: the arm's and the wrist's angles (MEASURED_JOINTS order)."""
        tfs = [(WORLD, ROOT_LINK, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]
        tfs += self.tree.local_quaternions(moving_rad)
        rec.proto("/tf", mcap_io.frame_transforms(t_ns, tfs + self.eyes), t_ns)

    def write_model(self, rec: mcap_io.Recording) -> None:
        """The URDF as an attachment, and a metadata record ``robot`` saying how to use it."""
        rec.attachment(URDF_ATTACHMENT, "application/xml", self.tree.urdf.read_bytes())
        rec.metadata("robot", {
            "model": MODEL,
            "urdf_attachment": URDF_ATTACHMENT,
            "source": f"icub-models {importlib_metadata.version('icub-models')}, {self.tree.urdf.parent.name}/"
                      f"{self.tree.urdf.name}, unmodified",
            "meshes": "package://iCub/<path> is <share>/iCub/<path>, where <share>/iCub/robots is what "
                      "icub_models.get_models_path() returns (pip install icub-models): a viewer finds the meshes "
                      "with ROS_PACKAGE_PATH=<share> (docs/inspection.md)",
            "frames": json.dumps([WORLD, *self.tree.links, *(e[1] for e in self.eyes)]),
            "joint_names": json.dumps(ARM_JOINTS),  # the paper's name (tables) -> the URDF's (/joint_states)
            "held_joints": json.dumps(dict(self.held)),  # rad, the paper's pose: /joint_states gives them too
        })


def camera_metadata(cfg: BabbleConfig, eyes) -> str:
    """The eyes' intrinsics, tilt, version and poses (a metadata value, JSON)."""
    return json.dumps({"width": cameras.WIDTH, "height": cameras.HEIGHT, "fx": cameras.FX,
                       "fy": cameras.FY, "cx": cameras.CX, "cy": cameras.CY,
                       "baseline_m": 2 * cameras.HALF_BASELINE,
                       "eye_tilt_deg": cfg.eye_tilt, "eye_version_deg": cfg.eye_version,
                       "poses": {n: {"position": e.position.tolist(),
                                     "rotation": e.rotation.tolist()} for n, e in eyes.items()}})


def keyboard_metadata(cfg: BabbleConfig) -> str:
    """The keyboard's notes, position and geometry (a metadata value, JSON)."""
    return json.dumps({"notes": piano.notes(), "position_m": list(cfg.keyboard_position),
                       "key_pitch_m": piano.KEY_PITCH, "key_length_m": piano.KEY_LENGTH,
                       "travel_m": piano.TRAVEL, "on_fraction": piano.ON_FRACTION,
                       "off_fraction": piano.OFF_FRACTION})


CLOCK = "simulated time since the start of the capture, ns"


def _write_static(rec: mcap_io.Recording, cfg: BabbleConfig, eyes, frames: Frames) -> None:
    frames.write_model(rec)
    rec.metadata("babble", {
        "params": json.dumps(cfg.to_dict(), sort_keys=True),
        "seed": cfg.seed,
        "versions": json.dumps(versions(), sort_keys=True),
        "model": MODEL,
        "joints": json.dumps(list(JOINTS)),
        "rendered_links": json.dumps(list(RENDERED_LINKS)),
        "camera": camera_metadata(cfg, eyes),
        "keyboard": keyboard_metadata(cfg),
        "clock": CLOCK,
    })


def write_cameras(rec, cfg: BabbleConfig, eyes, t_ns: int, shot) -> None:
    """Each eye's image and calibration at one sample."""
    for name in eyes:
        frame = f"{name}_eye"
        rec.proto(f"/camera/{name}/image",
                  mcap_io.compressed_image(t_ns, frame, shot[name]["data"], cfg.image_format), t_ns)
        rec.proto(f"/camera/{name}/calibration",
                  mcap_io.camera_calibration(t_ns, frame, cameras.calibration(name)), t_ns)


def write_keys(rec, t_ns: int, keys, sounding) -> None:
    rec.json("/piano/keys", {"depression_m": [round(max(-x, 0.0), 6) for x in keys],
                             "sounding": sounding}, t_ns)


def write_ground_truth(rec, eyes, t_ns: int, shot) -> None:
    """The hand's centre (world), exact pixel, depth, in-view and visible centroid per eye."""
    gt = shot["ground_truth"]
    hand = {"frame_id": "world", "position_m": [round(float(x), 6) for x in gt["position"]]}
    for name in eyes:
        u, vv, depth, seen = gt[name]
        vis_u, vis_v = shot[name]["visible"]
        hand[name] = {"u": round(float(u), 4), "v": round(float(vv), 4), "depth_m": round(depth, 6),
                      "in_view": bool(seen), "hand_pixels": shot[name]["hand_pixels"],
                      # centroid of the hand's visible pixels (renderer's segmentation); null if none
                      "visible_u": None if np.isnan(vis_u) else round(vis_u, 4),
                      "visible_v": None if np.isnan(vis_v) else round(vis_v, 4)}
    rec.json("/ground_truth/hand", hand, t_ns)


def write_midi(rec, events, physics_rate: float) -> None:
    for ev in events:
        rec.json("/midi", {"event": ev.kind, "note": ev.note, "velocity": ev.velocity,
                           "key": ev.key, "channel": 0}, ns(ev.step / physics_rate))


def _write_sample(rec, cfg, eyes, frames: Frames, t_ns, state, shot) -> None:
    q, v, joints, measured, cmd, skin, keys, sounding = state
    wrist = measured[len(JOINTS):]  # (position, velocity, reaction forces, torque) per joint
    rec.proto("/joint_states", mcap_io.joint_states(
        t_ns, MEASURED_JOINTS, [*np.radians(q), *(s[0] for s in wrist)], [*np.radians(v), *(s[1] for s in wrist)],
        [s[3] for s in measured], held=frames.held), t_ns)
    frames.write(rec, t_ns, joints)
    rec.json("/joint_commands", {"names": list(JOINTS), **cmd}, t_ns)
    write_cameras(rec, cfg, eyes, t_ns, shot)
    rec.json("/touch", {"taxels": [round(float(a), 6) for a in skin["taxels"]],
                        "mean": round(skin["mean"], 6), "threshold": cfg.touch_threshold,
                        "touch": bool(skin["touch"]), "force_n": round(skin["force"], 6),
                        "contacts": skin["contacts"]}, t_ns)
    write_keys(rec, t_ns, keys, sounding)
    write_ground_truth(rec, eyes, t_ns, shot)


def step_sample(controls: int, steps: int, control, step) -> list:
    """One sample's physics, shared by the babbling and the observations: ``controls`` control
    updates (``control(c)`` sends the c-th command), each followed by ``steps`` physics steps
    (``step()`` returns their MIDI events). The MIDI events of the sample."""
    midi = []
    for c in range(controls):
        control(c)
        for _ in range(steps):
            midi.extend(step())
    return midi


class _Commands:
    """The babbling's commands, clipped to the joint box and the speed limit, and what
    /motor_commands records of each sample's first."""

    def __init__(self, cfg: BabbleConfig, scene: Scene):
        self.cfg, self.scene = cfg, scene
        self.babbler = Babbler.for_config(cfg, np.random.default_rng(cfg.seed))
        self.limits = np.array([cfg.joint_limits[j] for j in JOINTS], dtype=float)
        self.dt = 1.0 / cfg.control_rate
        self.speed_limit = min(SPEED_LIMIT_DEG_S.values())
        self.clip_counts = np.zeros(len(JOINTS), dtype=int)
        self.control = 0  # control updates sent so far
        self.first: dict | None = None  # the sample's first command, as recorded

    def compute(self, c: int, q) -> np.ndarray:
        tc = self.control * self.dt
        qc = q if c == 0 else self.scene.arm_state()[0]
        raw = self.babbler.command(tc, qc)
        u, clipped = clip_to_limits(raw, qc, self.limits, self.dt, self.speed_limit)
        self.clip_counts += clipped
        if c == 0:
            cl = self.cfg.cycle_length
            self.first = {"velocity_deg_s": [round(float(x), 6) for x in u],
                          "babble_deg_s": [round(float(x), 6) for x in raw],
                          "clipped": [bool(x) for x in clipped],
                          "cycle": int(np.floor(tc / cl + 1e-9)), "phase": round(float((tc % cl) / cl), 6)}
        return u

    def send(self, c: int, q) -> None:
        self.scene.set_arm_velocity(self.compute(c, q))
        self.control += 1

    def recorded(self) -> dict:
        """The sample's first command with the control updates clipped since the last sample."""
        cmd = self.first
        cmd["clipped_controls"] = self.clip_counts.tolist()
        self.clip_counts[:] = 0
        return cmd


def capture(cfg: BabbleConfig, stream, progress=None, on_sample=None) -> CaptureStats:
    """Run the babbling and write the recording to an open binary ``stream``.

    ``progress(n)`` is called after each sample; ``on_sample(k)`` too (tests use it to
    interrupt a capture).
    """
    stats = CaptureStats()
    start = time.perf_counter()
    # the render workers (parallel_render) start while this process builds the physics
    renderer = make_renderer(scene_config(cfg), cfg.image_format, cfg.jpeg_quality, cfg.parallel_render)
    scene = None
    try:
        scene = Scene(scene_config(cfg))
        commands = _Commands(cfg, scene)
        rec = mcap_io.Recording(stream)
        frames = Frames(renderer.eyes)
        _write_static(rec, cfg, renderer.eyes, frames)
        pending = deque()  # samples whose images are being rendered: (k, t_ns, state, midi)

        def write_next() -> None:
            k, t_ns, state, midi = pending.popleft()
            t0 = time.perf_counter()
            shot = renderer.result()
            t1 = time.perf_counter()
            stats.image_seconds += t1 - t0
            c0 = time.perf_counter()
            _write_sample(rec, cfg, renderer.eyes, frames, t_ns, state, shot)
            write_midi(rec, midi, cfg.physics_rate)
            stats.write_seconds += time.perf_counter() - c0
            stats.render_seconds += shot["seconds"]["render"]
            stats.encode_seconds += shot["seconds"]["encode"]
            q, v, joints, measured, cmd, skin, keys, sounding = state
            stats.count(shot, skin, sounding, cmd, midi)
            if progress is not None:
                progress(1)
            if on_sample is not None:
                on_sample(k)

        for k in range(cfg.samples):
            t_ns = ns(scene.time)
            joints, keys = scene.view_state()
            t0 = time.perf_counter()
            renderer.submit(joints, keys)  # the workers render while we step the physics below
            stats.image_seconds += time.perf_counter() - t0
            c0 = time.perf_counter()
            q, v = scene.arm_state()
            # the arm's and the wrist's states, for /joint_states (MEASURED_JOINTS order)
            measured = p.getJointStates(scene.robot.id, scene.mirrored, physicsClientId=scene.physics)
            skin = scene.skin.read()
            sounding = [n for n, on in zip(scene.piano.notes, scene.piano.sounding) if on]
            if k == cfg.samples - 1:  # the recording ends at the last sample: its command is not sent
                commands.compute(0, q)
                midi = []
            else:
                midi = step_sample(cfg.controls_per_sample, cfg.steps_per_control,
                                   lambda c: commands.send(c, q), scene.step)
            cmd = commands.recorded()
            stats.physics_seconds += time.perf_counter() - c0
            pending.append((k, t_ns, (q, v, joints, measured, cmd, skin, keys, sounding), midi))
            while len(pending) > renderer.ahead:
                write_next()
        while pending:
            write_next()
        rec.finish()
    finally:
        renderer.close()
        if scene is not None:
            scene.close()
    stats.seconds = time.perf_counter() - start
    return stats


def capture_to(cfg: BabbleConfig, path, progress=None, on_sample=None) -> CaptureStats:
    """Capture to ``path`` atomically: an interrupted capture leaves nothing there."""
    with atomic_file(path) as stream:
        return capture(cfg, stream, progress=progress, on_sample=on_sample)
