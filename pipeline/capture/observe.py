"""`python -m pipeline observe`: the robot watches other agents, recorded to MCAP.

The demonstrations (pipeline/capture/agents/: one module per agent, found by name), each
seen only through the robot's own eyes: the babbling's cameras, renderer, image format, sample rate and keyboard (the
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
from dataclasses import asdict, dataclass, field, make_dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pipeline.capture import config as babble_config, mcap_io
from pipeline.capture.config import BabbleConfig
from pipeline.capture.record import (CLOCK, camera_metadata, keyboard_metadata, ns, scene_config, step_sample, versions,
                                     Frames, write_cameras, write_ground_truth, write_keys,
                                     write_midi)
from pipeline.capture.render_worker import snapshot
from pipeline.errors import ParamError
from pipeline.io import atomic_file, sha256
from pipeline.params import from_dict, load_yaml, require
from pipeline.capture import agents
from pipeline.simulation.human_body import hand_centre
from pipeline.simulation.observer import ROBOT_REST_DEG, ObserverView, robot_rest_joints

log = logging.getLogger("pipeline.observe")

SECTION = "observe"
AGENTS = agents.names()  # every agent of the registry, in stream order
TOPICS = ("/camera/left/image", "/camera/right/image", "/camera/left/calibration", "/camera/right/calibration",
          "/tf", "/midi", "/piano/keys", "/ground_truth/hand")
# the `babble:` keys an observation uses (its scene): nothing else of the babbling reaches it
SCENE_KEYS = ("sample_rate", "control_rate", "physics_rate", "eye_tilt", "eye_version", "near_plane",
              "far_plane", "keyboard_position", "image_format", "jpeg_quality")


def _to_dict(self) -> dict:
    d = asdict(self)
    return json.loads(json.dumps(d))  # tuples -> lists


# seed, agents (the demonstrations recorded, one file each) and one section per agent of the registry
ObserveConfig = make_dataclass(
    "ObserveConfig",
    [("seed", int, 0), ("agents", tuple[str, ...], AGENTS)]
    + [(a.name, a.config, field(default_factory=a.config)) for a in agents.registry().values()],
    frozen=True, namespace={"to_dict": _to_dict, "__module__": __name__})


def from_params(raw: dict, source: str = "params.yaml") -> ObserveConfig:
    s = SECTION
    cfg = from_dict(ObserveConfig, raw.get(s), s, source)
    require(cfg.seed >= 0, f"{s}.seed", "expected an integer >= 0", source)
    require(len(cfg.agents) > 0, f"{s}.agents", f"expected a non-empty list of {list(AGENTS)}", source)
    for i, a in enumerate(cfg.agents):
        agents.get(a, source, f"{s}.agents[{i}]")
    require(len(set(cfg.agents)) == len(cfg.agents), f"{s}.agents", "agents must be distinct", source)
    for name, agent in agents.registry().items():
        agent.validate(getattr(cfg, name), f"{s}.{name}", source)
    return cfg


def load(path) -> tuple[ObserveConfig, BabbleConfig]:
    """The `observe:` section and the `babble:` one (the scene: eyes, renderer, rates)."""
    raw = load_yaml(path)
    babble = babble_config.load(path)
    cfg = from_params(raw, str(path))
    return cfg, babble


def load_reference(cfg: ObserveConfig, babble: BabbleConfig, babbling, source: str = "params.yaml") -> dict:
    """From the babbling recording: what each agent recorded needs (piano_human: the press points
    for the melody's keys; free_motion: the robot's hand positions, its workspace path). Empty
    when no agent needs it."""
    out = {}
    for name, agent in agents.registry().items():
        if name in cfg.agents:
            out.update(agent.load_reference(getattr(cfg, name), babble, babbling, source))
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
    duration = agents.get(agent).duration(getattr(cfg, agent))
    return int(math.floor(duration * babble.sample_rate + 1e-9)) + 1


def make_agent(agent: str, cfg: ObserveConfig, babble: BabbleConfig, reference: dict | None = None):
    spec = agents.get(agent)
    rng = np.random.default_rng([cfg.seed, spec.stream])
    return spec.make(scene_config(babble), getattr(cfg, agent), rng, reference)


def _metadata(agent, cfg: ObserveConfig, babble: BabbleConfig, eyes, actor, reference) -> dict:
    spec, own = agents.get(agent), getattr(cfg, agent)
    times = np.arange(samples_of(agent, cfg, babble)) / babble.sample_rate
    return {
        "agent": agent,
        "params": json.dumps(cfg.to_dict(), sort_keys=True),
        "seed": cfg.seed,
        "scene": json.dumps({k: babble.to_dict()[k] for k in SCENE_KEYS}, sort_keys=True),  # eyes, renderer, rates
        "versions": json.dumps(versions(), sort_keys=True),
        "agent_model": json.dumps(spec.model(own), sort_keys=True),
        "hand_centre_m": json.dumps([round(float(v), 6) for v in hand_centre(spec.urdf)]),
        "demonstration": json.dumps(spec.demonstration(own, actor, reference, times), sort_keys=True),
        "robot_arm_deg": json.dumps(ROBOT_REST_DEG, sort_keys=True),
        "camera": camera_metadata(babble, eyes),
        "keyboard": keyboard_metadata(babble),
        "samples": samples_of(agent, cfg, babble),
        "clock": CLOCK,
    }


def capture(agent: str, cfg: ObserveConfig, babble: BabbleConfig, stream, progress=None,
            reference: dict | None = None) -> ObserveStats:
    """Record one demonstration to an open binary ``stream``; ``reference``: ``load_reference``'s
    (piano_human: the robot's own press points; free_motion's workspace path: its hand positions)."""
    stats = ObserveStats(agent)
    start = time.perf_counter()
    actor = make_agent(agent, cfg, babble, reference)
    view = None
    try:
        view = ObserverView(scene_config(babble), agents.get(agent).figure(getattr(cfg, agent)))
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
            midi = [] if k == n - 1 else step_sample(  # the recording ends at the last sample
                babble.controls_per_sample, babble.steps_per_control, lambda c: actor.command(actor.time), actor.step)
            write_cameras(rec, babble, view.eyes, t_ns, shot)
            frames.write(rec, t_ns, robot_rest_joints())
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
    for agent in agents.registry().values():
        agent.log_reference(reference, args.babbling, log)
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
        agents.get(agent).log_capture(stats, log)
    return 0


__all__ = ["ObserveConfig", "from_params", "load", "capture", "capture_to", "ParamError"]
