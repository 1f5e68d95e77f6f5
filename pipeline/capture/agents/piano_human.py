"""``piano_human``: a person playing a melody on the babbling scene's keyboard.

A seated adult's right arm (``assets/human_arm.urdf``) across the keyboard from the robot, in
a physics client with the same dynamic keyboard as the babbling scene. It presses each key
with its hand centre where the robot's hand centre was when the robot pressed that key in its
babbling (the press points, ``robot_press_points`` and ``press_pose``), so that matching its
hand in the images means pressing the same key. Its fingertip follows a minimum-jerk path
(hover above a key, press, hold, release) solved by PyBullet's IK and sent to position
motors, so the notes it sounds are the ones the keys detect, as for the robot. ``/midi``
holds the notes it sounds (the keys demonstrated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from pipeline.capture.reading import iter_messages
from pipeline.errors import DataError
from pipeline.params import require
from pipeline.simulation import piano
from pipeline.capture.agents import Agent, require_vector
from pipeline.simulation.human_body import (HUMAN_ARM_URDF, HUMAN_FORCE, HUMAN_JOINTS, HUMAN_REST, HAND_YAW_GAIN,
                                            HumanArmBody, hand_centre, hand_geometry, key_top, playing_rotation,
                                            quat_from_matrix)
from pipeline.simulation.paths import Waypoints
from pipeline.simulation.piano import Piano
from pipeline.simulation.scene import SceneConfig

ARM_REACH = 0.30 + 0.26  # m, shoulder to wrist fully stretched (human_arm.urdf)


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
    babbling (``robot_press_points``), so that matching the demonstrator's hand in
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



# --- the physics ----------------------------------------------------------------------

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



# --- the reference: the robot's own presses ---------------------------------------------

MIN_REFERENCE_PRESSES = 5  # samples of the robot pressing a key to the bottom, at least, for a press point


def robot_press_points(path, reference_press: float) -> dict:
    """Where the robot's hand centre is at the bottom of its own presses of each key, from a
    babbling recording: key index -> {"point": median /ground_truth/hand position_m (m) over
    the samples where that key is down at least ``reference_press`` of its travel, "samples"}.
    Keys pressed fewer than MIN_REFERENCE_PRESSES samples are left out."""
    keys, hand = {}, {}
    try:
        for topic, t, msg in iter_messages(path, ["/piano/keys", "/ground_truth/hand"]):
            if topic == "/piano/keys":
                keys[t] = msg["depression_m"]
            else:
                hand[t] = msg["position_m"]
    except FileNotFoundError:
        raise DataError(path, "no such file (the babbling recording: the robot's own key presses)") from None
    except (KeyError, TypeError) as exc:
        raise DataError(path, f"a /piano/keys or /ground_truth/hand message lacks {exc}") from None
    except Exception as exc:  # a damaged file
        raise DataError(path, f"not a readable recording ({type(exc).__name__}: {exc})") from None
    times = sorted(set(keys) & set(hand))
    if not times:
        raise DataError(path, "no sample with both /piano/keys and /ground_truth/hand (a babbling recording?)")
    dep = np.array([keys[t] for t in times], dtype=float)
    pos = np.array([hand[t] for t in times], dtype=float)
    if dep.ndim != 2 or dep.shape[1] != piano.NUM_KEYS or pos.shape[1:] != (3,):
        raise DataError(path, f"expected {piano.NUM_KEYS} key depressions and a 3-D hand position per sample",
                        column="/piano/keys")
    out = {}
    for k in range(piano.NUM_KEYS):
        down = dep[:, k] >= reference_press * piano.TRAVEL - 1e-9
        if down.sum() >= MIN_REFERENCE_PRESSES:
            out[k] = {"point": np.median(pos[down], axis=0), "samples": int(down.sum())}
    return out


def press_points_for(cfg: PianoHumanConfig, reference: dict, path, source: str = "params.yaml") -> dict:
    """key -> hand-centre point for every key of the melody; a DataError naming the key the
    robot never pressed (to the bottom) in its babbling."""
    notes = piano.notes()
    out = {}
    for i, note in enumerate(cfg.melody):
        k = notes.index(note)
        if k not in reference:
            raise DataError(path, f"the robot never pressed key {k} (note {note}, observe.piano_human.melody[{i}] "
                            f"in {source}) to {cfg.reference_press:g} of its travel in "
                            f"{MIN_REFERENCE_PRESSES}+ samples: no press point to demonstrate it at")
        out[k] = np.asarray(reference[k]["point"], dtype=float)
    return out


def check_reach(h: PianoHumanConfig, keyboard_position, press_points: dict, source: str = "params.yaml") -> None:
    """Every point the piano player's wrist is sent to is within its arm's reach."""
    path, _ = piano_plan(h, keyboard_position, np.random.default_rng(0), press_points)
    tip = hand_geometry()["fingertip"][0]
    shoulder = np.asarray(h.shoulder_position)
    for point in path.points:
        wrist = point[:3] - playing_rotation(float(point[4]), float(point[3])) @ tip
        d = float(np.linalg.norm(wrist - shoulder))
        require(0.15 <= d <= ARM_REACH - 0.02, "observe.piano_human.shoulder_position",
                f"the wrist would have to reach {d:.2f} m from the shoulder (the arm reaches 0.15-"
                f"{ARM_REACH - 0.02:.2f} m) for the fingertip at {np.round(point[:3], 3).tolist()}", source)


# --- the agent as the observe stage sees it ---------------------------------------------

def _round(x, nd=4) -> list:
    return [round(float(v), nd) for v in x]


class PianoHumanAgent(Agent):
    name = "piano_human"
    stream = 0
    config = PianoHumanConfig
    label = "Piano playing"
    urdf = HUMAN_ARM_URDF

    def validate(self, h: PianoHumanConfig, k: str, source: str) -> None:
        require(len(h.melody) > 0, f"{k}.melody", "expected a non-empty list of MIDI notes", source)
        for i, note in enumerate(h.melody):
            require(note in piano.notes(), f"{k}.melody[{i}]",
                    f"note {note} is not on the keyboard; expected one of {piano.notes()}", source)
        for name in ("move_time", "press_time", "hold", "hover_height", "lead_in", "lead_out"):
            require(getattr(h, name) > 0, f"{k}.{name}", "expected a number > 0", source)
        require(h.lead_in > PAUSE, f"{k}.lead_in", f"expected more than {PAUSE} s", source)
        least = h.move_time + 2 * h.press_time + h.hold + PAUSE
        require(h.note_period >= least, f"{k}.note_period",
                f"expected at least move_time + 2 press_time + hold + {PAUSE} = {least:g} s", source)
        on_depth = piano.ON_FRACTION * piano.TRAVEL
        require(on_depth < h.press_depth <= 0.03, f"{k}.press_depth",
                f"expected a depth in ({on_depth:g}, 0.03] m (a note sounds past {on_depth:g} m)", source)
        require(0 <= h.jitter <= 0.02, f"{k}.jitter", "expected a number in [0, 0.02] m", source)
        require_vector(f"{k}.shoulder_position", h.shoulder_position, 3, source)
        require_vector(f"{k}.rest_position", h.rest_position, 3, source)
        for name, lo, hi in (("pitch_range_deg", -45, 80), ("yaw_range_deg", -90, 90)):
            r = getattr(h, name)
            require_vector(f"{k}.{name}", r, 2, source)
            require(lo <= r[0] <= r[1] <= hi, f"{k}.{name}",
                    f"expected [low, high] with {lo} <= low <= high <= {hi} deg", source)
        require(piano.ON_FRACTION <= h.reference_press <= 1.0, f"{k}.reference_press",
                f"expected a share of the key travel in [{piano.ON_FRACTION:g}, 1] (a note sounds past "
                f"{piano.ON_FRACTION:g})", source)
        require(0 <= h.key_margin <= 0.03, f"{k}.key_margin", "expected a number in [0, 0.03] m", source)
        require_vector(f"{k}.reference_offset", h.reference_offset, 3, source)
        require(all(abs(v) <= 0.03 for v in h.reference_offset), f"{k}.reference_offset",
                "expected [x, y, z] with each within 0.03 m (a correction to the robot's press points)", source)

    def duration(self, h: PianoHumanConfig) -> float:
        return h.duration()

    def load_reference(self, h: PianoHumanConfig, babble, babbling, source: str) -> dict:
        """The press points for the melody's keys; checks the arm reaches every point of the plan."""
        reference = robot_press_points(babbling, h.reference_press)
        points = press_points_for(h, reference, babbling, source)
        check_reach(h, babble.keyboard_position, points, source)
        return {"points": points, "reference": reference}

    def log_reference(self, reference: dict, babbling, log) -> None:
        if reference.get("points"):
            log.info("press points from %s (sha256 %s…): %s", babbling, reference["sha256"][:12],
                     {int(k): [round(float(v), 3) for v in p] for k, p in reference["points"].items()})

    def make(self, scene, h: PianoHumanConfig, rng, reference: dict | None) -> PianoHuman:
        if not reference:
            raise ValueError("piano_human needs the press points (load_reference)")
        return PianoHuman(scene, h, rng, reference["points"])

    def figure(self, h: PianoHumanConfig):
        return lambda client: HumanArmBody(client, h.shoulder_position)

    def model(self, h: PianoHumanConfig) -> dict:
        return {"urdf": HUMAN_ARM_URDF.name, "joints": list(HUMAN_JOINTS), "shoulder_position_m": list(h.shoulder_position)}

    def demonstration(self, h: PianoHumanConfig, actor: PianoHuman, reference: dict | None, times) -> dict:
        return {"notes_asked": [{"time": round(t, 6), "note": n, "key": k,
                                 "hand_centre_target_m": _round(pose["target"]),
                                 "hand_centre_planned_m": _round(pose["centre"]),
                                 "fingertip_bottom_m": _round(pose["fingertip"]),
                                 "pitch_deg": round(pose["pitch_deg"], 2), "yaw_deg": round(pose["yaw_deg"], 2),
                                 "planned_error_m": round(pose["error_m"], 5)} for t, n, k, pose in actor.asked],
                "press_reference": {"path": Path(reference["path"]).name, "sha256": reference["sha256"],
                                    "reference_press": h.reference_press,
                                    "keys": {str(k): {"hand_centre_m": _round(r["point"]), "samples": r["samples"]}
                                             for k, r in sorted(reference["reference"].items())}}}

    def log_capture(self, stats, log) -> None:
        log.info("notes asked %s; played %s; planned hand centre at the press bottoms vs the targets: %s m",
                 stats.notes_asked, stats.notes_played, [round(float(a[3]["error_m"]), 4) for a in stats.asked])


AGENT = PianoHumanAgent()
