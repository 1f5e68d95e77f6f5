"""The paper's figures (PNG, matplotlib), drawn from the stages' tables and metrics.

Every function takes the data it draws (read by ``pipeline.report.inputs``) and an output path,
writes the PNG atomically and returns the path.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from pipeline import layout  # noqa: E402
from pipeline.io import atomic_path  # noqa: E402
from pipeline.report import inputs as I  # noqa: E402

TRUE, MEAN, BAND = "black", "tab:blue", "tab:blue"
CASE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
TARGET = "0.45"
WIDTH, HEIGHT = 320, 240


def _save(fig, path, dpi: int) -> Path:
    path = Path(path)
    fig.tight_layout(rect=(0, 0, 1, 0.97))  # room for the suptitle
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)
    return path


def _band(ax, x, mean, std, colour, label=None):
    ax.plot(x, mean, color=colour, lw=1.2, label=label)
    ax.fill_between(x, mean - std, mean + std, color=colour, alpha=0.25, lw=0)


def reconstruction(path, truth, preds: dict, samples, window, units, dpi: int = 110) -> Path:
    """One panel per channel at t (q, v, p, s, u): the truth and, per input case, the
    reconstructed mean with a +/- one std band, over test rows [start, stop)."""
    start, stop = window
    stop = min(stop, len(truth))
    sl = slice(start, stop)
    cols = [c for b in layout.BLOCKS.values() if b.time == "t" for c in b.columns]
    ncol = 4
    nrow = int(np.ceil(len(cols) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.1 * nrow), sharex=True, squeeze=False)
    x = np.asarray(samples)[sl]
    for ax, c in zip(axes.flat, cols):
        for (case, (mean, std)), colour in zip(preds.items(), CASE_COLOURS):
            _band(ax, x, mean[sl, c], std[sl, c], colour, f"{case} input")
        ax.plot(x, truth[sl, c], color=TRUE, lw=1.0, label="true")
        ax.set_title(f"{layout.CHANNELS[c]} ({units[c]})", fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[len(cols):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("sample", fontsize=8)
    fig.suptitle(f"Reconstruction on the test split, rows {start}-{stop - 1}: mean and +/- one std", fontsize=10)
    return _save(fig, path, dpi)


def _source_panels(axes, d: pd.DataFrame, x_col: str, title: str):
    for ax, v in zip(axes, I.V):
        x = d[x_col].to_numpy()
        _band(ax, x, d[f"mean.{v}"].to_numpy(float), d[f"std.{v}"].to_numpy(float), MEAN, "predicted mean +/- std")
        ax.plot(x, d[f"true.{v}"].to_numpy(float), color=TRUE, lw=1.0, label="true")
        ax.set_title(f"{title}: {v} (px)", fontsize=9)
        ax.tick_params(labelsize=7)


def one_step(path, one: pd.DataFrame, source: str = "self", window: int = 160, dpi: int = 110) -> Path:
    """One-step-ahead prediction of the source's visual trajectory (the first ``window`` rows)."""
    d = one[one["source"].astype(str) == source].sort_values("sample").head(window)
    fig, axes = plt.subplots(1, 4, figsize=(13, 2.8))
    _source_panels(axes, d, "sample", source)
    for ax in axes:
        ax.set_xlabel("sample", fontsize=8)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"One-step prediction ({source}) from vision only", fontsize=10)
    return _save(fig, path, dpi)


def multi_step(path, multi: pd.DataFrame, metrics: dict | None, source: str = "self", start_index: int = 0,
               dpi: int = 110) -> Path:
    """One open-loop rollout (the ``start_index``-th start) against the truth, per v channel, and
    the error against the horizon (from prediction.json, if given)."""
    d = multi[multi["source"].astype(str) == source]
    starts = np.sort(d["start"].unique())
    start = starts[min(start_index, len(starts) - 1)]
    g = d[d["start"] == start].sort_values("step")
    fig, axes = plt.subplots(1, 5 if metrics else 4, figsize=(16 if metrics else 13, 2.9))
    _source_panels(axes[:4], g, "step", f"from sample {start}")
    for ax in axes[:4]:
        ax.set_xlabel("steps ahead", fontsize=8)
    axes[0].legend(fontsize=7)
    if metrics:
        ms = metrics
        h = sorted(int(k) for k in ms)
        ax = axes[4]
        ax.plot(h, [ms[str(k)]["px_mean"] for k in h], "o-", color=MEAN, label="at step n")
        ax.plot(h, [ms[str(k)]["mean_to"]["px_mean"] for k in h], "s--", color="tab:gray", label="mean over 1..n")
        ax.set_xlabel("steps ahead n", fontsize=8)
        ax.set_title("error (px per eye), all starts", fontsize=9)
        ax.legend(fontsize=7)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"Multi-step prediction ({source}): the prediction fed back as the next input", fontsize=10)
    return _save(fig, path, dpi)


def others(path, one: pd.DataFrame, sources, window: int = 160, dpi: int = 110) -> Path:
    """One-step prediction of each other agent's visual trajectory: a row per source."""
    fig, axes = plt.subplots(len(sources), 4, figsize=(13, 2.7 * len(sources)), squeeze=False)
    for row, src in zip(axes, sources):
        d = one[one["source"].astype(str) == src].sort_values("sample").head(window)
        _source_panels(row, d, "sample", src)
    for ax in axes[-1]:
        ax.set_xlabel("sample", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Prediction of others' trajectories (one step, vision only)", fontsize=10)
    return _save(fig, path, dpi)


def controller_style(name) -> dict:
    """Line colour, label and style of an imitation controller (inputs.CONTROLLERS); references dashed."""
    return {"color": tuple(c / 255 for c in I.controller_colour(name)), "label": I.controller_label(name),
            "ls": "--" if str(name) in I.REFERENCES else "-"}


def _runs(traj: pd.DataFrame):
    targets = list(dict.fromkeys(traj["target"].astype(str)))
    return targets, {t: {c: g.sort_values("step") for c, g in traj[traj["target"].astype(str) == t].groupby("controller")}
                     for t in targets}


def imitation_image(path, traj: pd.DataFrame, dpi: int = 110) -> Path:
    """Target and executed trajectories in the image plane of each eye; a row per target."""
    targets, runs = _runs(traj)
    fig, axes = plt.subplots(len(targets), 2, figsize=(8.5, 3.2 * len(targets)), squeeze=False)
    for row, t in zip(axes, targets):
        for ax, (eye, (x, y)) in zip(row, I.EYES.items()):
            first = max(runs[t].values(), key=len)  # the longest run holds the whole target
            ax.plot(first[f"target.v.{x}"], first[f"target.v.{y}"], color=TARGET, lw=2.2, label="target")
            for ctrl, g in runs[t].items():
                ax.plot(g[f"v.{x}"], g[f"v.{y}"], lw=1.2, **controller_style(ctrl))
            ax.set_xlim(0, WIDTH)
            ax.set_ylim(HEIGHT, 0)  # image rows grow downwards
            ax.set_aspect("equal")
            ax.set_title(f"{t}: {I.EYE_NAMES[eye]} eye", fontsize=9)
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Imitation in the image plane (px)", fontsize=10)
    return _save(fig, path, dpi)


def imitation_profiles(path, traj: pd.DataFrame, dpi: int = 110) -> Path:
    """x and y against time, left eye and right eye: the target and each controller; a row per target."""
    targets, runs = _runs(traj)
    fig, axes = plt.subplots(len(targets), 4, figsize=(14, 2.6 * len(targets)), squeeze=False)
    for row, t in zip(axes, targets):
        for ax, v in zip(row, I.V):
            first = max(runs[t].values(), key=len)  # the longest run holds the whole target
            ax.plot(first["time"], first[f"target.v.{v}"], color=TARGET, lw=2.2, label="target")
            for ctrl, g in runs[t].items():
                ax.plot(g["time"], g[f"v.{v}"], lw=1.2, **controller_style(ctrl))
            ax.set_title(f"{t}: {v} (px)", fontsize=9)
            ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Imitation: x / y profiles, left eye (the paper's) and right eye", fontsize=10)
    return _save(fig, path, dpi)


def comparison(path, result: dict, dpi: int = 110) -> Path:
    """The paper's comparison chart: per case, a bar per model to its median MSE%, whiskers
    Q1-Q3, the paper's median as a red diamond; log scale."""
    from pipeline.evaluation.compare import CASE_LABELS, CASES

    models = result["models"]
    fig, axes = plt.subplots(1, len(CASES), figsize=(4.2 * len(CASES), 0.45 * len(models) + 1.6), sharey=True)
    y = np.arange(len(models))
    values = [m["scores"][c][k] for m in models for c in CASES for k in ("q1", "median", "q3")]
    values += [m["paper"][c]["median"] for m in models if m.get("paper") for c in CASES]
    values = [v for v in values if v > 0]
    lo = 10.0 ** np.floor(np.log10(min(values))) if values else 1e-2
    hi = 10.0 ** np.ceil(np.log10(max(values))) if values else 1e2
    for ax, c in zip(axes, CASES):
        med = np.array([m["scores"][c]["median"] for m in models])
        q1 = np.array([m["scores"][c]["q1"] for m in models])
        q3 = np.array([m["scores"][c]["q3"] for m in models])
        ax.barh(y, np.maximum(med, lo) - lo, left=lo, color="tab:blue", height=0.6, label="ours (median)")
        ax.errorbar(med, y, xerr=[med - q1, q3 - med], fmt="none", ecolor="black", capsize=3, label="[Q1; Q3]")
        paper = [(i, m["paper"][c]["median"]) for i, m in enumerate(models) if m.get("paper")]
        if paper:
            ax.scatter([p for _, p in paper], [i for i, _ in paper], marker="D", color="tab:red", zorder=3, label="paper")
        ax.set_xscale("log")
        ax.set_xlim(lo, hi)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        for x, v in zip(med, y):
            ax.text(x * 1.15, v - 0.32, f"{x:.2f}", fontsize=7)
        ax.set_title(CASE_LABELS[c], fontsize=10)
        ax.set_xlabel("MSE% (log)", fontsize=8)
        ax.tick_params(labelsize=8)
    axes[0].set_yticks(y, [m["label"] for m in models])
    axes[0].invert_yaxis()
    axes[-1].legend(fontsize=7, loc="lower right")
    fig.suptitle(result.get("title", "Comparison"), fontsize=10)
    return _save(fig, path, dpi)


def training(path, curves: dict[str, pd.DataFrame], dpi: int = 110) -> Path:
    """Training curves from dvclive: the training loss and the held-out scores (MSE%)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.4))
    for name in ("loss", "recon"):
        if name in curves:
            d = curves[name]
            axes[0].plot(d["step"], d[name], label=name)
    axes[0].set_yscale("log")
    axes[0].set_xlabel("epoch", fontsize=8)
    axes[0].set_title("training loss", fontsize=9)
    axes[0].legend(fontsize=7)
    for name in ("forward_model", "inverse_model", "imitation"):
        if name in curves:
            d = curves[name]
            axes[1].plot(d["step"], d[name], "o-", ms=3, label=name)
    axes[1].set_yscale("log")
    axes[1].set_xlabel("epoch", fontsize=8)
    axes[1].set_title("held-out MSE% (Table 4's cases)", fontsize=9)
    axes[1].legend(fontsize=7)
    for ax in axes:
        ax.tick_params(labelsize=7)
    return _save(fig, path, dpi)
