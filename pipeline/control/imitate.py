"""`imitate`: the learned model and the Cartesian baseline imitate visual trajectories in a
closed loop in the simulator (paper, 3.3 and 4.4), with the hand tracker in the loop.

Targets: held-out babbling segments (test split) and the piano_human demonstration (an
observed table). Writes reports/metrics/imitation.json, and in --out-dir
trajectories.parquet (one row per target, controller and step) and notes.parquet (the MIDI
note-ons the robot played). Everything is computed before anything is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import multiprocessing as mp
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from tqdm import tqdm

from pipeline import layout, paper, params as P, seeds as S, workers
from pipeline.capture import config as babble_config
from pipeline.control import scoring, targets as T
from pipeline.control.cartesian import POINTS, CartesianController, Kinematics, calibrate
from pipeline.control.config import COMMANDS, ImitateConfig, from_params
from pipeline.control.loop import (MemoryController, ModelController, PostureMemory, check_case, forward_case,
                                   run_target)
from pipeline.control.plant import Plant
from pipeline.capture.record import scene_config
from pipeline.dataset import frames as frames_table
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.tables import TRAJECTORY, read_complete, write_table
from pipeline.errors import DataError, ParamError
from pipeline.io import write_json
from pipeline.models import check_model_params, checkpoints, load_checkpoint
from pipeline.models.inference import NumpyModel
from pipeline.perception import centre, config as track_config

log = logging.getLogger(__name__)

PAPER = paper.IMITATION  # Table 3's imitation rows, MSE% on the 4 v dims
TRAJECTORY_UNITS = {"time": "s", "target.v": "px", "v": "px", "v_true": "px", "q": "deg", "u": "deg/s"}


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file (imitate:, babble:, track:, cases:)")
    parser.add_argument("--model", default="models/mvae", help="a folder of checkpoints (seed_<n>.pt: each seed's model "
                        "runs every target, with its own tracker-noise streams: one repetition per seed), or one .pt")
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
    out["lifted_steps"] = int(sum(run.lifted for run in runs))  # steps aimed above a stalled hand (imitate.unpin)
    return out


@dataclass
class Setup:
    """The stage's params, read and checked."""

    source: str  # the params file
    cfg: ImitateConfig
    babble: object  # the `babble:` section (rates, scene)
    track: object  # the `track:` section (the tracker in the loop)
    case: object  # cases.imitation: the control loop's input mask
    seeds: tuple  # the seeds train.seeds trains: the checkpoints a models folder must hold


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
    return Setup(prm.source, cfg, babble, track, case, tuple(S.of_split(prm)))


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
    period = 1.0 / s.babble.sample_rate
    memory = PostureMemory(inp.pool[frames_table.columns("q")].to_numpy(float), inp.pool[T.V].to_numpy(float),
                           cfg.posture_neighbours, held_notes(inp.pool) if cfg.hear_notes else None,
                           fit=cfg.posture_fit, ridge=cfg.posture_ridge)
    if cfg.hear_notes and inp.piano is not None:
        never = sorted(set(inp.piano.notes) - set(memory.notes))
        if never:
            plant.close()
            raise DataError(args.others, f"the demonstration strikes MIDI note(s) {never}, which the babbling's training "
                            f"frames ({args.frames}) never held down (held: {memory.notes}); imitate.hear_notes needs "
                            "a babbled press of every demonstrated note, or set it false", column="notes")
    refine = dict(gain=cfg.command_gain, refine=cfg.refine, forward_mask=fwd, senses=lambda: plant.senses(note),
                  memory=memory, prior=cfg.posture_prior, start=cfg.refine_start, period=period,
                  press_prior=cfg.press_prior, bound=plant.speed_limit if cfg.refine_bound == "speed" else None,
                  trust_std=cfg.trust_std)
    model = lambda command: ModelController(inp.net, inp.norm, s.case.mask, command, plant.controls,  # noqa: E731
                                            **refine)
    cart = CartesianController(kin, plant.eyes, cfg, period, plant.dt_control)  # the paper's baseline: cfg.cartesian_point
    refs = [CartesianController(kin, plant.eyes, cfg, period, plant.dt_control, point=pt, name=f"cartesian_{pt}")
            for pt in POINTS if pt != cfg.cartesian_point]  # beside it
    controllers = [("model", lambda: model(cfg.command)), ("cartesian", lambda: cart),
                   *[(r.name, (lambda r=r: r)) for r in refs]]
    if cfg.memory_reference:
        controllers.append(("memory", lambda: MemoryController(memory, period)))
    return Rig(plant, kin, calib, cart, refs, controllers, model)


def held_notes(frames) -> np.ndarray:
    """Per frame: the MIDI note the robot's own hand held down (touch on and that note
    sounding), -1 otherwise."""
    touch = frames[frames_table.columns("p")].to_numpy(float).max(axis=1) > 0.5
    sound = frames[frames_table.columns("s")].to_numpy(float)[:, 0]
    return np.where(touch & (sound >= 0), sound, -1).astype(np.int64)


def run_all(r: Rig, inp: Inputs, cfg: ImitateConfig, others: list[str], kinds=("babbling", "piano_human"),
            repetition: str = "0", progress=None) -> tuple[dict, dict]:
    """Every controller on every target of ``kinds``, and the model with each other command on
    the babbling targets: ({target kind: {controller: [Run]}}, {command: [Run]}). Each run's
    tracker noise is the stream ``<repetition>/<target>/<controller>``. Closes the rig."""
    piano = inp.piano if "piano_human" in kinds else None
    results: dict[str, dict[str, list]] = {t: {name: [] for name, _ in r.controllers} for t in kinds}
    command_runs: dict[str, list] = {c: [] for c in others} if "babbling" in kinds else {}
    reach = r.cart.reach
    stream = lambda tgt, name: f"{repetition}/{tgt.name}/{name}"  # noqa: E731
    try:
        if "babbling" in kinds:
            for tgt in inp.babbling:
                for name, make in r.controllers:
                    results["babbling"][name].append(run_target(r.plant, make(), tgt, cfg, progress, reach,
                                                                stream(tgt, name)))
                for c in command_runs:
                    command_runs[c].append(run_target(r.plant, r.model(c), tgt, cfg, progress, reach,
                                                      stream(tgt, f"model_{c}")))
        if piano is not None:
            for name, make in r.controllers:
                results["piano_human"][name].append(run_target(r.plant, make(), piano, cfg, progress, reach,
                                                               stream(piano, name)))
    finally:
        r.close()
    return results, command_runs


def steps_of(inp: Inputs, kind: str, controllers: int, others: int) -> int:
    """Loop steps one repetition of ``kind`` runs (the progress bar's share)."""
    if kind == "babbling":
        return sum(len(t.v) - 1 for t in inp.babbling) * (controllers + others)
    return controllers * (len(inp.piano.v) - 1) if inp.piano is not None else 0


_progress = None  # shared step counter, set in each worker


def _init_worker(counter) -> None:
    global _progress
    _progress = counter


def _count(n: int = 1) -> None:
    if _progress is not None:
        with _progress.get_lock():
            _progress.value += n


def repetition(args_dict: dict, checkpoint: str, key: str, kind: str) -> dict:
    """One repetition (one seed's model, its own noise streams) of one target kind, every
    controller: in a worker process, or in the stage's own. Returns the runs and what the
    header reports of the rig."""
    args = argparse.Namespace(**{**args_dict, "model": checkpoint})
    s = configure(args)
    inp = load(args, s)
    r = rig(args, s, inp)
    head = header(args, s, inp, r)
    others = [c for c in COMMANDS if c != s.cfg.command] if s.cfg.compare_commands else []
    results, command_runs = run_all(r, inp, s.cfg, others, (kind,), key, _count)
    return {"key": key, "kind": kind, "results": results, "command_runs": command_runs, "header": head}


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
    """(trajectories, notes played, the tables' metadata) of every run of every repetition:
    ``results`` is {repetition (seed): {target kind: {controller: [Run]}}}."""
    runs = [(key, r) for key, res in results.items() for by in res.values() for rs in by.values() for r in rs]
    traj = pd.DataFrame([{"seed": key, **row} for key, r in runs for row in _rows(r)], columns=["seed", *TRAJECTORY])
    notes = pd.DataFrame([{"seed": key, "target": r.target, "controller": r.controller, "time": t, "note": int(n),
                           "velocity": int(v)} for key, r in runs for t, n, v in r.notes],
                         columns=["seed", "target", "controller", "time", "note", "velocity"]).astype(
                             {"seed": "str", "time": "float64", "note": "int64", "velocity": "int64"})
    traj["seed"] = traj["seed"].astype(str)
    meta = {"kind": "imitation", "params": dataclasses.asdict(cfg), "seeds": list(results), "model": str(args.model),
            "command": cfg.command, "joints": list(layout.JOINTS),
            "columns": {"seed": "the repetition: the seed of the model that ran it (its own tracker-noise streams)",
                        "step": "control step k (1..N): the state after the sample driven towards target v_k",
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
    paths = S.checked(checkpoints(args.model), args.model, s.seeds, s.source)
    inp = load(argparse.Namespace(**{**vars(args), "model": str(paths[0])}), s)  # checks every input once, here
    half_range = inp.norm.half_range[layout.BLOCKS["v_t"].slice]
    keys = []
    for path in paths:
        _, payload = load_checkpoint(path)
        key = str(payload.get("seed") if payload.get("seed") is not None else Path(path).stem)
        if key in keys:
            raise DataError(path, f"a second checkpoint of seed {key} (each seed once)")
        keys.append(key)
    kinds = ["babbling"] + (["piano_human"] if inp.piano is not None else [])
    tasks = [(vars(args), str(p), k, kind) for p, k in zip(paths, keys) for kind in kinds]
    n_controllers = 1 + len(POINTS) + int(s.cfg.memory_reference)  # the model, the Cartesian points, the memory reference
    others = len(COMMANDS) - 1 if cfg.compare_commands else 0
    total = len(paths) * sum(steps_of(inp, kind, n_controllers, others) for kind in kinds)
    jobs = max(1, min(cfg.jobs, len(tasks)))
    log.info("%d repetition(s) (seeds %s) x %s on %d process(es)", len(paths), keys, kinds, jobs)
    ctx = mp.get_context("spawn")
    counter = ctx.Value("l", 0)
    with tqdm(total=total, unit="step", desc="imitate (all repetitions)") as bar:
        if jobs == 1:
            _init_worker(counter)
            done = []
            for t in tasks:
                done.append(repetition(*t))
                bar.update(counter.value - bar.n)
        else:
            done = workers.run(repetition, tasks, jobs, initializer=_init_worker, initargs=(counter,),
                               poll=lambda: bar.update(counter.value - bar.n),
                               labels=[f"seed {t[2]}, {t[3]}" for t in tasks])
            bar.update(counter.value - bar.n)
    per_seed, runs_of = {}, {}
    for d in done:  # in task order: the same result whatever the scheduling
        by = runs_of.setdefault(d["key"], {"results": {}, "command_runs": {}, "header": d["header"]})
        by["results"].update(d["results"])
        by["command_runs"].update(d["command_runs"])
    for key, by in runs_of.items():
        by["results"].setdefault("piano_human", {})  # not run: score_targets says why
        scored = {"targets": score_targets(by["results"], inp, half_range)}
        if cfg.compare_commands:
            model_scores = scored["targets"]["babbling"]["model"]
            scored["command_choice"] = command_choice(model_scores, by["command_runs"], cfg.command, half_range)
        per_seed[key] = scored
    medians, spreads = S.combine(per_seed)
    metrics = runs_of[keys[0]]["header"]
    metrics.update({"model": str(args.model), "seeds": keys, "repetitions": len(keys),
                    "note": "targets: the median over the repetitions (one per seed: that seed's model, its own "
                            "tracker-noise streams) of every number; spread: median, min, max (quartiles from 5 on); "
                            "per_seed: each repetition's own figures (the notes played are per repetition)",
                    **medians, "spread": spreads, "per_seed": per_seed})
    metrics["paper"] = PAPER
    metrics["runtime_s"] = round(time.perf_counter() - t_start, 1)
    results = {key: by["results"] for key, by in runs_of.items()}
    out = write(args, metrics, *tables(args, cfg, results))
    log_headline(metrics, cfg, "cartesian_hand_centre")
    log.info("wrote %s, %s in %.1f s", args.metrics, out, metrics["runtime_s"])
    return 0
