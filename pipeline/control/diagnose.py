"""Where the imitation loop's error comes from (docs/imitation.md, "Diagnosis"): not a stage,
a measurement on the stage's outputs and inputs.

    python -m pipeline.control.diagnose --trajectories reports/imitation/trajectories.parquet \
        [--gains 1.0 1.25 1.5 1.75 2.0] [--out reports/imitation/diagnosis.json]

- decomposition (from the trajectories, babbling targets, steps with status ok): the mean
  signed offset and what is left without it; the executed v_k against the target v_{k-1} (a
  one-step lag would make that small); the error against the target's speed per step;
- achieved fraction: how much of the asked move (v_t - own v_{t-1}) the executed move covers,
  projected on it, binned by the ask's size (the model's loop);
- offline: on the test rows in the imitation case, the model's u_prev against the row's, and
  the hand move it would make in px through the arm's Jacobian at q_prev (the same fraction,
  without the loop);
- gains (--gains): the model's loop on the babbling targets with imitate.command_gain set to
  each value (a diagnosis of undershoot; the paper's loop is gain 1.0).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys

import numpy as np
import pandas as pd
import torch
from tqdm import tqdm

from pipeline import layout, params as P
from pipeline.capture import config as babble_config
from pipeline.capture.record import scene_config
from pipeline.control import targets as T
from pipeline.control.cartesian import CartesianController, Kinematics, reproject
from pipeline.control.config import from_params
from pipeline.control.loop import ModelController, run_target
from pipeline.control.plant import Plant
from pipeline.dataset import frames as F
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.tables import read_complete, read_table
from pipeline.errors import PipelineError
from pipeline.io import write_json
from pipeline.models import load_checkpoint
from pipeline.models.inference import NumpyModel
from pipeline.perception import centre, config as track_config

log = logging.getLogger(__name__)
V = list(T.V)
TV = [f"target.{c}" for c in V]
BINS = [(0, 5), (5, 10), (10, 20), (20, 40), (40, 1000)]  # px, |4-vector|


def px(d: np.ndarray) -> np.ndarray:
    """Mean over the two eyes of the Euclidean px distance, per row of (x_L, y_L, x_R, y_R)."""
    d = np.atleast_2d(d)
    return (np.hypot(d[:, 0], d[:, 1]) + np.hypot(d[:, 2], d[:, 3])) / 2


def _binned(size, values, how=np.median) -> dict:
    out = {}
    for lo, hi in BINS:
        k = (size >= lo) & (size < hi)
        out[f"{lo}-{hi}"] = {"n": int(k.sum()), "value": round(float(how(values[k])), 3) if k.any() else None}
    return out


def decomposition(traj: pd.DataFrame) -> dict:
    out = {}
    for ctrl in traj["controller"].unique():
        b = traj[(traj.controller == ctrl) & traj.target.str.startswith("babbling")]
        err, speed, lag, signed, frac, ask = [], [], [], [], [], []
        for _, g in b.groupby("target"):
            g = g.sort_values("step")
            ok = (g.status == "ok").to_numpy()
            tg, ex = g[TV].to_numpy(float), g[V].to_numpy(float)
            sp = np.r_[np.nan, px(np.diff(tg, axis=0))]  # the target's move into step k (step 1: from the start)
            k = ok & np.isfinite(sp)
            e = ex - tg
            err.append(px(e)[k]), signed.append(e[k]), speed.append(sp[k])
            lag.append(np.r_[np.nan, px(ex[1:] - tg[:-1])][k])
            want, got = tg[1:] - ex[:-1], ex[1:] - ex[:-1]  # asked of step k (from the executed k-1) and done
            frac.append(((got * want).sum(1) / np.maximum((want * want).sum(1), 1e-9))[ok[1:]])
            ask.append(np.linalg.norm(want, axis=1)[ok[1:]])
        e, s, lg, sg = map(np.concatenate, (err, speed, lag, signed))
        a = np.c_[np.ones(len(s)), s]
        c0, c1 = np.linalg.lstsq(a, e, rcond=None)[0]
        mean_off = sg.mean(0)
        out[ctrl] = {
            "steps": int(len(e)), "px_mean": round(float(e.mean()), 3),
            "mean_offset_px": [round(float(x), 2) for x in mean_off],
            "mean_offset_norm_px": round(float(px(mean_off)[0]), 3),
            "px_mean_without_offset": round(float(px(sg - mean_off).mean()), 3),
            "px_mean_vs_target_one_step_before": round(float(lg.mean()), 3),
            "target_speed_px_per_step": round(float(s.mean()), 3),
            "error_vs_speed": {"intercept_px": round(float(c0), 3), "px_per_px_per_step": round(float(c1), 3),
                               "corr": round(float(np.corrcoef(e, s)[0, 1]), 3)},
            "error_by_speed_quartile": _quartiles(s, e),
            "achieved_fraction_by_ask_px": _binned(np.concatenate(ask), np.concatenate(frac)),
        }
    return out


def _quartiles(s, e) -> list:
    q = np.quantile(s, [0, 0.25, 0.5, 0.75, 1])
    return [{"speed_px": [round(float(lo), 1), round(float(hi), 1)],
             "px_mean": round(float(e[(s >= lo) & (s <= hi)].mean()), 3)} for lo, hi in zip(q[:-1], q[1:])]


def offline(net, norm, mask, test_path, kin: Kinematics, sample_period: float) -> dict:
    x, _, _ = read_complete(test_path)
    phys = norm.denormalise(x)
    mean, _ = net(layout.apply_mask(x, mask))
    y = norm.denormalise(mean)
    b = layout.BLOCKS
    q_prev, u_true, u_hat = phys[:, b["q_prev"].slice], phys[:, b["u_prev"].slice], y[:, b["u_prev"].slice]
    dv = phys[:, b["v_t"].slice] - phys[:, b["v_prev"].slice]
    jac = np.array([px_jacobian(kin, q) for q in tqdm(q_prev, desc="jacobians", unit="row")])

    def along(u):
        move = np.einsum("nij,nj->ni", jac, u * sample_period)
        return (move * dv).sum(1) / np.maximum((dv * dv).sum(1), 1e-9), np.linalg.norm(move - dv, axis=1)

    f_hat, r_hat = along(u_hat)
    f_true, r_true = along(u_true)
    size = np.linalg.norm(dv, axis=1)
    k = size > 2.0  # px: below, the fraction is noise over noise
    return {"rows": int(len(x)),
            "u_prev_rmse_deg_s": [round(float(v), 2) for v in np.sqrt(((u_hat - u_true) ** 2).mean(0))],
            "u_prev_corr": [round(float(np.corrcoef(u_hat[:, j], u_true[:, j])[0, 1]), 3) for j in range(4)],
            "u_prev_std_deg_s": {"row": [round(float(v), 2) for v in u_true.std(0)],
                                 "model": [round(float(v), 2) for v in u_hat.std(0)]},
            "achieved_fraction_median": {"model_u_prev": round(float(np.median(f_hat[k])), 3),
                                         "row_u_prev": round(float(np.median(f_true[k])), 3)},
            "move_residual_px_mean": {"model_u_prev": round(float(r_hat[k].mean()), 3),
                                      "row_u_prev": round(float(r_true[k].mean()), 3)},
            "achieved_fraction_by_ask_px": _binned(size, f_hat)}


def px_jacobian(kin: Kinematics, q_deg, eps_deg: float = 0.06) -> np.ndarray:
    """d(x_L, y_L, x_R, y_R) / dq (px per deg) of the hand centre at q (deg)."""
    q = np.radians(np.asarray(q_deg, float))
    f0 = reproject(kin.view.eyes, kin.hand(q))
    out = np.empty((4, len(q)))
    for j in range(len(q)):
        dq = np.zeros(len(q))
        dq[j] = np.radians(eps_deg)
        out[:, j] = (reproject(kin.view.eyes, kin.hand(q + dq)) - f0) / eps_deg
    return out


def gain_sweep(gains, plant, kin, net, norm, mask, cfg, targets) -> dict:
    cart = CartesianController(kin, plant.eyes, cfg, 1.0 / plant.babble.sample_rate, plant.dt_control)
    out = {}
    with tqdm(total=len(gains) * sum(len(t.v) - 1 for t in targets), desc="gains", unit="step") as bar:
        for g in gains:
            errs, clipped = [], 0
            for tgt in targets:
                run = run_target(plant, ModelController(net, norm, mask, cfg.command, plant.controls, g), tgt, cfg,
                                 bar.update, cart.reach)
                ok = [r for r in run.rows if r["status"] == "ok"]
                errs.append(px(np.array([r["v"] for r in ok]) - np.array([r["target"] for r in ok])))
                clipped += run.clipped
            e = np.concatenate(errs)
            out[str(g)] = {"px_mean": round(float(e.mean()), 3), "px_rms": round(float(np.sqrt((e ** 2).mean())), 3),
                           "steps": int(len(e)), "clipped_controls": int(clipped),
                           "per_segment_px": [round(float(x.mean()), 2) for x in errs]}
            log.info("command_gain %.2f: %.2f px mean", g, out[str(g)]["px_mean"])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--trajectories", default="reports/imitation/trajectories.parquet")
    ap.add_argument("--model", default="models/mvae.pt")
    ap.add_argument("--normalisation", default="data/processed/normalisation.json")
    ap.add_argument("--frames", default="data/processed/frames.parquet")
    ap.add_argument("--test", default="data/processed/test.parquet")
    ap.add_argument("--gains", type=float, nargs="*", default=[], help="model loop runs with these command gains")
    ap.add_argument("--out", default=None, help="JSON of the figures (printed anyway)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    torch.set_num_threads(1)
    prm = P.load(args.params)
    cfg = from_params(prm.raw, prm.source)
    babble = babble_config.from_dict(prm.raw.get("babble"))
    mask = prm.cases["imitation"].mask
    log.info("diagnose: params %s, gains %s", dataclasses.asdict(cfg), args.gains)
    traj, _ = read_table(args.trajectories, ["target", "controller", "step", "status", *TV, *V], "imitation trajectories")
    norm = Normalisation.load(args.normalisation)
    model, _ = load_checkpoint(args.model)
    net = NumpyModel(model, frozen=True)
    track = track_config.from_params(prm.raw, prm.source)
    _, frames_meta = F.read(args.frames)
    plant = Plant(babble, track, centre.from_frames_meta(frames_meta, track.point, args.frames))
    kin = Kinematics(scene_config(babble), plant.limits)
    try:
        out = {"decomposition": decomposition(traj),
               "offline": offline(net, norm, mask, args.test, kin, 1.0 / babble.sample_rate)}
        if args.gains:
            frames, _ = F.read(args.frames)
            _, test_samples, _ = read_complete(args.test)
            targets = T.babbling(frames, np.asarray(test_samples, np.int64), cfg.segment_steps, cfg.segments,
                                 cfg.seed, args.test)
            out["command_gain"] = gain_sweep(args.gains, plant, kin, net, norm, mask, cfg, targets)
    finally:
        kin.close()
        plant.close()
    print(json.dumps(out, indent=1))
    if args.out:
        write_json(args.out, out)
    return 0


def cli(argv=None) -> int:
    try:
        return main(argv)
    except PipelineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(cli())
