"""`python -m pipeline observe`: the robot watches other agents, recorded to MCAP.

Two demonstrations (pipeline/simulation/others.py), each seen only through the robot's own
eyes: the babbling's cameras, renderer, image format, sample rate and keyboard (the
`babble:` section), with the robot's arm at rest out of both views:

- ``piano_human``: a person's arm plays a melody on the keyboard; ``/midi`` holds the
  notes it sounds (the keys demonstrated).
- ``free_motion``: a person's gloved hand moves through the air in front of the robot,
  from one place the robot's own hand reached in its babbling to another (``--babbling``:
  its hand positions), so within what the robot can reach (``free_motion.path: sines``: the
  earlier path about a centre, partly outside the babbled region).

Each file has the babbling file's camera topics and schemas, ``/tf``, ``/ground_truth/hand``
(the OTHER agent's hand), ``/piano/keys`` and ``/midi``, and a metadata record ``observe``;
no robot joint state, command or touch (the robot does not move and its arm is out of
view). Timing as the babbling capture's (record.py): sample k at k / sample_rate; the
other agent's command at control_rate, MIDI events at every physics step. The same params
give the same bytes.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pipeline.capture import config as babble_config, mcap_io
from pipeline.capture.config import BabbleConfig
from pipeline.capture.record import (CLOCK, camera_metadata, keyboard_metadata, ns, scene_config, versions,
                                     Frames, write_cameras, write_ground_truth, write_keys,
                                     write_midi)
from pipeline.capture.reading import iter_messages
from pipeline.capture.render_worker import snapshot
from pipeline.errors import DataError, ParamError
from pipeline.io import atomic_file, sha256
from pipeline.params import from_dict, load_yaml, require
from pipeline.simulation import others, piano
from pipeline.simulation.others import FreeMotionConfig, PianoHumanConfig

log = logging.getLogger("pipeline.observe")

SECTION = "observe"
AGENTS = ("piano_human", "free_motion")
TOPICS = ("/camera/left/image", "/camera/right/image", "/camera/left/calibration", "/camera/right/calibration",
          "/tf", "/midi", "/piano/keys", "/ground_truth/hand")
ARM_REACH = 0.30 + 0.26  # m, shoulder to wrist fully stretched (human_arm.urdf)
# the `babble:` keys an observation uses (its scene): nothing else of the babbling reaches it
SCENE_KEYS = ("sample_rate", "control_rate", "physics_rate", "eye_tilt", "eye_version", "near_plane",
              "far_plane", "keyboard_position", "image_format", "jpeg_quality")


@dataclass(frozen=True)
class ObserveConfig:
    seed: int = 0
    agents: tuple[str, ...] = AGENTS  # the demonstrations recorded, one file each
    piano_human: PianoHumanConfig = field(default_factory=PianoHumanConfig)
    free_motion: FreeMotionConfig = field(default_factory=FreeMotionConfig)

    def to_dict(self) -> dict:
        d = asdict(self)
        return json.loads(json.dumps(d))  # tuples -> lists


def _vector(key: str, value, n: int, source: str) -> None:
    require(len(value) == n and all(math.isfinite(v) for v in value), key,
            f"expected {n} finite numbers, got {list(value)}", source)


def from_params(raw: dict, source: str = "params.yaml") -> ObserveConfig:
    s = SECTION
    cfg = from_dict(ObserveConfig, raw.get(s), s, source)
    require(cfg.seed >= 0, f"{s}.seed", "expected an integer >= 0", source)
    require(len(cfg.agents) > 0, f"{s}.agents", f"expected a non-empty list of {list(AGENTS)}", source)
    for i, a in enumerate(cfg.agents):
        require(a in AGENTS, f"{s}.agents[{i}]", f"unknown agent {a!r}; expected one of {list(AGENTS)}", source)
    require(len(set(cfg.agents)) == len(cfg.agents), f"{s}.agents", "agents must be distinct", source)

    h, k = cfg.piano_human, f"{s}.piano_human"
    require(len(h.melody) > 0, f"{k}.melody", "expected a non-empty list of MIDI notes", source)
    for i, note in enumerate(h.melody):
        require(note in piano.notes(), f"{k}.melody[{i}]",
                f"note {note} is not on the keyboard; expected one of {piano.notes()}", source)
    for name in ("move_time", "press_time", "hold", "hover_height", "lead_in", "lead_out"):
        require(getattr(h, name) > 0, f"{k}.{name}", "expected a number > 0", source)
    require(h.lead_in > others.PAUSE, f"{k}.lead_in", f"expected more than {others.PAUSE} s", source)
    least = h.move_time + 2 * h.press_time + h.hold + others.PAUSE
    require(h.note_period >= least, f"{k}.note_period",
            f"expected at least move_time + 2 press_time + hold + {others.PAUSE} = {least:g} s", source)
    on_depth = piano.ON_FRACTION * piano.TRAVEL
    require(on_depth < h.press_depth <= 0.03, f"{k}.press_depth",
            f"expected a depth in ({on_depth:g}, 0.03] m (a note sounds past {on_depth:g} m)", source)
    require(0 <= h.jitter <= 0.02, f"{k}.jitter", "expected a number in [0, 0.02] m", source)
    _vector(f"{k}.shoulder_position", h.shoulder_position, 3, source)
    _vector(f"{k}.rest_position", h.rest_position, 3, source)
    for name, lo, hi in (("pitch_range_deg", -45, 80), ("yaw_range_deg", -90, 90)):
        r = getattr(h, name)
        _vector(f"{k}.{name}", r, 2, source)
        require(lo <= r[0] <= r[1] <= hi, f"{k}.{name}", f"expected [low, high] with {lo} <= low <= high <= {hi} deg", source)
    require(piano.ON_FRACTION <= h.reference_press <= 1.0, f"{k}.reference_press",
            f"expected a share of the key travel in [{piano.ON_FRACTION:g}, 1] (a note sounds past {piano.ON_FRACTION:g})",
            source)
    require(0 <= h.key_margin <= 0.03, f"{k}.key_margin", "expected a number in [0, 0.03] m", source)
    _vector(f"{k}.reference_offset", h.reference_offset, 3, source)
    require(all(abs(v) <= 0.03 for v in h.reference_offset), f"{k}.reference_offset",
            "expected [x, y, z] with each within 0.03 m (a correction to the robot's press points)", source)

    f, k = cfg.free_motion, f"{s}.free_motion"
    require(f.duration > 0, f"{k}.duration", "expected a number > 0 (s)", source)
    require(f.path in others.FREE_PATHS, f"{k}.path", f"expected one of {list(others.FREE_PATHS)}", source)
    _vector(f"{k}.reach_distance", f.reach_distance, 2, source)
    require(0 < f.reach_distance[0] <= f.reach_distance[1] <= 0.5, f"{k}.reach_distance",
            "expected [min, max] with 0 < min <= max <= 0.5 m", source)
    require(0 < f.reach_speed <= 0.5, f"{k}.reach_speed", "expected a speed in (0, 0.5] m/s (a human pace)", source)
    _vector(f"{k}.pause", f.pause, 2, source)
    require(0 <= f.pause[0] <= f.pause[1] <= 10, f"{k}.pause", "expected [min, max] with 0 <= min <= max <= 10 s",
            source)
    require(0 < f.workspace_tolerance <= 0.2, f"{k}.workspace_tolerance", "expected a distance in (0, 0.2] m", source)
    _vector(f"{k}.centre", f.centre, 3, source)
    _vector(f"{k}.amplitude", f.amplitude, 3, source)
    require(all(a >= 0 for a in f.amplitude), f"{k}.amplitude", "expected amplitudes >= 0 (m)", source)
    require(f.components >= 1, f"{k}.components", "expected an integer >= 1", source)
    require(0 < f.min_frequency <= f.max_frequency <= 1.0, f"{k}.max_frequency",
            "expected 0 < min_frequency <= max_frequency <= 1 Hz (a smooth, human-like motion)", source)
    _vector(f"{k}.turn_deg", f.turn_deg, 3, source)
    require(all(0 <= a <= 90 for a in f.turn_deg), f"{k}.turn_deg", "expected angles in [0, 90] deg", source)
    return cfg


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


def press_points_for(cfg: ObserveConfig, reference: dict, path, source: str = "params.yaml") -> dict:
    """key -> hand-centre point for every key of the melody; a DataError naming the key the
    robot never pressed (to the bottom) in its babbling."""
    notes = piano.notes()
    out = {}
    for i, note in enumerate(cfg.piano_human.melody):
        k = notes.index(note)
        if k not in reference:
            raise DataError(path, f"the robot never pressed key {k} (note {note}, {SECTION}.piano_human.melody[{i}] "
                            f"in {source}) to {cfg.piano_human.reference_press:g} of its travel in "
                            f"{MIN_REFERENCE_PRESSES}+ samples: no press point to demonstrate it at")
        out[k] = np.asarray(reference[k]["point"], dtype=float)
    return out


def check_reach(cfg: ObserveConfig, babble: BabbleConfig, press_points: dict, source: str = "params.yaml") -> None:
    """Every point the piano player's wrist is sent to is within its arm's reach."""
    if "piano_human" not in cfg.agents:
        return
    h = cfg.piano_human
    path, _ = others.piano_plan(h, babble.keyboard_position, np.random.default_rng(0), press_points)
    tip = others.hand_geometry()["fingertip"][0]
    shoulder = np.asarray(h.shoulder_position)
    for point in path.points:
        wrist = point[:3] - others.playing_rotation(float(point[4]), float(point[3])) @ tip
        d = float(np.linalg.norm(wrist - shoulder))
        require(0.15 <= d <= ARM_REACH - 0.02, f"{SECTION}.piano_human.shoulder_position",
                f"the wrist would have to reach {d:.2f} m from the shoulder (the arm reaches 0.15-"
                f"{ARM_REACH - 0.02:.2f} m) for the fingertip at {np.round(point[:3], 3).tolist()}", source)


def load(path) -> tuple[ObserveConfig, BabbleConfig]:
    """The `observe:` section and the `babble:` one (the scene: eyes, renderer, rates)."""
    raw = load_yaml(path)
    babble = babble_config.load(path)
    cfg = from_params(raw, str(path))
    return cfg, babble


def load_reference(cfg: ObserveConfig, babble: BabbleConfig, babbling, source: str = "params.yaml") -> dict:
    """From the babbling recording: the press points for the melody's keys (piano_human; checks
    the arm reaches every point of the plan) and the robot's hand positions (free_motion's
    workspace path). Empty when no agent needs it."""
    out = {}
    if "piano_human" in cfg.agents:
        reference = robot_press_points(babbling, cfg.piano_human.reference_press)
        points = press_points_for(cfg, reference, babbling, source)
        check_reach(cfg, babble, points, source)
        out.update({"points": points, "reference": reference})
    if "free_motion" in cfg.agents and cfg.free_motion.path == "workspace":
        out["workspace"] = robot_workspace(babbling)
    if out:
        out.update({"path": str(babbling), "sha256": sha256(babbling)})
    return out


# --- capture ----------------------------------------------------------------------------

@dataclass
class ObserveStats:
    agent: str
    samples: int = 0
    in_view: dict = field(default_factory=lambda: {"left": 0, "right": 0})
    both_in_view: int = 0
    robot_pixels: int = 0  # robot pixels over every image: 0 (its arm is out of view)
    notes_asked: list = field(default_factory=list)
    notes_played: list = field(default_factory=list)  # note_on notes, in order
    asked: list = field(default_factory=list)  # the plan's notes: (press time, note, key, press pose)
    seconds: float = 0.0


def samples_of(agent: str, cfg: ObserveConfig, babble: BabbleConfig) -> int:
    duration = cfg.piano_human.duration() if agent == "piano_human" else cfg.free_motion.duration
    return int(math.floor(duration * babble.sample_rate + 1e-9)) + 1


def make_agent(agent: str, cfg: ObserveConfig, babble: BabbleConfig, reference: dict | None = None):
    rng = np.random.default_rng([cfg.seed, AGENTS.index(agent)])
    sc = scene_config(babble)
    if agent == "piano_human":
        if not reference:
            raise ValueError("piano_human needs the press points (load_reference)")
        return others.PianoHuman(sc, cfg.piano_human, rng, reference["points"])
    if cfg.free_motion.path == "workspace" and not (reference and "workspace" in reference):
        raise ValueError("free_motion's workspace path needs the babbled hand positions (load_reference)")
    return others.FreeHand(sc, cfg.free_motion, rng, (reference or {}).get("workspace"))


def _round(x, nd=4) -> list:
    return [round(float(v), nd) for v in x]


def _metadata(agent, cfg: ObserveConfig, babble: BabbleConfig, eyes, actor, reference) -> dict:
    if agent == "piano_human":
        model = {"urdf": others.HUMAN_ARM_URDF.name, "joints": list(others.HUMAN_JOINTS),
                 "shoulder_position_m": list(cfg.piano_human.shoulder_position)}
        demo = {"notes_asked": [{"time": round(t, 6), "note": n, "key": k,
                                 "hand_centre_target_m": _round(pose["target"]),
                                 "hand_centre_planned_m": _round(pose["centre"]),
                                 "fingertip_bottom_m": _round(pose["fingertip"]),
                                 "pitch_deg": round(pose["pitch_deg"], 2), "yaw_deg": round(pose["yaw_deg"], 2),
                                 "planned_error_m": round(pose["error_m"], 5)} for t, n, k, pose in actor.asked],
                "press_reference": {"path": Path(reference["path"]).name, "sha256": reference["sha256"],
                                    "reference_press": cfg.piano_human.reference_press,
                                    "keys": {str(k): {"hand_centre_m": _round(r["point"]), "samples": r["samples"]}
                                             for k, r in sorted(reference["reference"].items())}}}
    else:
        model = {"urdf": others.GLOVE_URDF.name}
        f = cfg.free_motion
        if f.path == "workspace":
            times = np.arange(samples_of(agent, cfg, babble)) / babble.sample_rate
            dist = actor.path.distance_to_workspace(times)
            demo = {"path": "reaches between the robot's babbled hand positions (free_motion params), from the seed",
                    "workspace": {"path": Path(reference["path"]).name, "sha256": reference["sha256"],
                                  "babbled_positions": int(len(reference["workspace"])),
                                  "waypoints": int(len(actor.path.way.times)),
                                  "distance_to_babbled_m": {"median": round(float(np.median(dist)), 4),
                                                            "p95": round(float(np.percentile(dist, 95)), 4),
                                                            "max": round(float(dist.max()), 4)},
                                  "share_farther_than_5cm": round(float((dist > 0.05).mean()), 4)}}
        else:
            demo = {"path": "sums of sines per axis (free_motion params), from the seed"}
    return {
        "agent": agent,
        "params": json.dumps(cfg.to_dict(), sort_keys=True),
        "seed": cfg.seed,
        "scene": json.dumps({k: babble.to_dict()[k] for k in SCENE_KEYS}, sort_keys=True),  # eyes, renderer, rates
        "versions": json.dumps(versions(), sort_keys=True),
        "agent_model": json.dumps(model, sort_keys=True),
        "hand_centre_m": json.dumps([round(float(v), 6) for v in others.hand_centre(
            others.HUMAN_ARM_URDF if agent == "piano_human" else others.GLOVE_URDF)]),
        "demonstration": json.dumps(demo, sort_keys=True),
        "robot_arm_deg": json.dumps(others.ROBOT_REST_DEG, sort_keys=True),
        "camera": camera_metadata(babble, eyes),
        "keyboard": keyboard_metadata(babble),
        "samples": samples_of(agent, cfg, babble),
        "clock": CLOCK,
    }


def capture(agent: str, cfg: ObserveConfig, babble: BabbleConfig, stream, progress=None,
            reference: dict | None = None) -> ObserveStats:
    """Record one demonstration to an open binary ``stream``; piano_human needs ``reference``
    (``load_reference``: the robot's own press points)."""
    stats = ObserveStats(agent)
    start = time.perf_counter()
    actor = make_agent(agent, cfg, babble, reference)
    view = None
    try:
        view = others.ObserverView(scene_config(babble), agent, cfg.piano_human.shoulder_position)
        seen = view.robot_hand_in_view()
        if any(seen.values()):
            raise RuntimeError(f"the robot's own hand is in view at its rest pose ({seen})")
        stats.notes_asked = [a[1] for a in actor.asked]
        stats.asked = list(actor.asked)
        rec = mcap_io.Recording(stream, topics=TOPICS)
        frames = Frames(view.eyes)  # the robot at rest, its eyes: /tf at every sample
        frames.write_model(rec)
        rec.metadata(SECTION, _metadata(agent, cfg, babble, view.eyes, actor, reference))
        n = samples_of(agent, cfg, babble)
        for k in range(n):
            t_ns = ns(actor.time)
            state, keys = actor.view_state()
            sounding = actor.sounding()
            shot = snapshot(view, state, keys, babble.image_format, babble.jpeg_quality)
            midi = []
            if k < n - 1:  # the recording ends at the last sample
                for _ in range(babble.controls_per_sample):
                    actor.command(actor.time)
                    for _ in range(babble.steps_per_control):
                        midi.extend(actor.step())
            write_cameras(rec, babble, view.eyes, t_ns, shot)
            frames.write(rec, t_ns, others.robot_rest_joints())
            write_keys(rec, t_ns, keys, sounding)
            write_ground_truth(rec, view.eyes, t_ns, shot)
            write_midi(rec, midi, babble.physics_rate)

            stats.samples += 1
            gt = shot["ground_truth"]
            for e in stats.in_view:
                stats.in_view[e] += bool(gt[e][3])
            stats.both_in_view += bool(gt["left"][3] and gt["right"][3])
            stats.robot_pixels += sum(view.robot_pixels_seen.values())
            stats.notes_played += [ev.note for ev in midi if ev.kind == "note_on"]
            if progress is not None:
                progress(1)
        rec.finish()
    finally:
        actor.close()
        if view is not None:
            view.close()
    stats.seconds = time.perf_counter() - start
    return stats


def capture_to(agent: str, cfg: ObserveConfig, babble: BabbleConfig, path, progress=None,
               reference: dict | None = None) -> ObserveStats:
    """Capture to ``path`` atomically: an interrupted capture leaves nothing there."""
    with atomic_file(path) as stream:
        return capture(agent, cfg, babble, stream, progress=progress, reference=reference)


# --- the stage --------------------------------------------------------------------------

def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file (its observe: and babble: sections)")
    parser.add_argument("--out-dir", default="data/raw/others", help="one <agent>.mcap per demonstration here")
    parser.add_argument("--babbling", default="data/raw/babbling.mcap",
                        help="the robot's babbling recording: where its hand is when it presses each key (piano_human)")


def run(args) -> int:
    cfg, babble = load(args.params)
    reference = load_reference(cfg, babble, args.babbling, str(args.params))
    if reference.get("points"):
        log.info("press points from %s (sha256 %s…): %s", args.babbling, reference["sha256"][:12],
                 {int(k): [round(float(v), 3) for v in p] for k, p in reference["points"].items()})
    if "workspace" in reference:
        log.info("free_motion workspace: %d babbled hand positions from %s", len(reference["workspace"]), args.babbling)
    log.info("observe params %s", json.dumps(cfg.to_dict(), sort_keys=True))
    log.info("seed %d; scene from babble: %g Hz samples, %s images", cfg.seed, babble.sample_rate, babble.image_format)
    log.info("versions %s", json.dumps(versions(), sort_keys=True))
    out = Path(args.out_dir)
    for agent in cfg.agents:
        n = samples_of(agent, cfg, babble)
        with tqdm(total=n, unit="sample", desc=agent) as bar:
            stats = capture_to(agent, cfg, babble, out / f"{agent}.mcap", progress=bar.update, reference=reference)
        log.info("wrote %s: %d samples (%.0f s simulated) in %.1f s; hand in view: left %.1f%%, right %.1f%%, "
                 "both %.1f%%; robot pixels %d", out / f"{agent}.mcap", stats.samples, stats.samples / babble.sample_rate,
                 stats.seconds, 100 * stats.in_view["left"] / stats.samples,
                 100 * stats.in_view["right"] / stats.samples, 100 * stats.both_in_view / stats.samples,
                 stats.robot_pixels)
        if agent == "piano_human":
            log.info("notes asked %s; played %s; planned hand centre at the press bottoms vs the targets: %s m",
                     stats.notes_asked, stats.notes_played, [round(float(a[3]["error_m"]), 4) for a in stats.asked])
    return 0


__all__ = ["ObserveConfig", "from_params", "load", "capture", "capture_to", "ParamError"]
