"""The robot as a controller sees it: encoders, two eyes with a hand tracker each, and joint
velocity commands updated at control_rate inside each sample, saturated as in babbling.

One physics Scene and one render View serve every run; ``place`` starts a run (arm placed,
keys at rest, fresh trackers initialised on the first images). The tracked v carries the
tracker's noise (`track.noise_px`, pipeline/perception/noise.py), a stream of its own per run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from pipeline.capture.babbling import clip_to_limits
from pipeline.capture.config import BabbleConfig
from pipeline.capture.record import scene_config
from pipeline.layout import JOINTS
from pipeline.perception.config import TrackConfig
from pipeline.perception import trackers
from pipeline.perception.noise import TrackerNoise
from pipeline.simulation.cameras import EYES, HEIGHT, WIDTH
from pipeline.simulation.robot import SPEED_LIMIT_DEG_S
from pipeline.simulation.scene import Scene, View


@dataclass
class Observation:
    """What the robot senses at one sample (px in the tracker's convention: pixel centres +0.5)."""

    time: float  # s since the run started
    q: np.ndarray  # deg, JOINTS order
    v: np.ndarray  # tracked px (x_L, y_L, x_R, y_R), NaN where an eye lost the hand
    v_true: np.ndarray  # exact projection of the hand centre (scoring only)
    lost: tuple[bool, bool]
    hand: np.ndarray  # world position of the hand centre, m (scoring only)

    @property
    def any_lost(self) -> bool:
        return any(self.lost)


class Plant:
    def __init__(self, babble: BabbleConfig, track: TrackConfig, centre_model=None):
        self.babble = babble
        self.track = track
        self.centre_model = centre_model  # perception.centre.EyeModels of the babbling's tracker, or None
        self.limits = np.array([babble.joint_limits[j] for j in JOINTS], dtype=float)
        self.speed_limit = min(SPEED_LIMIT_DEG_S.values())
        self.dt_control = 1.0 / babble.control_rate
        self.controls = babble.controls_per_sample
        self.steps_per_control = babble.steps_per_control
        cfg = scene_config(babble)
        self.scene = Scene(cfg)
        self.view = View(cfg)
        self.eyes = self.view.eyes
        self.trackers: dict[str, trackers.Tracker] = {}
        self.noise: dict[str, TrackerNoise] = {}
        self.runs = 0  # runs started: each run's tracker noise is its own stream (numbered, or named by place)
        self.t0 = 0.0
        self.clipped = 0  # control updates whose command was saturated, this run
        self.clipped_speed = 0  # ... of which a joint asked more than the speed limit (the rest: the joint box)

    # -- a run -----------------------------------------------------------------------------
    def place(self, q_deg, stream: str | None = None) -> Observation:
        """Start a run: the arm placed at ``q_deg`` at rest, keys up, fresh trackers. ``stream``
        names the run's tracker-noise stream (so that a run's draws do not depend on which runs
        came before it, or in which process); None: the runs are numbered in order."""
        s = self.scene
        q_deg = np.clip(np.asarray(q_deg, dtype=float), self.limits[:, 0], self.limits[:, 1])
        s.set_arm_positions(q_deg)
        s.set_arm_velocity(np.zeros(len(JOINTS)))
        for k in s.piano.keys:
            p.resetJointState(s.piano.id, k, 0.0, 0.0, physicsClientId=s.physics)
        s.piano.sounding = [False] * len(s.piano.keys)
        self.trackers = {eye: trackers.make(self.track, None if self.centre_model is None else self.centre_model[eye])
                         for eye in EYES}
        self.noise = {eye: TrackerNoise(self.track.noise_px, self.track.noise_seed, f"plant/{self.runs if stream is None else stream}/{eye}")
                      for eye in EYES}
        self.runs += 1
        self.t0 = s.time
        self.clipped = 0
        self.clipped_speed = 0
        return self.observe()

    def observe(self) -> Observation:
        s = self.scene
        joints, keys = s.view_state()
        self.view.set_state(joints, keys)
        v = np.full(4, np.nan)
        lost = []
        for i, eye in enumerate(EYES):
            rgb, _, _ = self.view.look(eye)
            obs = self.trackers[eye].update(np.ascontiguousarray(rgb[:, :, ::-1]))
            v[2 * i:2 * i + 2] = np.array([obs.x, obs.y]) + self.noise[eye].offsets(1)[0]
            lost.append(bool(obs.lost))
        gt = self.view.ground_truth()
        v_true = np.array([gt[e][k] for e in EYES for k in (0, 1)], dtype=float)
        q, _ = s.arm_state()
        return Observation(s.time - self.t0, q, v, v_true, tuple(lost), np.asarray(gt["position"]))

    def act(self, profile) -> tuple[np.ndarray, list]:
        """Run one sample: ``profile(c, q_now) -> u`` (deg/s) at each of the sample's control
        updates, saturated at the joint and speed limits. Returns the first command sent and
        the MIDI events (time relative to the run's start)."""
        s = self.scene
        first, midi = None, []
        for c in range(self.controls):
            q_now = s.arm_state()[0]
            asked = np.asarray(profile(c, q_now), dtype=float)
            u, clipped = clip_to_limits(asked, q_now, self.limits, self.dt_control, self.speed_limit)
            u = np.clip(u, -self.speed_limit, self.speed_limit)
            self.clipped += bool(np.any(clipped))
            self.clipped_speed += bool(np.any(np.abs(asked) > self.speed_limit))
            if first is None:
                first = u
            s.set_arm_velocity(u)
            for _ in range(self.steps_per_control):
                for ev in s.step():
                    midi.append((ev.step / s.config.physics_rate - self.t0, ev))
        return first, midi

    def senses(self, highest_note: int) -> tuple[bool, float]:
        """Touch (the skin's binary signal) and sound (-1 silent, else the highest note sounding
        / ``highest_note``, as the dataset's s: dataset.highest_note) now: the model's p and s."""
        s = self.scene
        sounding = [n for n, on in zip(s.piano.notes, s.piano.sounding) if on]
        return bool(s.skin.read()["touch"]), (max(sounding) / highest_note if sounding else -1.0)

    def touching(self) -> bool:
        """The skin's binary touch now."""
        return bool(self.scene.skin.read()["touch"])

    def close(self) -> None:
        self.view.close()
        self.scene.close()


def in_image(v: np.ndarray, margin: float = 0.0) -> bool:
    """All four coordinates finite and inside the images (px, edge convention)."""
    x, y = v[0::2], v[1::2]
    return bool(np.all(np.isfinite(v)) and np.all((x >= margin) & (x <= WIDTH - margin))
                and np.all((y >= margin) & (y <= HEIGHT - margin)))
