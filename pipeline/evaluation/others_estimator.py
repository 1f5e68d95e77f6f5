"""Variants of the `predict` stage's estimate, scored beside the model's (``predict.variants``).

The model's prediction of v_{k+n} from v_k, v_{k-1} is the robot's own next motion: on other
agents it loses to the model-free references (hold still, constant velocity) at one step
(docs/prediction.md: the analysis). The variants combine the model's prediction with a
reference, weighted by the model's own predicted variance (the predicted std, scaled by
``predict.calibrate``'s factor); every other number they use is fitted here on the robot's own
training pairs (``predict.training_sequence``), never on the sources scored:

- ``blend_cv``: the inverse-variance combination of the model and constant velocity,
  ``(m / s^2 + r / c^2) / (1 / s^2 + 1 / c^2)`` with m the model's mean, s its std, r = v_k + n
  (v_k - v_{k-1}) and c^2 constant velocity's mean squared n-step error on the training pairs,
  per v channel. A certain model (s -> 0) gives m, an uncertain one (s -> inf) gives r.
- ``shrink_hold``: the model's predicted displacement shrunk by its precision,
  ``v_k + t^2 / (t^2 + s^2) (m - v_k)`` with t^2 the mean squared n-step displacement of the
  training pairs (hold still's error there): the posterior mean of a displacement with prior
  N(0, t^2) seen through the model with noise s^2. s -> 0 gives m, s -> inf holds still.
- ``damped_cv``: a model-free reference, v_k + a_n n (v_k - v_{k-1}) with the gain a_n fitted
  by least squares on the training pairs per channel (0 = hold still, 1 = constant velocity).

Each variant's std: ``blend_cv`` and ``shrink_hold`` the posterior's (variance 1 / (1/s^2 + 1/c^2)
and s^2 t^2 / (s^2 + t^2)), ``damped_cv`` the root of its mean squared error on the training
pairs. ``by_motion``: the one-step scores per kind of the true hand's motion (still, starting or
stopping, moving, fast), the analysis of where the model loses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline import layout
from pipeline.errors import DataError

V_T = layout.BLOCKS["v_t"].slice
V_PREV = layout.BLOCKS["v_prev"].slice
V_NAMES = layout.SIGNALS["v"][0]
VARIANTS = ("blend_cv", "shrink_hold", "damped_cv")
DEFINITIONS = {
    "blend_cv": "inverse-variance combination of the model (its calibrated predicted variance) and constant "
                "velocity (its mean squared n-step error on the training pairs)",
    "shrink_hold": "the model's predicted displacement x t^2 / (t^2 + s^2): s^2 the model's calibrated predicted "
                   "variance, t^2 the mean squared n-step displacement of the training pairs (hold still's error)",
    "damped_cv": "model-free: v_k + a_n n (v_k - v_{k-1}), a_n fitted by least squares on the training pairs",
}


@dataclass(frozen=True)
class Fitted:
    """Per step ahead n = 1..steps (rows) and v channel (columns), on the [-1, 1] scale, from the
    training pairs only."""

    hold_mse: np.ndarray  # mean (v_{k+n} - v_k)^2: hold still's squared error
    cv_mse: np.ndarray  # mean (v_{k+n} - v_k - n (v_k - v_{k-1}))^2: constant velocity's
    gain: np.ndarray  # least-squares a_n of v_{k+n} - v_k on n (v_k - v_{k-1})
    damped_mse: np.ndarray  # the damped reference's mean squared error
    rows: tuple[int, ...]  # training pairs with a sample n steps on (< 2: NaN, the step is not scored)

    def to_dict(self, horizons) -> dict:
        per = lambda a, h: {c: (float(x) if np.isfinite(x) else None) for c, x in zip(V_NAMES, a[h - 1])}
        return {str(h): {"rows": self.rows[h - 1], "hold_mse": per(self.hold_mse, h), "cv_mse": per(self.cv_mse, h),
                         "gain": per(self.gain, h), "damped_mse": per(self.damped_mse, h)} for h in horizons}


def fit(seq, steps: int, source="the training pairs") -> Fitted:
    """The variants' parameters from ``seq`` (a ``predict.Sequence``: the training pairs
    re-chained in time), for n = 1..steps steps ahead; NaN at a step fewer than 2 pairs reach
    (chains shorter than n), where the variants are not scored."""
    now = seq.inputs[:, V_T].astype(np.float64)
    vel = now - seq.inputs[:, V_PREV].astype(np.float64)
    hold, cv, gain, damped, rows = [], [], [], [], []
    for n in range(1, steps + 1):
        truth = seq.truth(seq.starts + n)
        ok = np.isfinite(truth).all(1)
        rows.append(int(ok.sum()))
        if ok.sum() < 2:  # no fit: the variants are not scored at this step
            hold.append(np.full(len(V_NAMES), np.nan))
            cv.append(hold[-1]), gain.append(hold[-1]), damped.append(hold[-1])
            continue
        d, x = truth[ok] - now[ok], n * vel[ok]
        xx = np.sum(x * x, 0)
        a = np.divide(np.sum(d * x, 0), xx, out=np.zeros(len(xx)), where=xx > 0)
        hold.append(np.mean(d ** 2, 0))
        cv.append(np.mean((d - x) ** 2, 0))
        gain.append(a)
        damped.append(np.mean((d - a * x) ** 2, 0))
    if rows[0] < 2:
        raise DataError(source, "fewer than 2 training pairs have a next sample: the variants (predict.variants) "
                                "cannot be fitted")
    return Fitted(np.array(hold), np.array(cv), np.array(gain), np.array(damped), tuple(rows))


def _combine(m, var_m, r, var_r):
    """Inverse-variance combination of estimates m and r; where var_m is 0 it is m, where
    var_r is 0 it is r (m where both are)."""
    total = var_m + var_r
    w_m = np.divide(var_r, total, out=np.ones_like(total), where=total > 0)
    var = np.divide(var_m * var_r, total, out=np.zeros_like(total), where=total > 0)
    return w_m * m + (1.0 - w_m) * r, var


def estimate(name: str, fitted: Fitted, n: int, now, before, mean, std):
    """(prediction, std) of variant ``name`` for n steps ahead: now, before = v_k, v_{k-1};
    mean, std = the model's prediction of v_{k+n} and its (calibrated) std; all N x 4."""
    now, before = np.asarray(now, np.float64), np.asarray(before, np.float64)
    mean, var_m = np.asarray(mean, np.float64), np.asarray(std, np.float64) ** 2
    i = n - 1
    if name == "blend_cv":
        pred, var = _combine(mean, var_m, now + n * (now - before), np.broadcast_to(fitted.cv_mse[i], now.shape))
    elif name == "shrink_hold":
        pred, var = _combine(mean, var_m, now, np.broadcast_to(fitted.hold_mse[i], now.shape))
    elif name == "damped_cv":
        pred = now + fitted.gain[i] * n * (now - before)
        var = np.broadcast_to(fitted.damped_mse[i], now.shape)
    else:
        raise ValueError(f"unknown variant {name!r}; expected one of {list(VARIANTS)}")
    return pred, np.sqrt(var)


def score(names, fitted: Fitted, now, before, means, stds, truths, horizons, score_fn, baselines) -> dict:
    """Per variant, its one-step and multi-step scores in the layout of ``predict_source``'s:
    means, stds: per step n = 1.., the model's N x 4 prediction and std; truths: per step, (the
    N x 4 truth, its N mask of starts with one); score_fn = ``predict.scores`` with the px per
    unit bound; baselines: per reference, per step, its scores (the same as the model's)."""
    out = {}
    keys = ("mse_percent", "px_mean", "px_rmse", "std_px_mean")
    for name in names:
        per_step = []
        for n, (mean, std, (truth, ok)) in enumerate(zip(means, stds, truths), start=1):
            if not ok.any() or fitted.rows[n - 1] < 2:
                per_step.append(None)
                continue
            pred, sd = estimate(name, fitted, n, now[ok], before[ok], mean[ok], std[ok])
            per_step.append(score_fn(pred, sd, truth[ok]))
        base = lambda h: {b: {k: (r[h - 1] or {}).get(k) for k in ("mse_percent", "px_mean", "px_rmse")} for b, r in baselines.items()}
        multi = {}
        for h in horizons:
            got = [s for s in per_step[:h] if s is not None]
            multi[str(h)] = {**(per_step[h - 1] or {"rows": 0}),
                             "mean_to": {k: float(np.mean([s[k] for s in got])) for k in keys},
                             "baselines": base(h)}
        out[name] = {"one_step": {**(per_step[0] or {"rows": 0}), "baselines": base(1)}, "multi_step": multi,
                     "definition": DEFINITIONS[name]}
    return out


STILL_PX = 0.5  # px per step (mean of the eyes) of the true hand: below, it holds still
FAST_PX = 8.0  # px per step: above, faster than 97 % of the babbling's steps (docs/prediction.md)
MOTIONS = ("still", "start_stop", "moving", "fast")


def motion_of(speed_before: np.ndarray, speed_next: np.ndarray) -> np.ndarray:
    """Per start, the true hand's motion around it from its speeds (px per step) from k-1 to k
    and from k to k+1: still (both below STILL_PX), start_stop (one), fast (the next above
    FAST_PX), else moving."""
    still_b, still_n = speed_before < STILL_PX, speed_next < STILL_PX
    return np.where(still_b & still_n, "still", np.where(still_b | still_n, "start_stop",
                                                         np.where(speed_next > FAST_PX, "fast", "moving")))


def by_motion(one, v_true, seq, lo, half, fitted=None, names=()) -> dict:
    """One-step scores per kind of the true hand's motion (``motion_of``): where the model loses.

    one: ``predict_source``'s one-step table of ``seq`` (px; ``sample`` = the predicted one);
    v_true: N x 4 px of the true hand (the mesh's fixed point) per sample number of ``seq``'s
    table, a DataFrame indexed by sample; lo, half: the normalisation's low end and px per unit
    of the v channels. Per kind: rows, share, MSE% of the
    model, hold, constant velocity and the variants, the mean predicted and true displacement
    (px, mean of the eyes), the median cosine between them (1: the right direction) and the
    model's mean predicted std (px)."""
    cols = [f"v_true.{c}" for c in V_NAMES]
    k = one["sample"].to_numpy() - 1
    have = np.isin(k - 1, v_true.index) & np.isin(k + 1, v_true.index)
    if not have.any():
        return {}
    k, part = k[have], one[have]
    at = lambda s: v_true.loc[s, cols].to_numpy(np.float64)
    before_t, now_t, next_t = at(k - 1), at(k), at(k + 1)
    eyes = lambda d: layout.eye_px(d).mean(1)
    kind = motion_of(eyes(now_t - before_t), eyes(next_t - now_t))
    pos = np.searchsorted(seq.starts, k)
    now = seq.inputs[pos, V_T].astype(np.float64)
    before = seq.inputs[pos, V_PREV].astype(np.float64)
    px = lambda name: part[[f"{name}.{c}" for c in V_NAMES]].to_numpy(np.float64)
    unit = lambda name: (px(name) - lo) / half - 1.0  # the table's px on the [-1, 1] scale
    truth, mean, std = unit("true"), unit("mean"), px("std") / half
    guesses = {"model": mean, "hold": now, "constant_velocity": 2 * now - before}
    for name in names:
        if fitted is not None:
            guesses[name] = estimate(name, fitted, 1, now, before, mean, std)[0]
    out = {}
    for m in MOTIONS:
        sel = kind == m
        if not sel.any():
            continue
        d_pred, d_true = (mean - now)[sel] * half, (next_t - now_t)[sel]
        cos = np.sum(d_pred * d_true, 1) / np.maximum(np.linalg.norm(d_pred, axis=1) * np.linalg.norm(d_true, axis=1), 1e-12)
        out[m] = {"rows": int(sel.sum()), "share": float(sel.mean()),
                  "mse_percent": {g: float(np.mean((p[sel] - truth[sel]) ** 2) / 4 * 100) for g, p in guesses.items()},
                  "predicted_px": float(eyes(d_pred).mean()), "true_px": float(eyes(d_true).mean()),
                  "std_px_mean": float(np.mean(std[sel] * half)),
                  "cosine_median": float(np.median(cos))}
    return out
