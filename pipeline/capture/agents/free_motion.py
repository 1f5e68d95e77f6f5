"""``free_motion``: a person's gloved hand moving through the air in front of the robot.

A gloved hand with no arm (``assets/glove.urdf``), moved kinematically: by default
(``path: workspace``) from one place the robot's own hand reached in its babbling to another
(``paths.WorkspacePath``: minimum-jerk reaches between babbled hand positions, each straight
move kept inside the babbled cloud, ``robot_workspace``), as a person would move their hand in
front of the robot within its reach; ``path: sines``: sums of low-frequency sines about a
centre, partly outside the babbled region (``paths.FreePath``). It sounds nothing; the keys
stay at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.capture.reading import iter_messages
from pipeline.errors import DataError
from pipeline.params import require
from pipeline.simulation import piano
from pipeline.capture.agents import Agent, require_vector
from pipeline.simulation.human_body import GLOVE_URDF, GloveBody, hand_centre, quat_from_matrix
from pipeline.simulation.paths import FreePath, WorkspacePath
from pipeline.simulation.scene import SceneConfig


FREE_PATHS = ("workspace", "sines")


@dataclass(frozen=True)
class FreeMotionConfig:
    duration: float = 90.0  # s
    # workspace: reaches between the robot's babbled hand positions (WorkspacePath); sines: FreePath
    path: str = "workspace"
    reach_distance: tuple[float, ...] = (0.06, 0.20)  # m, [min, max] from one waypoint to the next (workspace)
    reach_speed: float = 0.03  # m/s, mean speed of a reach (minimum jerk: peaks at 1.9 x) (workspace)
    pause: tuple[float, ...] = (0.0, 1.5)  # s, [min, max] still at a waypoint (workspace)
    workspace_tolerance: float = 0.02  # m: every point of a straight reach this close to a babbled position
    centre: tuple[float, ...] = (-0.43, 0.15, 0.17)  # m, world: the middle of the hand's path (sines)
    amplitude: tuple[float, ...] = (0.14, 0.20, 0.10)  # m: the path's largest excursion per axis (sines)
    components: int = 3  # sines per axis (and per turn angle)
    min_frequency: float = 0.02  # Hz
    max_frequency: float = 0.10  # Hz
    turn_deg: tuple[float, ...] = (30.0, 20.0, 35.0)  # yaw, pitch, roll excursions of the hand



class FreeHand:
    """A gloved hand moving in the air: kinematic, no physics; the keys stay at rest."""

    name = "free_motion"

    def __init__(self, scene: SceneConfig, cfg: FreeMotionConfig, rng: np.random.Generator, workspace=None):
        self.cfg = cfg
        if cfg.path == "workspace":
            if workspace is None:
                raise ValueError("free_motion path 'workspace' needs the babbled hand positions")
            self.path = WorkspacePath(cfg, rng, workspace)
        else:
            self.path = FreePath(cfg, rng)
        self.centre = hand_centre(GLOVE_URDF)
        self.physics_rate = scene.physics_rate
        self.step_count = 0
        self.asked = []

    @property
    def time(self) -> float:
        return self.step_count / self.physics_rate

    def command(self, t: float) -> None:
        pass

    def step(self):
        self.step_count += 1
        return []

    def view_state(self) -> tuple[list[float], list[float]]:
        """The hand link's pose (position of its frame, quaternion) and the keys at rest."""
        centre, rot = self.path.at(self.time)
        origin = centre - rot @ self.centre  # the path is the hand centre's
        return [*origin.tolist(), *quat_from_matrix(rot)], [0.0] * piano.NUM_KEYS

    def sounding(self) -> list[int]:
        return []

    def close(self) -> None:
        pass


def robot_workspace(path) -> np.ndarray:
    """The robot's babbled hand positions (N x 3, world m, /ground_truth/hand position_m), at the
    samples where its hand centre is in view of both eyes (where the record says)."""
    out = []
    try:
        for _, _, msg in iter_messages(path, ["/ground_truth/hand"]):
            seen = all(bool((msg.get(e) or {}).get("in_view", True)) for e in ("left", "right"))
            if seen:
                out.append(msg["position_m"])
    except FileNotFoundError:
        raise DataError(path, "no such file (the babbling recording: the robot's own hand positions)") from None
    except (KeyError, TypeError) as exc:
        raise DataError(path, f"a /ground_truth/hand message lacks {exc}", column="/ground_truth/hand") from None
    except Exception as exc:  # a damaged file
        raise DataError(path, f"not a readable recording ({type(exc).__name__}: {exc})") from None
    pos = np.asarray(out, dtype=float).reshape(-1, 3) if out else np.zeros((0, 3))
    if len(pos) < 2 or not np.isfinite(pos).all():
        raise DataError(path, "fewer than two finite babbled hand positions in view of both eyes "
                        "(the free_motion path's workspace)", column="/ground_truth/hand")
    return pos




# --- the agent as the observe stage sees it ---------------------------------------------

class FreeMotionAgent(Agent):
    name = "free_motion"
    stream = 1
    config = FreeMotionConfig
    label = "Free motion (a gloved hand in the air; the paper's row used the Imperial-PRL KSC dataset, not this)"
    urdf = GLOVE_URDF

    def validate(self, f: FreeMotionConfig, k: str, source: str) -> None:
        require(f.duration > 0, f"{k}.duration", "expected a number > 0 (s)", source)
        require(f.path in FREE_PATHS, f"{k}.path", f"expected one of {list(FREE_PATHS)}", source)
        require_vector(f"{k}.reach_distance", f.reach_distance, 2, source)
        require(0 < f.reach_distance[0] <= f.reach_distance[1] <= 0.5, f"{k}.reach_distance",
                "expected [min, max] with 0 < min <= max <= 0.5 m", source)
        require(0 < f.reach_speed <= 0.5, f"{k}.reach_speed", "expected a speed in (0, 0.5] m/s (a human pace)",
                source)
        require_vector(f"{k}.pause", f.pause, 2, source)
        require(0 <= f.pause[0] <= f.pause[1] <= 10, f"{k}.pause", "expected [min, max] with 0 <= min <= max <= 10 s",
                source)
        require(0 < f.workspace_tolerance <= 0.2, f"{k}.workspace_tolerance", "expected a distance in (0, 0.2] m",
                source)
        require_vector(f"{k}.centre", f.centre, 3, source)
        require_vector(f"{k}.amplitude", f.amplitude, 3, source)
        require(all(a >= 0 for a in f.amplitude), f"{k}.amplitude", "expected amplitudes >= 0 (m)", source)
        require(f.components >= 1, f"{k}.components", "expected an integer >= 1", source)
        require(0 < f.min_frequency <= f.max_frequency <= 1.0, f"{k}.max_frequency",
                "expected 0 < min_frequency <= max_frequency <= 1 Hz (a smooth, human-like motion)", source)
        require_vector(f"{k}.turn_deg", f.turn_deg, 3, source)
        require(all(0 <= a <= 90 for a in f.turn_deg), f"{k}.turn_deg", "expected angles in [0, 90] deg", source)

    def duration(self, f: FreeMotionConfig) -> float:
        return f.duration

    def load_reference(self, f: FreeMotionConfig, babble, babbling, source: str) -> dict:
        return {"workspace": robot_workspace(babbling)} if f.path == "workspace" else {}

    def log_reference(self, reference: dict, babbling, log) -> None:
        if "workspace" in reference:
            log.info("free_motion workspace: %d babbled hand positions from %s", len(reference["workspace"]), babbling)

    def make(self, scene, f: FreeMotionConfig, rng, reference: dict | None) -> FreeHand:
        if f.path == "workspace" and not (reference and "workspace" in reference):
            raise ValueError("free_motion's workspace path needs the babbled hand positions (load_reference)")
        return FreeHand(scene, f, rng, (reference or {}).get("workspace"))

    def figure(self, f: FreeMotionConfig):
        return GloveBody

    def model(self, f: FreeMotionConfig) -> dict:
        return {"urdf": GLOVE_URDF.name}

    def demonstration(self, f: FreeMotionConfig, actor: FreeHand, reference: dict | None, times) -> dict:
        if f.path != "workspace":
            return {"path": "sums of sines per axis (free_motion params), from the seed"}
        dist = actor.path.distance_to_workspace(times)
        return {"path": "reaches between the robot's babbled hand positions (free_motion params), from the seed",
                "workspace": {"path": Path(reference["path"]).name, "sha256": reference["sha256"],
                              "babbled_positions": int(len(reference["workspace"])),
                              "waypoints": int(len(actor.path.way.times)),
                              "distance_to_babbled_m": {"median": round(float(np.median(dist)), 4),
                                                        "p95": round(float(np.percentile(dist, 95)), 4),
                                                        "max": round(float(dist.max()), 4)},
                              "share_farther_than_5cm": round(float((dist > 0.05).mean()), 4)}}


AGENT = FreeMotionAgent()
