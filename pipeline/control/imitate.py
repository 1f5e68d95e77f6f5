"""`imitate`: the learned model and the Cartesian baseline imitate visual trajectories in a
closed loop in the simulator (paper, 3.3 and 4.4), with the hand tracker in the loop.

Targets: held-out babbling segments (test split) and the piano_human demonstration (an
observed table). Writes reports/metrics/imitation.json, and in --out-dir
trajectories.parquet (one row per target, controller and step) and notes.parquet (the MIDI
note-ons the robot played). Everything is computed before anything is written.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from tqdm import tqdm

from pipeline import layout, paper, params as P
from pipeline.capture import config as babble_config
from pipeline.control import scoring, targets as T
from pipeline.control.cartesian import POINTS, CartesianController, Kinematics, calibrate
from pipeline.control.config import COMMANDS, ImitateConfig, from_params
from pipeline.control.loop import ModelController, check_case, forward_case, run_target
from pipeline.control.plant import Plant
from pipeline.capture.record import scene_config
from pipeline.dataset import frames as frames_table
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.tables import TRAJECTORY, read_complete, write_table
from pipeline.errors import ParamError
from pipeline.io import write_json
from pipeline.models import check_model_params, load_checkpoint
from pipeline.models.inference import NumpyModel
from pipeline.perception import centre, config as track_config

log = logging.getLogger(__name__)

PAPER = paper.IMITATION  # Table 3's imitation rows, MSE% on the 4 v dims
TRAJECTORY_UNITS = {"time": "s", "target.v": "px", "v": "px", "v_true": "px", "q": "deg", "u": "deg/s"}


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file (imitate:, babble:, track:, cases:)")
    parser.add_argument("--model", default="models/mvae.pt", help="checkpoint of the controller model")
    parser.add_argument("--normalisation", default="data/processed/normalisation.json", help="normalisation.json of the dataset")
    parser.add_argument("--frames", default="data/processed/frames.parquet", help="babbling frames (targets, start poses)")
    parser.add_argument("--test", default="data/processed/test.parquet", help="test split: its rows are sample numbers")
    parser.add_argument("--others", default="data/processed/others/piano_human.parquet",
                        help="observed table of the piano demonstration")
    parser.add_argument("--metrics", default="reports/metrics/imitation.json", help="scores (JSON)")
    parser.add_argument("--out-dir", default="reports/imitation", help="trajectories.parquet and notes.parquet")


def _rows(run) -> list[dict]:
    """The run's steps as rows of trajectories.parquet (columns: tables.TRAJECTORY)."""
    return [dict(zip(TRAJECTORY, [run.target, run.controller, r["step"], r["time"], *r["target"], *r["v"],
                                  *r["v_true"], *r["q"], *r["u"], r["status"]], strict=True)) for r in run.rows]


def score(runs, half_range) -> dict:
    """Scores pooled over the runs' scored steps (status ok), and what was not scored."""
    rows = [r for run in runs for r in run.rows]
    ok = [r for r in rows if r["status"] == "ok"]
    tgt = np.array([r["target"] for r in ok]).reshape(-1, 4)
    got = np.array([r["v"] for r in ok]).reshape(-1, 4)
    true = np.array([r["v_true"] for r in ok]).reshape(-1, 4)
    out = scoring.vision(tgt, got, half_range)
    out["vs_tracked"] = dict(out)  # the same figures, named: the tracked hand against the target
    out["vs_ground_truth"] = scoring.vision(tgt, true, half_range)  # the true hand against the target
    out["tracker_error"] = scoring.vision(true, got, half_range)  # tracked against true, in the loop
    out["skipped"] = [{"target": run.target, "step": r["step"], "reason": r["status"].split(":", 1)[1]}
                      for run in runs for r in run.rows if r["status"].startswith("skipped:")]
    out["lost"] = [{"target": run.target, "step": r["step"]} for run in runs for r in run.rows if r["status"] == "lost"]
    out["stopped"] = {run.target: run.stopped for run in runs if run.stopped}
    out["steps_run"] = len(rows)
    out["clipped_controls"] = int(sum(run.clipped for run in runs))
    speed = int(sum(run.clipped_speed for run in runs))
    out["clipped_by"] = {"speed_limit": speed, "joint_box": out["clipped_controls"] - speed}  # updates
    return out


@dataclass
class Setup:
    """The stage's params, read and checked."""

    source: str  # the params file
    cfg: ImitateConfig
    babble: object  # the `babble:` section (rates, scene)
    track: object  # the `track:` section (the tracker in the loop)
    case: object  # cases.imitation: the control loop's input mask


@dataclass
class Inputs:
    """What the runs read: the model, the normalisation, the babbling frames and the targets."""

    norm: Normalisation
    net: object  # the model, frozen
    model_name: str | None
    frames_meta: dict
    train_mask: np.ndarray  # over the frames: the samples the test split leaves to training
    pool: pd.DataFrame  # the training frames the calibrated baseline's point is estimated from
    babbling: list  # the held-out babbling segments (targets)
    piano: object | None  # the piano demonstration (target), None when its table does not exist
    piano_missing: str | None  # why it was not run


@dataclass
class Rig:
    """The simulated robot and the controllers that drive it; ``close()`` when done."""

    plant: Plant
    kin: Kinematics
    calib: dict  # the calibrated baseline's point (calibrate's result)
    cart: CartesianController  # the paper's baseline: cfg.cartesian_point
    refs: list  # the Cartesian controllers on the other points, beside it
    controllers: list  # (name, make) per controller run on every target
    model: object  # command -> a ModelController

    def close(self) -> None:
        self.kin.close()
        self.plant.close()


def configure(args) -> Setup:
    prm = P.load(args.params, check_model_params)
    raw = prm.raw
    cfg = from_params(raw, prm.source)
    try:
        babble = babble_config.from_dict(raw.get("babble"))
    except ParamError as exc:
        raise ParamError(exc.key, exc.problem, prm.source) from None
    track = track_config.from_params(raw, prm.source)
    if "imitation" not in prm.cases:
        raise ParamError("cases.imitation", "missing: the control loop's input mask", prm.source)
    case = prm.cases["imitation"]
    check_case(case.present, prm.source)
    log.info("imitate params %s; seed %d", dataclasses.asdict(cfg), cfg.seed)
    torch.set_num_threads(1)
    torch.manual_seed(cfg.seed)
    return Setup(prm.source, cfg, babble, track, case)


def load(args, s: Setup) -> Inputs:
    cfg = s.cfg
    norm = Normalisation.load(args.normalisation)
    model, payload = load_checkpoint(args.model)
    net = NumpyModel(model, frozen=True)
    frames, frames_meta = frames_table.read(args.frames)
    _, test_samples, _ = read_complete(args.test)
    test_samples = np.asarray(test_samples, np.int64)
    sample = frames["sample"].to_numpy(np.int64)
    train_mask = ~np.isin(sample, test_samples) & ~np.isin(sample, test_samples - 1)
    pool = frames[train_mask & ~frames[["edge.L", "edge.R"]].to_numpy(bool).any(1)]  # blob off the border

    babbling = T.babbling(frames, test_samples, cfg.segment_steps, cfg.segments, cfg.seed, args.test)
    piano, piano_missing = None, None
    if args.others and Path(args.others).exists():
        piano = T.observed(args.others, "piano_human", frames, train_mask, s.babble.sample_rate, cfg.piano_start)
    else:
        piano_missing = f"{args.others} does not exist: the piano_human target was not run"
        log.warning(piano_missing)
    return Inputs(norm, net, payload.get("model"), frames_meta, train_mask, pool, babbling, piano, piano_missing)


def rig(args, s: Setup, inp: Inputs) -> Rig:
    """The plant, the arm's kinematics, the calibrated point and the controllers."""
    cfg = s.cfg
    plant = Plant(s.babble, s.track, centre.from_frames_meta(inp.frames_meta, s.track.point, args.frames))
    kin = Kinematics(scene_config(s.babble), plant.limits)
    log.info("arm reach from the shoulder %.3f m (+ margin %.3f m)", kin.reach, cfg.reach_margin)
    # the calibrated baseline's point: from the training frames' encoders and tracked v (no ground truth)
    calib = calibrate(kin, plant.eyes, inp.pool[frames_table.columns("q")].to_numpy(float),
                      inp.pool[T.V].to_numpy(float))
    kin.locals["calibrated"] = calib["offset_m"]
    log.info("calibrated hand point (r_hand frame) %s m from %d training frames (residual median %.1f mm, p95 %.1f mm); "
             "end effector %s, hand centre %s", np.round(calib["offset_m"], 4), calib["frames"],
             1e3 * calib["residual_median_m"], 1e3 * calib["residual_p95_m"], np.round(kin.locals["end_effector"], 4),
             np.round(kin.locals["hand_centre"], 4))
    prm = P.load(args.params, check_model_params)
    fwd, note = forward_case(prm, cfg.refine), int((prm.raw.get("dataset") or {}).get("highest_note", 76))
    model = lambda command: ModelController(inp.net, inp.norm, s.case.mask, command, plant.controls,  # noqa: E731
                                            cfg.command_gain, cfg.refine, fwd, lambda: plant.senses(note))
    period = 1.0 / s.babble.sample_rate
    cart = CartesianController(kin, plant.eyes, cfg, period, plant.dt_control)  # the paper's baseline: cfg.cartesian_point
    refs = [CartesianController(kin, plant.eyes, cfg, period, plant.dt_control, point=pt, name=f"cartesian_{pt}")
            for pt in POINTS if pt != cfg.cartesian_point]  # beside it
    controllers = [("model", lambda: model(cfg.command)), ("cartesian", lambda: cart),
                   *[(r.name, (lambda r=r: r)) for r in refs]]
    return Rig(plant, kin, calib, cart, refs, controllers, model)


def run_all(r: Rig, inp: Inputs, cfg: ImitateConfig, others: list[str]) -> tuple[dict, dict]:
    """Every controller on every target, and the model with each other command on the babbling
    targets: ({target kind: {controller: [Run]}}, {command: [Run]}). Closes the rig."""
    per_target = len(r.controllers)
    piano = inp.piano
    n_steps = (sum(len(t.v) - 1 for t in inp.babbling) * (per_target + len(others))
               + (per_target * (len(piano.v) - 1) if piano else 0))
    results: dict[str, dict[str, list]] = {t: {name: [] for name, _ in r.controllers} for t in ("babbling", "piano_human")}
    command_runs: dict[str, list] = {c: [] for c in others}
    reach = r.cart.reach
    try:
        with tqdm(total=n_steps, unit="step", desc="imitate") as bar:
            for tgt in inp.babbling:
                for name, make in r.controllers:
                    results["babbling"][name].append(run_target(r.plant, make(), tgt, cfg, bar.update, reach))
                for c in others:
                    command_runs[c].append(run_target(r.plant, r.model(c), tgt, cfg, bar.update, reach))
            if piano is not None:
                for name, make in r.controllers:
                    results["piano_human"][name].append(run_target(r.plant, make(), piano, cfg, bar.update, reach))
    finally:
        r.close()
    return results, command_runs


def _rounded(x) -> list[float]:
    return [round(float(v), 6) for v in x]


def cartesian_block(cfg: ImitateConfig, r: Rig) -> dict:
    """The Cartesian controllers' points and the calibration, as imitation.json says them."""
    calib, kin = r.calib, r.kin
    return {"cartesian": cfg.cartesian_point, **{c.name: c.point for c in r.refs},
            "end_effector_frame": "r_hand_dh_frame (iKin's palm frame), merged into r_hand",
            "end_effector_offset_m": _rounded(kin.locals["end_effector"]),
            "calibrated_offset_m": _rounded(kin.locals["calibrated"]),
            "calibration": {"frames": calib["frames"], "from": "training frames of the babbling "
                            "(not the test split, blob off the border): encoders + tracked v "
                            "triangulated; no ground truth",
                            "residual_median_m": round(calib["residual_median_m"], 5),
                            "residual_p95_m": round(calib["residual_p95_m"], 5),
                            "huber_m": calib["huber_m"]},
            "hand_centre_offset_m": _rounded(kin.locals["hand_centre"]),
            "note": "cartesian_end_effector / cartesian (default): the paper's baseline, iKin's palm "
                    "frame placed, uncalibrated; cartesian_calibrated: the point the tracked v "
                    "triangulates to, estimated from the babbling's encoders and tracked v; "
                    "cartesian_hand_centre: the hand mesh centroid (the ground truth's point), an "
                    "oracle, a reference only. Every controller is scored against the tracked hand "
                    "(top-level figures, vs_tracked) and against ground truth (vs_ground_truth)"}


def header(args, s: Setup, inp: Inputs, r: Rig) -> dict:
    """imitation.json's first keys: what was run, with which model, input and controllers."""
    cfg, case = s.cfg, s.case
    sources = [("q_prev", "own q (encoders)"), ("v_prev", "own v (tracked)"), ("v_t", "the target")]
    return {"params": dataclasses.asdict(cfg), "seed": cfg.seed, "model": str(args.model),
            "model_name": inp.model_name, "command": cfg.command,
            "input": {"case": "imitation", "present": list(case.present),
                      "sources": {b: src for b, src in sources if b in case.present}},
            "rates": {"sample_hz": s.babble.sample_rate, "control_hz": s.babble.control_rate},
            "reach_m": r.kin.reach, "cartesian": cartesian_block(cfg, r), "targets": {}}


def score_targets(results: dict, inp: Inputs, half_range) -> dict:
    """Per target kind and controller, the pooled scores; per babbling segment its own, and
    for the piano the keys played against those demonstrated."""
    out = {}
    for name, by in results.items():
        if name == "piano_human" and inp.piano is None:
            out[name] = {"status": "not run", "reason": inp.piano_missing}
            continue
        block = {}
        for controller, runs in by.items():
            s = score(runs, half_range)
            if name == "babbling":
                s["segments"] = {r.target: {k: v for k, v in score([r], half_range).items()
                                            if k not in ("skipped", "lost", "vs_tracked", "tracker_error")}
                                 for r in runs}
                s["segment_samples"] = {t.name: [int(t.sample[0]), int(t.sample[-1])] for t in inp.babbling}
            else:
                played = [n for r in runs for _, n, _ in r.notes]
                s["notes"] = scoring.notes(inp.piano.notes, played)
                s["start"] = inp.piano.start
            block[controller] = s
        out[name] = block
    return out


CHOICE_KEYS = ("mse_percent", "px_mean", "px_rmse", "steps")


def command_choice(model_scores: dict, command_runs: dict, command: str, half_range) -> dict:
    """The model with each command on the babbling targets, beside the configured one."""
    choice = {command: {k: model_scores[k] for k in CHOICE_KEYS}}
    for c, runs in command_runs.items():
        s = score(runs, half_range)
        choice[c] = {k: s[k] for k in CHOICE_KEYS}
    scored = {c: v["mse_percent"] for c, v in choice.items() if v["mse_percent"] is not None}
    best = min(scored, key=scored.get) if scored else None
    if best is not None and best != command:
        log.warning("imitate.command is %s but %s scored better on the babbling targets", command, best)
    return {"on": "babbling targets", "default": command, "best": best, **choice}


def tables(args, cfg: ImitateConfig, results: dict) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """(trajectories, notes played, the tables' metadata) of every run."""
    all_runs = [r for by in results.values() for runs in by.values() for r in runs]
    traj = pd.DataFrame([row for r in all_runs for row in _rows(r)], columns=TRAJECTORY)
    notes = pd.DataFrame([{"target": r.target, "controller": r.controller, "time": t, "note": int(n), "velocity": int(v)}
                          for r in all_runs for t, n, v in r.notes],
                         columns=["target", "controller", "time", "note", "velocity"]).astype(
                             {"time": "float64", "note": "int64", "velocity": "int64"})
    meta = {"kind": "imitation", "params": dataclasses.asdict(cfg), "seed": cfg.seed, "model": str(args.model),
            "command": cfg.command, "joints": list(layout.JOINTS),
            "columns": {"step": "control step k (1..N): the state after the sample driven towards target v_k",
                        "u": "deg/s, the command at the sample's first control update",
                        "status": "ok | lost (the robot's hand not tracked) | skipped:<reason> (the arm held still)"}}
    return traj, notes, meta


def write(args, metrics: dict, traj: pd.DataFrame, notes: pd.DataFrame, meta: dict) -> Path:
    out = Path(args.out_dir)
    write_table(out / "trajectories.parquet", traj, meta, TRAJECTORY_UNITS)
    write_table(out / "notes.parquet", notes, {**meta, "kind": "imitation_notes"},
                {"time": "s", "note": "midi", "velocity": "midi velocity (1-127)"})
    write_json(args.metrics, metrics)
    return out


def log_headline(metrics: dict, cfg: ImitateConfig, reference: str) -> None:
    b = metrics["targets"]["babbling"]
    log.info("babbling: model MSE%% %.3f (%.1f px), cartesian (%s) MSE%% %.3f (%.1f px); paper %s / %s; "
             "%s MSE%% %.3f (%.1f px)",
             b["model"]["mse_percent"] or np.nan, b["model"]["px_mean"] or np.nan, cfg.cartesian_point,
             b["cartesian"]["mse_percent"] or np.nan, b["cartesian"]["px_mean"] or np.nan,
             PAPER["babbling"]["model"], PAPER["babbling"]["cartesian"],
             reference, b[reference]["mse_percent"] or np.nan, b[reference]["px_mean"] or np.nan)


def run(args) -> int:
    t_start = time.perf_counter()
    s = configure(args)
    cfg = s.cfg
    inp = load(args, s)
    half_range = inp.norm.half_range[layout.BLOCKS["v_t"].slice]
    r = rig(args, s, inp)
    others = [c for c in COMMANDS if c != cfg.command] if cfg.compare_commands else []
    results, command_runs = run_all(r, inp, cfg, others)

    metrics = header(args, s, inp, r)
    metrics["targets"] = score_targets(results, inp, half_range)
    if others:
        model_scores = metrics["targets"]["babbling"]["model"]
        metrics["command_choice"] = command_choice(model_scores, command_runs, cfg.command, half_range)
    metrics["paper"] = PAPER
    metrics["runtime_s"] = round(time.perf_counter() - t_start, 1)

    out = write(args, metrics, *tables(args, cfg, results))
    log_headline(metrics, cfg, r.refs[-1].name)
    log.info("wrote %s, %s in %.1f s", args.metrics, out, metrics["runtime_s"])
    return 0
