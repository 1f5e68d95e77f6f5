"""`predict`: one- and multi-step prediction of visual trajectories from vision only.

The paper's Sections 3.3 and 4.3. From a sample k where only vision is seen
(v_k, v_{k-1}; the ``vision_only`` case), the model reconstructs the whole y_k; its t part is
fed back as the observation of t-1 (``layout.shift_to_prev``, the ``previous_only`` case), and
the t part of the next reconstruction is the prediction of y_{k+1}. Repeating the shift gives
y_{k+2}, y_{k+3} ... (multi-step, open loop: nothing more is observed).

Sources: the robot's own held-out babbling (the test split, ``test.parquet``: consecutive
sample numbers are a contiguous run) and the other agents' observed tables
(``data/processed/others/<name>.parquet``: tracked pixels only; every other modality is missing
from the model's input). Scores per horizon n (steps ahead): MSE% on the [-1, 1] scale of the
robot's normalisation over the 4 v dims at step n, pixels (mean Euclidean distance per eye and
RMSE per coordinate), the predicted standard deviation in pixels, and the same averaged over
steps 1..n (``mean_to``: how the paper's "0.42 % at 50 steps" reads, see docs/prediction.md);
beside them, ``predict.variants`` (``others_estimator``) and the one-step scores per kind of the
true hand's motion (``one_step_by_motion``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from pipeline import layout, paper, params as P, seeds as S
from pipeline.dataset import frames as frames_table, tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.evaluation import others_estimator
from pipeline.errors import DataError
from pipeline.metrics import mse_percent
from pipeline.io import write_json
from pipeline.models import check_model_params, checkpoints, load_checkpoint
from pipeline.models.inference import NumpyModel
from pipeline.perception.observed import read_observed

log = logging.getLogger(__name__)
SECTION = "predict"
V_T = layout.BLOCKS["v_t"]
V_PREV = layout.BLOCKS["v_prev"]
V_NAMES = layout.SIGNALS["v"][0]  # x_L, y_L, x_R, y_R
PAPER = paper.PREDICTION  # Table 3's prediction rows


# references that use no model, from what the model sees at the start (v_k, v_{k-1}): where the
# hand is now (hold), and the same velocity on (constant_velocity)
BASELINES = {
    "hold": lambda now, before, n: now,
    "constant_velocity": lambda now, before, n: now + n * (now - before),
}


@dataclass(frozen=True)
class PredictConfig:
    horizons: tuple[int, ...] = (1, 10, 20, 50)  # steps ahead scored; the rollouts run to the largest
    input_case: str = "vision_only"  # what is seen at the start
    shift_case: str = "previous_only"  # which t-1 blocks the fed-back reconstruction fills
    calibrate: bool = True  # scale the predicted std per v channel to 68 % coverage on the training pairs
    variants: tuple[str, ...] = ()  # others_estimator.VARIANTS scored beside the model, fitted on the training pairs


def config_from(prm: P.Params) -> PredictConfig:
    src = prm.source
    cfg = P.from_dict(PredictConfig, prm.raw.get(SECTION), SECTION, src)
    P.require(len(cfg.horizons) > 0 and all(h >= 1 for h in cfg.horizons)
              and list(cfg.horizons) == sorted(set(cfg.horizons)), f"{SECTION}.horizons",
              "expected increasing integers >= 1", src)
    for key in ("input_case", "shift_case"):
        P.require(getattr(cfg, key) in prm.cases, f"{SECTION}.{key}",
                  f"unknown case '{getattr(cfg, key)}'; expected one of {list(prm.cases)}", src)
    bad = [v for v in cfg.variants if v not in others_estimator.VARIANTS]
    P.require(not bad and len(set(cfg.variants)) == len(cfg.variants), f"{SECTION}.variants",
              f"expected distinct names of {list(others_estimator.VARIANTS)}", src)
    mask = prm.case_masks[cfg.input_case]
    P.require(mask[V_T.slice].all() and mask[V_PREV.slice].all(), f"{SECTION}.input_case",
              "the case must hold v_t and v_prev (the prediction starts from vision)", src)
    return cfg


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file with predict: and cases: sections")
    parser.add_argument("--model", default="models/mvae", help="a folder of checkpoints (seed_<n>.pt: each seed is scored, prediction.json gives the median and spread), or one .pt")
    parser.add_argument("--test", default="data/processed/test.parquet", help="the robot's own held-out samples")
    parser.add_argument("--normalisation", default="data/processed/normalisation.json", help="normalisation.json of the dataset (pixels)")
    parser.add_argument("--frames", default="data/processed/frames.parquet", help="frames.parquet of the babbling: scores within the swing in progress too")
    parser.add_argument("--train", default="data/processed/train.parquet", help="the training table (augmented): predict.calibrate fits the std's scale "
                                        "on its complete pairs, re-chained in time")
    parser.add_argument("--others", nargs="*", default=["data/processed/others/piano_human.parquet", "data/processed/others/free_motion.parquet"], metavar="PARQUET",
                        help="observed tables of other agents (named by their file stem)")
    parser.add_argument("--metrics", default="reports/metrics/prediction.json", help="scores (JSON)")
    parser.add_argument("--out-dir", default="reports/predictions", help="one_step.parquet and multi_step.parquet")


@dataclass
class Sequence:
    """What is seen of one source, on the [-1, 1] scale: v per sample number (NaN where not
    seen) and the model's input rows at the samples where a prediction starts."""

    name: str
    samples: np.ndarray  # S sample numbers with a v
    v: np.ndarray  # S x 4, NaN where unknown
    starts: np.ndarray  # N sample numbers a rollout starts from
    inputs: np.ndarray  # N x 28 masked rows (input_case)

    def truth(self, at: np.ndarray) -> np.ndarray:
        """v at the given sample numbers (NaN where unknown)."""
        pos = np.searchsorted(self.samples, at)
        pos_c = np.clip(pos, 0, len(self.samples) - 1)
        found = self.samples[pos_c] == at
        out = np.full((len(at), len(V_NAMES)), np.nan)
        out[found] = self.v[pos_c[found]]
        return out


def own_sequence(rows: np.ndarray, samples: np.ndarray, mask: np.ndarray) -> Sequence:
    """The robot's held-out pairs: v_k is the t part of the pair of sample k."""
    return Sequence("self", samples, rows[:, V_T.slice].astype(np.float64), samples,
                    layout.apply_mask(rows, mask))


def observed_sequence(name: str, df: pd.DataFrame, norm: Normalisation, mask: np.ndarray,
                      path="observed") -> Sequence:
    """An observed table (tracked px, NaN when lost) -> pairs (v_k, v_{k-1}) of consecutive,
    tracked samples, on the robot's own scale (outside [-1, 1] where the other goes beyond what
    the robot saw while babbling). Only vision goes in: every other column is MISSING."""
    samples = df["sample"].to_numpy(np.int64)
    if (np.diff(samples) <= 0).any():
        r = int(np.argmax(np.diff(samples) <= 0)) + 1
        raise DataError(path, "samples are not in increasing order", row=r, column="sample")
    px = df[frames_table.columns("v")].to_numpy(np.float64)
    lo, hi = norm.lo[V_T.slice], norm.hi[V_T.slice]
    v = 2.0 * (px - lo) / (hi - lo) - 1.0
    seen = np.isfinite(v).all(1)
    k = np.nonzero(seen[1:] & seen[:-1] & (np.diff(samples) == 1))[0] + 1
    rows = np.full((len(k), layout.DIM), layout.MISSING, dtype=np.float32)
    rows[:, V_T.slice] = v[k]
    rows[:, V_PREV.slice] = v[k - 1]
    rows = layout.apply_mask(rows, mask)
    keep = seen
    return Sequence(name, samples[keep], v[keep], samples[k], rows)


def rollout(fn, inputs: np.ndarray, steps: int, shift_mask: np.ndarray):
    """Means and log-variances (steps x N x 28): entry n-1 is the output after n shifts, whose
    t part predicts y_{k+n}. What is fed back is clipped to [-1, 1], the range of every real
    observation: an open-loop value drifting towards -2 would read as the missing flag."""
    mean, _ = fn(inputs)
    means, log_vars = [], []
    for _ in range(steps):
        x = layout.apply_mask(layout.shift_to_prev(np.clip(mean, -1.0, 1.0)), shift_mask)
        mean, log_var = fn(x)
        means.append(mean)
        log_vars.append(log_var)
    return np.stack(means), np.stack(log_vars)


COVERAGE = 0.6827  # share of a Gaussian within +-1 std


def training_sequence(path, mask: np.ndarray) -> Sequence:
    """The training table's complete pairs re-chained in time (``fragments.chain``: a pair
    whose t-1 half is another's t half follows it), as one sequence with a gap between the
    chains, so that no rollout crosses from one to the next."""
    from pipeline.dataset.fragments import chain

    _, targets, cases, _ = tables.read_augmented(path)
    rows = targets[cases == "complete"]
    if len(rows) == 0:
        raise DataError(path, "no rows of the complete case: nothing to calibrate the std on", column="case")
    chains = [c for c in chain(rows) if len(c) >= 2]
    if not chains:
        raise DataError(path, "no two complete pairs follow one another in time: nothing to calibrate the std on")
    order = np.concatenate(chains)
    starts = np.cumsum([0] + [len(c) + 1 for c in chains[:-1]])  # one missing sample number between chains
    samples = np.concatenate([s + np.arange(len(c)) for s, c in zip(starts, chains)]).astype(np.int64)
    return own_sequence(rows[order], samples, mask)


def std_scale(fn, seq: Sequence, shift_mask: np.ndarray) -> dict:
    """Per v channel, the factor that puts COVERAGE of the one-step prediction's errors on
    ``seq`` within +-1 predicted std (post-hoc std scaling; 1 = the model's own std): the
    COVERAGE quantile of |error| / std."""
    means, log_vars = rollout(fn, seq.inputs, 1, shift_mask)
    truth = seq.truth(seq.starts + 1)
    ok = np.isfinite(truth).all(1)
    if not ok.any():
        raise DataError(seq.name, "no start with a next sample: nothing to calibrate the std on")
    err = np.abs(means[0][ok][:, V_T.slice] - truth[ok])
    std = np.exp(0.5 * log_vars[0][ok][:, V_T.slice].astype(np.float64))
    scale = np.quantile(err / std, COVERAGE, axis=0)
    return {"std_scale": {c: float(x) for c, x in zip(V_NAMES, scale)}, "rows": int(ok.sum()),
            "within_1std_before": {c: float(x) for c, x in zip(V_NAMES, (err <= std).mean(0))},
            "coverage": COVERAGE}


def scores(pred: np.ndarray, std: np.ndarray, truth: np.ndarray, half: np.ndarray) -> dict:
    """pred, std, truth: n x 4 on the [-1, 1] scale; half: px per unit, per channel."""
    d_px = (pred - truth) * half
    eye = layout.eye_px(d_px)
    inside = np.abs(pred - truth) <= std  # calibration: about 68 % for a calibrated Gaussian
    return {"mse_percent": mse_percent(pred, truth), "px_mean": float(eye.mean()),
            "px_rmse": float(np.sqrt(np.mean(d_px ** 2))), "std_px_mean": float(np.mean(std * half)),
            "within_1std": {c: float(inside[:, i].mean()) for i, c in enumerate(V_NAMES)},
            "rows": int(len(pred))}


def within_swing(table: pd.DataFrame, cycle_of: pd.Series, norm: Normalisation, seq: Sequence | None = None) -> dict:
    """Scores per step ahead over the rollouts whose predicted sample is still in the babbling
    cycle (swing) of the start: the part of the future that the present can tell (the paper's
    Fig. 6 starts 2 steps into a swing and follows it). With ``seq`` (the source's sequence),
    holding still and constant velocity scored on the same rollouts, under ``baselines``."""
    half, lo = norm.half_range[V_T.slice], norm.lo[V_T.slice]
    same = cycle_of.reindex(table["start"]).to_numpy() == cycle_of.reindex(table["sample"]).to_numpy()
    out = {}
    for n, part in table[same].groupby("step"):
        to_unit = lambda k: (part[[f"{k}.{c}" for c in V_NAMES]].to_numpy() - lo) / half - 1.0
        truth = to_unit("true")
        out[str(int(n))] = scores(to_unit("mean"), part[[f"std.{c}" for c in V_NAMES]].to_numpy() / half, truth, half)
        if seq is not None:
            at = np.searchsorted(seq.starts, part["start"].to_numpy())
            now = seq.inputs[at, V_T.slice].astype(np.float64)
            before = seq.inputs[at, V_PREV.slice].astype(np.float64)
            out[str(int(n))]["baselines"] = {
                name: {k: v for k, v in scores(g, np.zeros_like(g), truth, half).items() if k in BASELINE_KEYS}
                for name, guess in BASELINES.items() for g in [guess(now, before, int(n))]}
    return out


BASELINE_KEYS = ("mse_percent", "px_mean", "px_rmse")  # what a baseline's entry holds


def predict_source(fn, seq: Sequence, cfg: PredictConfig, shift_mask: np.ndarray, norm: Normalisation,
                   scale=None, fitted: others_estimator.Fitted | None = None):
    """(metrics, one-step table, multi-step table) of one source. ``scale``: per v channel, the
    factor on the predicted std (``std_scale``); the one-step coverage of the model's own std
    is kept beside as ``within_1std_uncalibrated``. ``fitted`` (``others_estimator.fit`` on the
    training pairs): ``cfg.variants`` are scored beside the model, under ``variants`` (without
    it, they are not)."""
    scale = np.ones(len(V_NAMES)) if scale is None else np.asarray(scale, dtype=np.float64)
    steps = max(cfg.horizons)
    means, log_vars = rollout(fn, seq.inputs, steps, shift_mask)
    half = norm.half_range[V_T.slice]
    lo = norm.lo[V_T.slice]
    v_now = seq.inputs[:, V_T.slice].astype(np.float64)
    v_before = seq.inputs[:, V_PREV.slice].astype(np.float64)
    per_step, tables_, refs = [], [], {name: [] for name in BASELINES}
    truths, stds = [], []
    for n in range(1, steps + 1):
        at = seq.starts + n
        truth = seq.truth(at)
        ok = np.isfinite(truth).all(1)
        pred = means[n - 1][:, V_T.slice].astype(np.float64)
        raw = np.exp(0.5 * log_vars[n - 1][:, V_T.slice].astype(np.float64))
        std = raw * scale
        truths.append((truth, ok))
        stds.append(std)
        per_step.append(scores(pred[ok], std[ok], truth[ok], half) if ok.any() else None)
        if n == 1 and ok.any():
            inside = np.abs(pred[ok] - truth[ok]) <= raw[ok]
            per_step[0]["within_1std_uncalibrated"] = {c: float(inside[:, i].mean()) for i, c in enumerate(V_NAMES)}
        for name, guess in BASELINES.items():
            g = guess(v_now, v_before, n)[ok]
            refs[name].append(scores(g, np.zeros_like(g), truth[ok], half) if ok.any() else None)
        tab = {"source": seq.name, "start": seq.starts[ok], "step": np.full(int(ok.sum()), n), "sample": at[ok]}
        for c, name in enumerate(V_NAMES):
            tab[f"true.{name}"] = (truth[ok, c] + 1.0) * half[c] + lo[c]
            tab[f"mean.{name}"] = (pred[ok, c] + 1.0) * half[c] + lo[c]
            tab[f"std.{name}"] = std[ok, c] * half[c]
        tables_.append(pd.DataFrame(tab))
    if per_step[0] is None:
        raise DataError(seq.name, "no sample with a tracked next sample: nothing to predict")
    multi = {}
    for h in cfg.horizons:
        got = [s for s in per_step[:h] if s is not None]
        at_h = per_step[h - 1]
        multi[str(h)] = {**(at_h or {"rows": 0}),
                         "mean_to": {k: float(np.mean([s[k] for s in got])) for k in
                                     ("mse_percent", "px_mean", "px_rmse", "std_px_mean")},
                         "baselines": {name: {k: (r[h - 1] or {}).get(k) for k in BASELINE_KEYS}
                                       for name, r in refs.items()}}
    table = pd.concat(tables_, ignore_index=True)
    one = table[table["step"] == 1].drop(columns=["start", "step"]).reset_index(drop=True)
    base1 = {name: {k: r[0][k] for k in BASELINE_KEYS} for name, r in refs.items()}
    metrics = {"starts": int(len(seq.starts)), "one_step": {**per_step[0], "baselines": base1}, "multi_step": multi}
    if cfg.variants and fitted is not None:
        metrics["variants"] = others_estimator.score(
            cfg.variants, fitted, v_now, v_before, means[:, :, V_T.slice], stds, truths, cfg.horizons,
            lambda p, s, t: scores(p, s, t, half), refs)
    return metrics, one, table


def predict_seed(prm, cfg: PredictConfig, path, args, norm: Normalisation, rows, samples, others, train_seq,
                 fitted, v_true) -> tuple[dict, list, list]:
    """One checkpoint's prediction of every source: (metrics, one-step tables, multi-step tables).
    ``others``: (table, info, path) per observed agent; ``train_seq``: the training pairs (the
    std's scale); ``fitted``: the variants' parameters (they use no model: fitted once);
    ``v_true``: the true hand per source (the one-step scores per kind of motion)."""
    model, payload = load_checkpoint(path)
    fn = NumpyModel(model)
    in_mask, shift_mask = prm.case_masks[cfg.input_case], prm.case_masks[cfg.shift_case]
    calibration, scale = None, None
    if cfg.calibrate:
        calibration = std_scale(fn, train_seq, shift_mask)
        scale = [calibration["std_scale"][c] for c in V_NAMES]
        log.info("%s: std scale per v channel, fitted on %d one-step predictions of the training pairs: %s", path,
                 calibration["rows"], {c: round(x, 3) for c, x in calibration["std_scale"].items()})
    sources = [own_sequence(rows, samples.astype(np.int64), in_mask)]
    for (df, info, opath) in others:
        sources.append(observed_sequence(info.get("agent") or Path(opath).stem, df, norm, in_mask, opath))
    result = {"model": str(path), "seed": payload.get("seed"), "others": {}, "calibration": calibration}
    one_tabs, multi_tabs = [], []
    for seq in sources:
        metrics, one, multi = predict_source(fn, seq, cfg, shift_mask, norm, scale, fitted)
        if seq.name in v_true:
            metrics["one_step_by_motion"] = others_estimator.by_motion(
                one, v_true[seq.name], seq, norm.lo[V_T.slice], norm.half_range[V_T.slice], fitted, cfg.variants)
        if seq.name == "self":
            if "self" in v_true:
                metrics["within_swing"] = within_swing(multi, v_true["self"]["cycle"], norm, seq)
            result["self"] = metrics
        else:
            outside = np.abs(seq.v) > 1.0  # beyond the babbled tracked range on some channel
            metrics["outside_babbled_range"] = {
                "share": float(outside.any(1).mean()), "samples": int(len(seq.v)),
                "definition": "tracked samples with some v channel outside the robot's [-1, 1] (its babbled range)"}
            result["others"][seq.name] = metrics
        one_tabs.append(one)
        multi_tabs.append(multi)
        m1, mh = metrics["one_step"], metrics["multi_step"][str(max(cfg.horizons))]
        log.info("seed %s, %s: one step %.3f %% (%.2f px) over %d; %d steps: %.3f %% at the step, %.3f %% on average",
                 payload.get("seed"), seq.name, m1["mse_percent"], m1["px_mean"], m1["rows"], max(cfg.horizons),
                 mh.get("mse_percent", float("nan")), mh["mean_to"]["mse_percent"])
    return result, one_tabs, multi_tabs


def run(args) -> int:
    prm = P.load(args.params, check_model_params)
    cfg = config_from(prm)
    torch.manual_seed(0)
    paths = S.checked(checkpoints(args.model), args.model, S.of_split(prm), prm.source)
    log.info("predict params: %s; %d checkpoint(s) of %s", cfg, len(paths), args.model)
    if cfg.calibrate and not args.train:
        P.require(False, f"{SECTION}.calibrate", "is true: give the training table (--train) to fit the std's "
                  "scale on", str(args.params))
    if cfg.variants and not args.train:
        P.require(False, f"{SECTION}.variants", "are set: give the training table (--train) to fit them on",
                  str(args.params))
    norm = Normalisation.load(args.normalisation)
    rows, samples, meta = tables.read_complete(args.test)
    if not meta.get("sequential"):
        raise DataError(args.test, "the test table is not sequential (metadata 'sequential' is not true): "
                                   "multi-step prediction needs rows in time order")
    in_mask = prm.case_masks[cfg.input_case]
    train_seq = training_sequence(args.train, in_mask) if args.train and (cfg.calibrate or cfg.variants) else None
    fitted = None
    if cfg.variants:
        fitted = others_estimator.fit(train_seq, max(cfg.horizons), args.train)
        log.info("variants %s fitted on %d training pairs", list(cfg.variants), fitted.rows[0])
    v_true = {}  # the true hand per source, for the one-step scores per kind of motion
    if args.frames:
        v_true["self"] = frames_table.read(args.frames)[0].set_index("sample")
    others = []
    for path in args.others:
        df, info = read_observed(path)
        others.append((df, info, path))
        v_true[info.get("agent") or Path(path).stem] = df.set_index("sample")
    per_seed, first = {}, None
    for path in paths:
        res, one_tabs, multi_tabs = predict_seed(prm, cfg, path, args, norm, rows, samples, others, train_seq,
                                                 fitted, v_true)
        key = str(res["seed"] if res["seed"] is not None else Path(path).stem)
        if key in per_seed:
            raise DataError(path, f"a second checkpoint of seed {key} (each seed once)")
        per_seed[key] = res
        if first is None:
            first = (key, one_tabs, multi_tabs)
    medians, spreads = S.combine({k: {"self": v["self"], "others": v["others"]} for k, v in per_seed.items()})
    result = {"params": {**cfg.__dict__, "horizons": list(cfg.horizons), "variants": list(cfg.variants)},
              "model": str(args.model), "seeds": list(per_seed), "test": str(args.test), "paper": PAPER,
              "note": "self and others: the median over seeds of every number (spread: median, min, max, and "
                      "quartiles from 5 seeds on; per_seed: each seed's own figures)",
              **medians, "spread": spreads, "per_seed": per_seed}
    if cfg.variants:
        result["variants"] = {"names": list(cfg.variants), "fitted_on": str(args.train),
                              "definitions": {v: others_estimator.DEFINITIONS[v] for v in cfg.variants},
                              "fitted": fitted.to_dict(cfg.horizons)}
    key, one_tabs, multi_tabs = first
    out = Path(args.out_dir)
    meta_out = {"kind": "prediction", "model": str(paths[0]), "seed": key, "units": "px", "v": list(V_NAMES),
                "note": "the first seed's predictions (prediction.json has every seed's scores)"}
    units = {"true": "px", "mean": "px", "std": "px"}
    tables.write_table(out / "one_step.parquet", pd.concat(one_tabs, ignore_index=True), meta_out, units)
    tables.write_table(out / "multi_step.parquet", pd.concat(multi_tabs, ignore_index=True), meta_out, units)
    write_json(args.metrics, result)
    return 0
