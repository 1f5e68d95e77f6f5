"""Other agents for the robot to watch: a person playing the piano, a person's hand in the air.

Both wear a grey glove (the iCub hand's 0.9 grey), so that the robot's grey-blob tracker
finds their hand as it finds its own; the rest of the person (blue shirt, skin) is not grey.

- ``PianoHuman``: a seated adult's right arm (``assets/human_arm.urdf``: 6 joints, adult
  lengths, its own layout, curled fingers) across the keyboard from the robot, in a physics
  client with the same dynamic keyboard as the babbling scene. It presses each key with its
  hand centre where the robot's hand centre was when the robot pressed that key in its
  babbling (the press points, ``press_pose``), so that matching its hand in the images means
  pressing the same key. Its fingertip follows a minimum-jerk path (hover above a key, press,
  hold, release) solved by PyBullet's IK and sent to position motors, so the notes it sounds
  are the ones the keys detect, as for the robot.
- ``FreeHand``: a gloved hand with no arm (``assets/glove.urdf``), moved kinematically: by
  default (``path: workspace``) from one place the robot's own hand reached in its babbling
  to another (``WorkspacePath``: minimum-jerk reaches between babbled hand positions, each
  straight move kept inside the babbled cloud), as a person would move their hand in front of
  the robot within its reach; ``path: sines``: sums of low-frequency sines about a centre,
  partly outside the babbled region.

``ObserverView`` is the eyes' render client of the babbling (``scene.View``: the same
cameras and renderer), with the robot's arm put where neither eye sees it
(``ROBOT_REST_DEG``) and the other agent drawn; its ground truth is the other agent's hand.

World frame: the robot's root (x back, y to the robot's right, z up). The keyboard's key
tops are at ``keyboard_position``; the person faces the robot (+x).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from pipeline.layout import JOINTS
from pipeline.simulation import cameras, piano
from pipeline.simulation.piano import Piano
from pipeline.simulation.robot import WRIST_JOINTS
from pipeline.simulation.scene import SceneConfig, View

ASSETS = Path(__file__).with_name("assets")
HUMAN_ARM_URDF = ASSETS / "human_arm.urdf"
GLOVE_URDF = ASSETS / "glove.urdf"
HAND_LINK = "hand"
GLOVE_MATERIAL = "glove"

# The robot's right arm during an observation: hanging beside the body, as its left arm
# rests (robot.POSE_DEG), so that neither eye sees any of it (tests check both the hand's
# projection and the segmentation). Wrist joints at 0.
ROBOT_REST_DEG = {"shoulder_pitch": 0.0, "shoulder_roll": 20.0, "shoulder_yaw": 0.0, "elbow": 15.0}

HUMAN_JOINTS = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow",
                "forearm_pronation", "wrist_flexion")
# IK rest posture (rad): a relaxed seated player's arm (forearm forward, elbow bent)
HUMAN_REST = (0.6, 0.15, 0.0, 1.3, 0.0, 0.0)
HUMAN_FORCE = {"shoulder_flexion": 80.0, "shoulder_abduction": 80.0, "shoulder_rotation": 60.0,
               "elbow": 60.0, "forearm_pronation": 20.0, "wrist_flexion": 15.0}  # N m, motor limits
FINGER_PITCH_DEG = 35.0  # the fingers point forward (+x) and this far down while playing
HAND_YAW_GAIN = 0.6  # the hand's yaw: this share of the shoulder-to-fingertip direction's


# --- geometry ---------------------------------------------------------------------------

def _floats(text: str | None, default="0 0 0") -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()])


def hand_geometry(urdf: Path = HUMAN_ARM_URDF) -> dict:
    """The hand link's glove boxes (link frame): centres, sizes; and its fingertip sphere."""
    root = ET.parse(urdf).getroot()
    link = next((l for l in root.findall("link") if l.get("name") == HAND_LINK), None)
    if link is None:
        raise ValueError(f"{urdf}: no link '{HAND_LINK}'")
    boxes = []
    for vis in link.findall("visual"):
        box = vis.find("geometry/box")
        mat = vis.find("material")
        if box is None or mat is None or mat.get("name") != GLOVE_MATERIAL:
            raise ValueError(f"{urdf}: the hand's visuals must be glove-coloured boxes")
        origin = vis.find("origin")
        if origin is not None and np.any(_floats(origin.get("rpy")) != 0):
            raise ValueError(f"{urdf}: a hand visual has a rotation, not handled")
        boxes.append((_floats(origin.get("xyz") if origin is not None else None), _floats(box.get("size"))))
    tip = None
    col = link.find("collision")
    if col is not None:
        tip = (_floats(col.find("origin").get("xyz")), float(col.find("geometry/sphere").get("radius")))
    return {"boxes": boxes, "fingertip": tip}


def hand_centre(urdf: Path = HUMAN_ARM_URDF) -> np.ndarray:
    """Volume-weighted centroid of the glove's boxes (hand link frame): the tracked hand point,
    as the mesh centroid is for the robot's hand."""
    boxes = hand_geometry(urdf)["boxes"]
    vol = np.array([np.prod(s) for _, s in boxes])
    return (np.array([c for c, _ in boxes]) * vol[:, None]).sum(0) / vol.sum()


def key_top(i: int, keyboard_position) -> np.ndarray:
    """World centre of key i's top surface, at rest (piano.keyboard_urdf's layout)."""
    kp = np.asarray(keyboard_position, dtype=float)
    y = (i - (piano.NUM_KEYS - 1) / 2) * piano.KEY_PITCH
    return kp + np.array([(piano.CASE_LENGTH - piano.KEY_LENGTH) / 2, y, 0.0])


def playing_rotation(finger_pitch_deg: float = FINGER_PITCH_DEG, yaw_deg: float = 0.0,
                     roll_deg: float = 0.0) -> np.ndarray:
    """Hand-frame axes in the world (columns) with the fingers pointing +x turned by yaw
    (about z), tilted down by pitch, the palm down, then rolled about the fingers."""
    th, ps, ph = (math.radians(a) for a in (finger_pitch_deg, yaw_deg, roll_deg))
    fingers = np.array([math.cos(th) * math.cos(ps), math.cos(th) * math.sin(ps), -math.sin(th)])
    z = -fingers  # the fingers point along the hand's -z
    palm = np.array([-math.sin(th) * math.cos(ps), -math.sin(th) * math.sin(ps), -math.cos(th)])  # +x: down
    x = math.cos(ph) * palm + math.sin(ph) * np.cross(z, palm)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def quat_from_matrix(m: np.ndarray) -> tuple[float, float, float, float]:
    """Rotation matrix -> quaternion (x, y, z, w), robust for any angle."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    return tuple(float(v) for v in q)


# --- paths ------------------------------------------------------------------------------

def min_jerk(s: np.ndarray | float):
    """The minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 of s in [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s ** 2)


class Waypoints:
    """A piecewise minimum-jerk path through (time, point) pairs, at rest at every one."""

    def __init__(self, times, points):
        self.times = np.asarray(times, dtype=float)
        self.points = np.asarray(points, dtype=float)
        if len(self.times) < 1 or np.any(np.diff(self.times) < 0):
            raise ValueError("waypoint times must be non-decreasing")

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def at(self, t: float) -> np.ndarray:
        if t <= self.times[0]:
            return self.points[0].copy()
        if t >= self.times[-1]:
            return self.points[-1].copy()
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        t0, t1 = self.times[i], self.times[i + 1]
        b = float(min_jerk((t - t0) / (t1 - t0))) if t1 > t0 else 1.0
        return self.points[i] + b * (self.points[i + 1] - self.points[i])


@dataclass(frozen=True)
class PianoHumanConfig:
    melody: tuple[int, ...] = (62, 60, 62, 60, 62, 62, 62, 60, 60, 60, 62, 62)  # MIDI notes asked
    note_period: float = 5.0  # s from one note's start to the next
    move_time: float = 1.5  # s to move from one key's hover point to the next
    press_time: float = 1.25  # s down, and again up
    hold: float = 0.5  # s held at the bottom
    hover_height: float = 0.03  # m above the key tops between notes
    press_depth: float = 0.013  # m below the key top the fingertip aims for (key travel 0.010)
    jitter: float = 0.01  # m: per note, the hover height varies by up to this, the press point along the key by half
    lead_in: float = 3.0  # s from the rest point to the first hover point
    lead_out: float = 3.0  # s back to the rest point after the last note
    shoulder_position: tuple[float, ...] = (-0.73, 0.26, 0.38)  # m, world: the person's right shoulder
    rest_position: tuple[float, ...] = (-0.28, 0.25, 0.07)  # m, world: the fingertip before and after
    pitch_range_deg: tuple[float, ...] = (-10.0, 40.0)  # the hand's pitch (knuckles' line below horizontal) allowed
    yaw_range_deg: tuple[float, ...] = (-20.0, 20.0)  # the hand's turn about the vertical allowed (0: fingers +x)
    reference_press: float = 0.9  # share of the key travel: where the robot's hand was while its presses sounded
    key_margin: float = 0.012  # m: the fingertip stays this far inside the key's ends
    reference_offset: tuple[float, ...] = (0.0, 0.0, 0.005)  # m, world: added to the robot's press points

    def duration(self) -> float:
        return self.lead_in + len(self.melody) * self.note_period + self.lead_out


PAUSE = 0.3  # s at the hover point after a release, before moving on
REST_PITCH_DEG = 10.0  # the hand's pitch at the rest point
SIDE_CLEARANCE = 0.003  # m between the fingertip and a neighbour key's side at the bottom of a press


def natural_yaw(point, shoulder) -> float:
    """The hand's yaw (deg) a relaxed arm gives when the fingertip reaches ``point``: it
    turns towards where it reaches, as the forearm does."""
    d = np.asarray(point[:3], dtype=float) - np.asarray(shoulder, dtype=float)
    return HAND_YAW_GAIN * math.degrees(math.atan2(d[1], d[0]))


def press_pose(key: int, target, keyboard_position, cfg: PianoHumanConfig, shoulder) -> dict:
    """The hand pose at the bottom of a press of ``key`` that puts the hand centre nearest
    ``target`` (world, m): the fingertip on the key (``key_margin`` inside its ends, SIDE_CLEARANCE
    from its neighbours), the key at
    its bottom stop, the hand's pitch and yaw within their ranges (a 1-deg grid; the turn
    nearest the natural one among equals). Returns the fingertip at the bottom, pitch and
    yaw (deg), the hand centre reached and its distance to the target."""
    geo = hand_geometry()
    tip, radius = geo["fingertip"]
    centre = hand_centre()
    target = np.asarray(target, dtype=float)
    top = key_top(key, keyboard_position)
    z_tip = top[2] - piano.TRAVEL + radius  # the fingertip's centre with the key at its bottom stop
    half_x = piano.KEY_LENGTH / 2 - cfg.key_margin
    half_y = max(piano.KEY_PITCH / 2 - radius - SIDE_CLEARANCE, 0.0)  # never touching a neighbour key
    pitches = np.arange(cfg.pitch_range_deg[0], cfg.pitch_range_deg[1] + 1e-9, 1.0)
    yaws = np.arange(cfg.yaw_range_deg[0], cfg.yaw_range_deg[1] + 1e-9, 1.0)
    P, Y = np.meshgrid(pitches, yaws, indexing="ij")
    th, ps = np.radians(P).ravel(), np.radians(Y).ravel()
    # centre - fingertip in the world for every (pitch, yaw): playing_rotation's axes, vectorised
    d = centre - tip  # hand link frame
    fingers = np.stack([np.cos(th) * np.cos(ps), np.cos(th) * np.sin(ps), -np.sin(th)], 1)  # -z
    palm = np.stack([-np.sin(th) * np.cos(ps), -np.sin(th) * np.sin(ps), -np.cos(th)], 1)  # +x
    y_ax = np.cross(-fingers, palm)
    offset = d[0] * palm + d[1] * y_ax - d[2] * fingers
    f = np.empty_like(offset)
    f[:, 0] = np.clip(target[0] - offset[:, 0], top[0] - half_x, top[0] + half_x)
    f[:, 1] = np.clip(target[1] - offset[:, 1], top[1] - half_y, top[1] + half_y)
    f[:, 2] = z_tip
    reached = f + offset
    err = np.linalg.norm(reached - target, axis=1)
    yaw0 = natural_yaw(target, shoulder)
    cost = np.round(err, 4) + 1e-5 * (np.abs(np.degrees(ps) - yaw0) + np.abs(np.degrees(th) - REST_PITCH_DEG))
    i = int(np.argmin(cost))
    return {"fingertip": f[i], "pitch_deg": float(np.degrees(th[i])), "yaw_deg": float(np.degrees(ps[i])),
            "centre": reached[i], "error_m": float(err[i])}


def piano_plan(cfg: PianoHumanConfig, keyboard_position, rng: np.random.Generator,
               press_points: dict) -> tuple[Waypoints, list]:
    """The fingertip's waypoints (x, y, z in the world, m; the hand's yaw and pitch, deg) and
    the notes asked: [(press start s, note, key, press pose)].

    ``press_points``: key index -> where the hand centre should be at the bottom of a press
    of that key (world, m): the robot's own hand centre when it pressed that key in its
    babbling (``observe.robot_press_points``), so that matching the demonstrator's hand in
    the image means pressing the same key. Each press's pose is ``press_pose``'s.

    Note i's period starts at lead_in + i note_period (PAUSE before it, the fingertip leaves
    the previous hover point): it reaches the key's hover point move_time later, waits,
    goes down (press_time), holds, comes back up (press_time) and pauses PAUSE.
    """
    notes = piano.notes()
    shoulder = np.asarray(cfg.shoulder_position, dtype=float)
    rest_tip = np.asarray(cfg.rest_position, dtype=float)
    rest = np.array([*rest_tip, natural_yaw(rest_tip, shoulder), REST_PITCH_DEG])
    times, points, asked = [0.0, cfg.lead_in - PAUSE], [rest, rest], []
    for i, note in enumerate(cfg.melody):
        key = notes.index(note)
        if key not in press_points:
            raise ValueError(f"no press point for key {key} (note {note})")
        target = (np.asarray(press_points[key], dtype=float) + np.asarray(cfg.reference_offset, dtype=float)
                  + np.array([rng.uniform(-0.5, 0.5) * cfg.jitter, 0, 0]))
        pose = press_pose(key, target, keyboard_position, cfg, shoulder)
        tip = pose["fingertip"]
        top_z = key_top(key, keyboard_position)[2] + hand_geometry()["fingertip"][1]
        angles = [pose["yaw_deg"], pose["pitch_deg"]]
        hover = np.array([tip[0], tip[1], top_z + cfg.hover_height + rng.uniform(0, 1) * cfg.jitter, *angles])
        down = np.array([tip[0], tip[1], top_z - cfg.press_depth, *angles])
        start = cfg.lead_in + i * cfg.note_period
        press = start + cfg.note_period - PAUSE - 2 * cfg.press_time - cfg.hold
        for tt, pt in ((start + cfg.move_time, hover), (press, hover), (press + cfg.press_time, down),
                       (press + cfg.press_time + cfg.hold, down), (press + 2 * cfg.press_time + cfg.hold, hover)):
            times.append(tt)
            points.append(pt)
        asked.append((press, int(note), key, {**pose, "target": target}))
    end = cfg.lead_in + len(cfg.melody) * cfg.note_period
    times += [end + max(cfg.lead_out - 0.5, 0.5 * cfg.lead_out), cfg.duration()]
    points += [rest, rest]
    return Waypoints(times, points), asked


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


class FreePath:
    """A smooth, human-like hand path: per axis a sum of sines of random frequency and phase,
    scaled so that its largest excursion is the axis' amplitude; the hand turns likewise."""

    def __init__(self, cfg: FreeMotionConfig, rng: np.random.Generator):
        self.cfg = cfg
        k = cfg.components
        self.freq = rng.uniform(cfg.min_frequency, cfg.max_frequency, size=(6, k))
        self.phase = rng.uniform(0, 2 * math.pi, size=(6, k))
        weight = rng.uniform(0.5, 1.0, size=(6, k))
        self.weight = weight / weight.sum(axis=1, keepdims=True)  # |sum| <= 1 on every axis
        self.scale = np.array([*cfg.amplitude, *cfg.turn_deg], dtype=float)

    def _signal(self, t: float) -> np.ndarray:
        return self.scale * (self.weight * np.sin(2 * math.pi * self.freq * t + self.phase)).sum(axis=1)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(hand centre, world; hand rotation) at time t."""
        s = self._signal(t)
        rot = playing_rotation(FINGER_PITCH_DEG + s[4], s[3], s[5])
        centre = np.asarray(self.cfg.centre, dtype=float) + s[:3]
        return centre, rot


class WorkspacePath:
    """A person's hand reaching from place to place within the robot's reach: waypoints drawn
    (from the seed) among the robot's own babbled hand positions (``points``, world m), each
    ``reach_distance`` from the last, with every point of the straight move between them within
    ``workspace_tolerance`` of a babbled position (else the nearest-to-tolerance of 40 draws),
    joined by minimum-jerk moves at ``reach_speed`` on average, with a pause at each; the hand
    turns as FreePath's (sines about the playing orientation)."""

    TRIES = 40
    CHECKS = 9  # points checked along a move

    def __init__(self, cfg: FreeMotionConfig, rng: np.random.Generator, points):
        from scipy.spatial import cKDTree

        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(pts) < 2:
            raise ValueError("the workspace path needs at least two babbled hand positions")
        self.cfg, self.points = cfg, pts
        tree = cKDTree(pts)
        lo, hi = cfg.reach_distance
        s = np.linspace(0.0, 1.0, self.CHECKS)[:, None]
        cur = pts[rng.integers(len(pts))]
        times, way, t = [0.0], [cur], 0.0
        while t < cfg.duration:
            best, best_gap = None, np.inf
            for _ in range(self.TRIES):
                cand = pts[rng.integers(len(pts))]
                d = float(np.linalg.norm(cand - cur))
                if not lo <= d <= hi:
                    continue
                gap = float(tree.query(cur + s * (cand - cur))[0].max())
                if gap < best_gap:
                    best, best_gap = cand, gap
                if gap <= cfg.workspace_tolerance:
                    break
            if best is None:  # nothing at that distance among the draws: the farthest-within-max neighbour
                near = tree.query_ball_point(cur, hi)
                best = pts[near[int(rng.integers(len(near)))]] if near else pts[rng.integers(len(pts))]
            d = float(np.linalg.norm(best - cur))
            t += max(d / cfg.reach_speed, 0.5)
            times.append(t)
            way.append(best)
            pause = float(rng.uniform(*cfg.pause))
            if pause > 0:
                t += pause
                times.append(t)
                way.append(best)
            cur = best
        self.way = Waypoints(times, way)
        k = cfg.components
        self.freq = rng.uniform(cfg.min_frequency, cfg.max_frequency, size=(3, k))
        self.phase = rng.uniform(0, 2 * math.pi, size=(3, k))
        weight = rng.uniform(0.5, 1.0, size=(3, k))
        self.weight = weight / weight.sum(axis=1, keepdims=True)
        self.turn = np.asarray(cfg.turn_deg, dtype=float)

    def distance_to_workspace(self, times) -> np.ndarray:
        """m from the path's points at ``times`` to the nearest babbled hand position."""
        from scipy.spatial import cKDTree

        return cKDTree(self.points).query(np.array([self.way.at(float(t)) for t in times]))[0]

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        a = self.turn * (self.weight * np.sin(2 * math.pi * self.freq * t + self.phase)).sum(axis=1)
        return self.way.at(t), playing_rotation(FINGER_PITCH_DEG + a[1], a[0], a[2])


# --- the agents -------------------------------------------------------------------------

def _joint_map(body: int, client: int) -> dict[str, int]:
    n = p.getNumJoints(body, physicsClientId=client)
    return {p.getJointInfo(body, j, physicsClientId=client)[1].decode(): j for j in range(n)}


def _link_map(body: int, client: int) -> dict[str, int]:
    n = p.getNumJoints(body, physicsClientId=client)
    out = {p.getBodyInfo(body, physicsClientId=client)[0].decode(): -1}
    out.update({p.getJointInfo(body, j, physicsClientId=client)[12].decode(): j for j in range(n)})
    return out


class HumanArmBody:
    """The human arm loaded in one client."""

    def __init__(self, client: int, shoulder_position):
        self.client = client
        self.id = p.loadURDF(str(HUMAN_ARM_URDF), basePosition=[float(v) for v in shoulder_position],
                             useFixedBase=True, physicsClientId=client)
        jmap = _joint_map(self.id, client)
        self.joints = [jmap[j] for j in HUMAN_JOINTS]
        self.hand = _link_map(self.id, client)[HAND_LINK]
        infos = [p.getJointInfo(self.id, j, physicsClientId=client) for j in self.joints]
        self.lower = [i[8] for i in infos]
        self.upper = [i[9] for i in infos]

    def set_positions(self, q) -> None:
        for j, a in zip(self.joints, q):
            p.resetJointState(self.id, j, float(a), physicsClientId=self.client)

    def positions(self) -> list[float]:
        return [s[0] for s in p.getJointStates(self.id, self.joints, physicsClientId=self.client)]

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        s = p.getLinkState(self.id, self.hand, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(s[4]), np.array(p.getMatrixFromQuaternion(s[5])).reshape(3, 3)


class PianoHuman:
    """A person playing a melody on the babbling scene's keyboard: physics and control."""

    name = "piano_human"

    def __init__(self, scene: SceneConfig, cfg: PianoHumanConfig, rng: np.random.Generator, press_points: dict):
        self.cfg = cfg
        self.physics = p.connect(p.DIRECT)
        pc = self.physics
        # the babbling Scene's physics settings
        p.setPhysicsEngineParameter(fixedTimeStep=1.0 / scene.physics_rate, deterministicOverlappingPairs=1,
                                    physicsClientId=pc)
        p.setGravity(0, 0, -9.81, physicsClientId=pc)
        self.piano = Piano(pc, scene.keyboard_position)
        self.arm = HumanArmBody(pc, cfg.shoulder_position)
        self.path, self.asked = piano_plan(cfg, scene.keyboard_position, rng, press_points)
        geo = hand_geometry()
        self.tip = geo["fingertip"][0]  # fingertip centre, hand link frame
        self.physics_rate = scene.physics_rate
        self.step_count = 0
        self.arm.set_positions(HUMAN_REST)
        q0 = self.solve(self.path.at(0.0), iterations=3)
        self.arm.set_positions(q0)
        self.command(0.0)

    @property
    def time(self) -> float:
        return self.step_count / self.physics_rate

    def solve(self, target, iterations: int = 1) -> list[float]:
        """Joint targets (rad) putting the fingertip at ``target[:3]`` in the playing pose,
        the hand turned by ``target[3]`` deg about the vertical and pitched ``target[4]`` deg."""
        rot = playing_rotation(float(target[4]), float(target[3]))
        wrist = np.asarray(target[:3]) - rot @ self.tip
        a = self.arm
        for _ in range(iterations):
            q = p.calculateInverseKinematics(
                a.id, a.hand, wrist.tolist(), quat_from_matrix(rot), lowerLimits=a.lower, upperLimits=a.upper,
                jointRanges=[u - l for l, u in zip(a.lower, a.upper)], restPoses=list(HUMAN_REST),
                maxNumIterations=200, residualThreshold=1e-6, physicsClientId=self.physics)
            if iterations > 1:
                a.set_positions(q)
        return list(q)

    def command(self, t: float) -> None:
        q = self.solve(self.path.at(t))
        a = self.arm
        p.setJointMotorControlArray(a.id, a.joints, p.POSITION_CONTROL, targetPositions=q,
                                    forces=[HUMAN_FORCE[j] for j in HUMAN_JOINTS], physicsClientId=self.physics)

    def step(self):
        """One physics step; the MIDI events it caused."""
        self.piano.apply_springs()
        p.stepSimulation(physicsClientId=self.physics)
        self.step_count += 1
        return self.piano.detect(self.step_count)

    def view_state(self) -> tuple[list[float], list[float]]:
        """What an ObserverView needs: the arm's joints (rad) and the keys (m)."""
        return self.arm.positions(), self.piano.positions().tolist()

    def fingertip(self) -> np.ndarray:
        pos, rot = self.arm.hand_pose()
        return pos + rot @ self.tip

    def sounding(self) -> list[int]:
        return [n for n, on in zip(self.piano.notes, self.piano.sounding) if on]

    def close(self) -> None:
        try:
            p.disconnect(physicsClientId=self.physics)
        except p.error:
            pass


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


# --- the robot's eyes -------------------------------------------------------------------

def robot_rest_joints() -> list[float]:
    """The robot's arm and wrist joints (rad, View.mirrored order) during an observation."""
    return [math.radians(ROBOT_REST_DEG[j]) for j in JOINTS] + [0.0] * len(WRIST_JOINTS)


class ObserverView(View):
    """The babbling's render client (the same eyes and renderer) with the robot's arm at
    rest out of view and another agent drawn; ``ground_truth`` and ``look`` describe the
    other agent's hand. ``agent`` is "piano_human" (with the shoulder position) or
    "free_motion"."""

    def __init__(self, config: SceneConfig, agent: str, shoulder_position=None):
        super().__init__(config)
        super().set_state(robot_rest_joints(), [0.0] * piano.NUM_KEYS)
        self.agent = agent
        self.robot_pixels_seen = {n: 0 for n in self.eyes}  # robot pixels in the last look()
        if agent == "piano_human":
            self.human = HumanArmBody(self.client, shoulder_position)
            self.body, self.hand_link = self.human.id, self.human.hand
            self.hand_point = hand_centre(HUMAN_ARM_URDF)
        elif agent == "free_motion":
            self.human = None
            self.body = p.loadURDF(str(GLOVE_URDF), useFixedBase=True, physicsClientId=self.client)
            self.hand_link = -1
            self.hand_point = hand_centre(GLOVE_URDF)
        else:
            raise ValueError(f"unknown agent {agent!r}")

    def set_state(self, agent_state, keys) -> None:
        """The other agent's state (joints, or the glove's pose) and the keys (m)."""
        if self.human is not None:
            self.human.set_positions(agent_state)
        else:
            p.resetBasePositionAndOrientation(self.body, agent_state[:3], agent_state[3:],
                                              physicsClientId=self.client)
        self.piano.set_positions(keys)

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        if self.human is not None:
            return self.human.hand_pose()
        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return np.array(pos), np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)

    def hand_position(self) -> np.ndarray:
        pos, rot = self.hand_pose()
        return pos + rot @ self.hand_point

    def robot_hand_position(self) -> np.ndarray:
        return View.hand_position(self)

    def look(self, name: str):
        """The image, the other agent's hand pixels and their centroid (as View.look)."""
        rgb, seg = cameras.render(self.eyes[name], self.client)
        mask = cameras.link_mask(seg, self.body, self.hand_link)
        hand_px = int(mask.sum())
        if hand_px:
            rows, cols = np.nonzero(mask)
            visible = (float(cols.mean() + 0.5), float(rows.mean() + 0.5))
        else:
            visible = (float("nan"), float("nan"))
        self.robot_pixels_seen[name] = int(((seg >= 0) & ((seg & ((1 << 24) - 1)) == self.robot.id)).sum())
        return rgb, hand_px, visible

    def robot_pixels(self, name: str) -> int:
        """Pixels of any robot link in this eye's image (the robot's arm must show in neither)."""
        _, seg = cameras.render(self.eyes[name], self.client)
        return int(((seg >= 0) & ((seg & ((1 << 24) - 1)) == self.robot.id)).sum())

    def robot_hand_in_view(self) -> dict[str, bool]:
        hand = self.robot_hand_position()
        return {n: bool(e.sees(*e.project(hand))) for n, e in self.eyes.items()}
