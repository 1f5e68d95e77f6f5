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
from pipeline.io import save_figure  # noqa: E402
from pipeline.report import inputs as I  # noqa: E402

TRUE, MEAN, BAND = "black", "tab:blue", "tab:blue"
CASE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
TARGET = "0.45"
WIDTH, HEIGHT = 320, 240


def _save(fig, path, dpi: int, tight: bool = True) -> Path:
    if tight:
        fig.tight_layout(rect=(0, 0, 1, 0.97))  # room for the suptitle
    return save_figure(fig, path, dpi, format="png")


def gapped(x, *ys, step: int = 1):
    """x and ys with a NaN inserted wherever x jumps by more than ``step``: a line drawn
    through them breaks at a gap in time instead of joining across it."""
    x = np.asarray(x, dtype=np.float64)
    ys = [np.asarray(y, dtype=np.float64) for y in ys]
    if len(x) < 2:
        return (x, *ys)
    cut = np.nonzero(np.diff(x) > step)[0] + 1
    x = np.insert(x, cut, np.nan)
    return (x, *[np.insert(y, cut, np.nan) for y in ys])


def _band(ax, x, mean, std, colour, label=None):
    x, mean, std = gapped(x, mean, std)
    ax.plot(x, mean, color=colour, lw=1.2, label=label)
    ax.fill_between(x, mean - std, mean + std, color=colour, alpha=0.25, lw=0)


def _line(ax, x, y, **kw):
    x, y = gapped(x, y)
    ax.plot(x, y, **kw)


def span(samples) -> str:
    """'samples 640-800' or 'samples 640-700, 1442-1500' (the contiguous runs drawn)."""
    s = np.asarray(samples, dtype=np.int64)
    if len(s) == 0:
        return "no samples"
    cut = np.nonzero(np.diff(s) > 1)[0] + 1
    runs = np.split(s, cut)
    return "samples " + ", ".join(f"{r[0]}-{r[-1]}" for r in runs)


def to_units(values, channel: int, highest_note: float | None):
    """A channel of the 28-vector as a reader reads it: touch 0 / 1 (the [-1, 1] scale's -1 / 1,
    a mean in between: the probability-like value), sound as the MIDI note (NaN where closer to
    silent, -1); every other channel is in physical units already (denormalised)."""
    sig = layout.CHANNELS[channel].split("_")[0]
    v = np.asarray(values, dtype=np.float64)
    if sig == "p":
        return (v + 1.0) / 2.0
    if sig == "s" and highest_note:
        return np.where(v > 0, v * highest_note, np.nan)  # notes sit near note / highest_note > 0
    return v


def _unit_std(std, channel: int, highest_note: float | None):
    sig = layout.CHANNELS[channel].split("_")[0]
    if sig == "p":
        return np.asarray(std) / 2.0
    if sig == "s" and highest_note:
        return np.asarray(std) * highest_note
    return np.asarray(std)


def _unit_label(channel: int, units, highest_note) -> str:
    sig = layout.CHANNELS[channel].split("_")[0]
    if sig == "p":
        return "touch, 0 / 1"
    if sig == "s":
        return "MIDI note" if highest_note else "[-1, 1] scale"
    return units[channel]


def reconstruction(path, truth, preds: dict, samples, window, units, dpi: int = 110,
                   highest_note: float | None = None) -> Path:
    """One panel per channel at t (q, v, p, s, u): the truth and, per input case, the
    reconstructed mean with a +/- one std band, over test rows [start, stop); touch 0 / 1 and
    sound in MIDI notes (``highest_note``: normalisation.json's metadata)."""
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
            m = to_units(mean[sl, c], c, highest_note)
            _band(ax, x, m, _unit_std(std[sl, c], c, highest_note), colour, f"{case} input")
        _line(ax, x, to_units(truth[sl, c], c, highest_note), color=TRUE, lw=1.0, label="true")
        ax.set_title(f"{layout.CHANNELS[c]} ({_unit_label(c, units, highest_note)})", fontsize=9)
        ax.tick_params(labelsize=7)
        notes = to_units(truth[sl, c], c, highest_note)
        if layout.CHANNELS[c].startswith("s_") and highest_note and np.isfinite(notes).any():
            ax.set_ylim(np.nanmin(notes) - 6, np.nanmax(notes) + 6)
    for ax in axes.flat[len(cols):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("babbling sample", fontsize=8)
    fig.suptitle(f"Reconstruction on the test split, rows {start}-{stop - 1} ({span(x)}): mean and +/- one std",
                 fontsize=10)
    return _save(fig, path, dpi)


def _source_panels(axes, d: pd.DataFrame, x_col: str, title: str):
    for ax, v in zip(axes, I.V):
        x = d[x_col].to_numpy()
        _band(ax, x, d[f"mean.{v}"].to_numpy(float), d[f"std.{v}"].to_numpy(float), MEAN, "predicted mean +/- std")
        _line(ax, x, d[f"true.{v}"].to_numpy(float), color=TRUE, lw=1.0, label="true")
        ax.set_title(f"{title}: {v} (px)", fontsize=9)
        ax.tick_params(labelsize=7)


def first_run(d: pd.DataFrame, window: int) -> pd.DataFrame:
    """The first ``window`` rows of the first contiguous run of sample numbers."""
    s = d["sample"].to_numpy(np.int64)
    cut = np.nonzero(np.diff(s) > 1)[0]
    end = int(cut[0]) + 1 if len(cut) else len(d)
    return d.iloc[:min(end, window)]


def one_step(path, one: pd.DataFrame, source: str = "self", window: int = 160, dpi: int = 110) -> Path:
    """One-step-ahead prediction of the source's visual trajectory: the first contiguous run of
    samples (at most ``window``), named in the title."""
    d = first_run(one[one["source"].astype(str) == source].sort_values("sample"), window)
    fig, axes = plt.subplots(1, 4, figsize=(13, 2.8))
    _source_panels(axes, d, "sample", source)
    for ax in axes:
        ax.set_xlabel("sample", fontsize=8)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"One-step prediction ({source}, {span(d['sample'])}) from vision only", fontsize=10)
    return _save(fig, path, dpi)


def swing_start(multi: pd.DataFrame, cycles: pd.DataFrame | None, index: int = 0, into: int = 2):
    """The start of the ``index``-th rollout that begins ``into`` samples after its babbling
    swing began (the paper's Fig. 8: two steps into a swing); without the cycles, the
    ``index``-th start."""
    starts = np.sort(multi["start"].unique())
    if cycles is not None and len(cycles):
        c = cycles.set_index("sample")["cycle"]
        first = cycles.groupby("cycle")["sample"].min()
        ok = [s for s in starts if s in c.index and s - first.get(c[s], -10 ** 9) == into]
        if ok:
            return int(ok[min(index, len(ok) - 1)]), c
    return int(starts[min(index, len(starts) - 1)]), None


def baseline_curves(multi: pd.DataFrame, keep=None) -> dict[str, np.ndarray]:
    """Per step ahead n = 1..N, the mean px-per-eye error of the model, of holding still and of
    constant velocity over every rollout whose v at the start and one before it are known
    (from the table's own true values); ``keep``: a boolean mask of the rows scored."""
    true = multi.drop_duplicates("sample").set_index("sample")[[f"true.{v}" for v in I.V]]
    starts = np.sort(multi["start"].unique())
    have = np.isin(starts, true.index) & np.isin(starts - 1, true.index)
    starts = starts[have]
    now = true.reindex(starts).to_numpy(float)
    before = true.reindex(starts - 1).to_numpy(float)
    pos = {s: i for i, s in enumerate(starts)}
    out = {"step": [], "rows": [], "model": [], "hold": [], "constant_velocity": []}

    rows = multi if keep is None else multi[np.asarray(keep, bool)]
    for n, g in rows[rows["start"].isin(starts)].groupby("step"):
        i = np.array([pos[s] for s in g["start"]])
        t = g[[f"true.{v}" for v in I.V]].to_numpy(float)
        m = g[[f"mean.{v}" for v in I.V]].to_numpy(float)
        out["step"].append(int(n))
        out["rows"].append(int(len(g)))
        out["model"].append(float(layout.eye_px_mean(m - t).mean()))
        out["hold"].append(float(layout.eye_px_mean(now[i] - t).mean()))
        out["constant_velocity"].append(float(layout.eye_px_mean(now[i] + n * (now[i] - before[i]) - t).mean()))
    return {k: np.asarray(v) for k, v in out.items()}


BASE_STYLE = {"model": dict(color=MEAN, label="model"), "hold": dict(color="tab:gray", ls="--", label="hold still"),
              "constant_velocity": dict(color="tab:orange", ls=":", label="constant velocity")}


def multi_step(path, multi: pd.DataFrame, metrics: dict | None, source: str = "self", start_index: int = 0,
               dpi: int = 110, cycles: pd.DataFrame | None = None) -> Path:
    """One open-loop rollout against the truth, per v channel, started two samples into a
    babbling swing (``cycles``: the frames' sample and cycle), and the error against the steps
    ahead over all rollouts for the model, holding still and constant velocity (the
    horizons of prediction.json marked)."""
    d = multi[multi["source"].astype(str) == source]
    start, cyc = swing_start(d, cycles, start_index)
    g = d[d["start"] == start].sort_values("step")
    fig, axes = plt.subplots(1, 5, figsize=(17, 3.0))
    into = "" if cyc is None else ", 2 samples into its swing"
    _source_panels(axes[:4], g, "step", f"from sample {start}")
    if cyc is not None:
        own = cyc.get(start)
        nxt = [int(s - start) for s, c in cyc.items() if s > start and c != own and cyc.get(s - 1) != c
               and s - start <= g["step"].max()]
        for ax in axes[:4]:
            for x in nxt:
                ax.axvline(x - 0.5, color="0.6", ls=":", lw=0.8)
    for ax in axes[:4]:
        ax.set_xlabel("steps ahead", fontsize=8)
    axes[0].legend(fontsize=7)
    curves = baseline_curves(d.reset_index(drop=True))
    ax = axes[4]
    for name, st in BASE_STYLE.items():
        ax.plot(curves["step"], curves[name], lw=1.2, **st)
    if metrics:
        h = sorted(int(k) for k in metrics)
        ax.plot(h, [metrics[str(k)].get("px_mean") for k in h], "o", color=MEAN, ms=4)
        for name in ("hold", "constant_velocity"):
            ys = [(metrics[str(k)].get("baselines") or {}).get(name, {}).get("px_mean") for k in h]
            if all(y is not None for y in ys):
                ax.plot(h, ys, "o", color=BASE_STYLE[name]["color"], ms=4)
    ax.set_xlabel("steps ahead n", fontsize=8)
    ax.set_ylabel("px per eye", fontsize=8)
    ax.set_title(f"error at step n, all {d['start'].nunique()} starts", fontsize=9)
    ax.legend(fontsize=7)
    ax.tick_params(labelsize=7)
    fig.suptitle(f"Multi-step prediction ({source}): rollout from sample {start}{into}, the prediction fed back "
                 "as the next input", fontsize=10)
    return _save(fig, path, dpi)


def others(path, one: pd.DataFrame, sources, window: int = 160, dpi: int = 110) -> Path:
    """One-step prediction of each other agent's visual trajectory: a row per source, its
    first ``window`` tracked samples (a line breaks where the hand was not tracked)."""
    fig, axes = plt.subplots(len(sources), 4, figsize=(13, 2.7 * len(sources)), squeeze=False)
    titles = []
    for row, src in zip(axes, sources):
        d = one[one["source"].astype(str) == src].sort_values("sample").head(window)
        _source_panels(row, d, "sample", src)
        titles.append(f"{src} {span(d['sample'])}")
    for ax in axes[-1]:
        ax.set_xlabel("sample", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Prediction of others' trajectories (one step, vision only): " + "; ".join(titles), fontsize=10)
    return _save(fig, path, dpi)


def babbling(path, frames: pd.DataFrame, window, dpi: int = 110) -> Path:
    """The paper's figure of the self-exploration data: q, v, u, p and s against time over
    babbling samples [start, stop) (lines break where the hand is lost)."""
    from pipeline.dataset import frames as frames_table

    start, stop = window
    d = frames[(frames["sample"] >= start) & (frames["sample"] < stop)].sort_values("sample")
    x = d["sample"].to_numpy()
    panels = [("q", "joint positions q (deg)"), ("v", "hand in the eyes v (px)"), ("u", "commands u (deg/s)"),
              ("p", "touch p (0 / 1)"), ("s", "sound s (MIDI note; blank: silent)")]
    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 1.9 * len(panels)), sharex=True)
    for ax, (f, label) in zip(axes, panels):
        for col in frames_table.columns(f):
            y = d[col].to_numpy(float)
            if f == "s":
                y = np.where(y >= 0, y, np.nan)
            if f in ("p", "s"):
                ax.step(x, y, where="post", lw=1.0, label=col.split(".", 1)[1])
            else:
                _line(ax, x, y, lw=1.0, label=col.split(".", 1)[1])
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7)
        if f in ("q", "v", "u"):
            ax.legend(fontsize=6, ncol=4, loc="upper right")
    axes[3].set_ylim(-0.1, 1.1)
    axes[-1].set_xlabel("babbling sample", fontsize=8)
    fig.suptitle(f"Self-exploration data (motor babbling), {span(x)}", fontsize=10)
    return _save(fig, path, dpi)


def controller_style(name) -> dict:
    """Line colour, label and style of an imitation controller (inputs.CONTROLLERS); references dashed."""
    return {"color": tuple(c / 255 for c in I.controller_colour(name)), "label": I.controller_label(name),
            "ls": "--" if str(name) in I.REFERENCES else "-"}


def _runs(traj: pd.DataFrame):
    targets = list(dict.fromkeys(traj["target"].astype(str)))
    return targets, {t: {c: g.sort_values("step") for c, g in traj[traj["target"].astype(str) == t].groupby("controller")}
                     for t in targets}


def _at_time(g: pd.DataFrame, t: float) -> pd.Series:
    """The row of a run nearest time t."""
    return g.iloc[int(np.argmin(np.abs(g["time"].to_numpy(float) - t)))]


def imitation_image(path, traj: pd.DataFrame, dpi: int = 110, keys: dict | None = None) -> Path:
    """Target and executed trajectories in the image plane of each eye; a row per target; key
    presses (``keys``: sources.key_presses) where the demonstration and each controller struck."""
    targets, runs = _runs(traj)
    keys = keys or {}
    fig, axes = plt.subplots(len(targets), 2, figsize=(8.5, 3.2 * len(targets)), squeeze=False)
    for row, t in zip(axes, targets):
        first = max(runs[t].values(), key=len)  # the longest run holds the whole target
        k = keys.get(t, {})
        for ax, (eye, (x, y)) in zip(row, I.EYES.items()):
            ax.plot(first[f"target.v.{x}"], first[f"target.v.{y}"], color=TARGET, lw=2.2, label="target")
            for ctrl, g in runs[t].items():
                ax.plot(g[f"v.{x}"], g[f"v.{y}"], lw=1.2, **controller_style(ctrl))
            if k.get("demonstrated"):
                pts = [_at_time(first, tt) for tt, _ in k["demonstrated"]]
                ax.scatter([p[f"target.v.{x}"] for p in pts], [p[f"target.v.{y}"] for p in pts], marker="*", s=60,
                           color="0.35", zorder=4, label="key struck (demonstration)")
            for ctrl, played in k.get("played", {}).items():
                if ctrl in runs[t] and played:
                    pts = [_at_time(runs[t][ctrl], tt) for tt, _ in played]
                    st = controller_style(ctrl)
                    ax.scatter([p[f"v.{x}"] for p in pts], [p[f"v.{y}"] for p in pts], marker="v", s=28,
                               color=st["color"], edgecolor="black", lw=0.4, zorder=5)
            ax.set_xlim(0, WIDTH)
            ax.set_ylim(HEIGHT, 0)  # image rows grow downwards
            ax.set_aspect("equal")
            ax.set_title(f"{t}: {I.EYE_NAMES[eye]} eye", fontsize=9)
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7)
    for row, t in zip(axes, targets):
        if keys.get(t):
            row[0].legend(fontsize=6, loc="lower left")
    fig.suptitle(f"Imitation in the image plane (px): targets {', '.join(targets)}", fontsize=10)
    return _save(fig, path, dpi)


def imitation_profiles(path, traj: pd.DataFrame, dpi: int = 110, keys: dict | None = None) -> Path:
    """x and y against time, left eye and right eye: the target and each controller; a row per
    target, and for a target with key presses a fifth panel: the notes demonstrated and played."""
    targets, runs = _runs(traj)
    keys = keys or {}
    ncol = 5 if any(keys.get(t) for t in targets) else 4
    fig, axes = plt.subplots(len(targets), ncol, figsize=(3.5 * ncol, 2.6 * len(targets)), squeeze=False)
    for row, t in zip(axes, targets):
        first = max(runs[t].values(), key=len)  # the longest run holds the whole target
        for ax, v in zip(row, I.V):
            ax.plot(first["time"], first[f"target.v.{v}"], color=TARGET, lw=2.2, label="target")
            for ctrl, g in runs[t].items():
                ax.plot(g["time"], g[f"v.{v}"], lw=1.2, **controller_style(ctrl))
            ax.set_title(f"{t}: {v} (px)", fontsize=9)
            ax.tick_params(labelsize=7)
        if ncol == 5:
            ax = row[4]
            k = keys.get(t)
            if not k:
                ax.axis("off")
                continue
            if k.get("demonstrated"):
                tt, nn = zip(*k["demonstrated"])
                ax.scatter(tt, nn, marker="*", s=70, color="0.35", label="demonstrated", zorder=3)
            for i, ctrl in enumerate(runs[t]):
                played = k.get("played", {}).get(ctrl, [])
                if played:
                    tt, nn = zip(*played)
                    st = controller_style(ctrl)
                    ax.scatter(tt, np.asarray(nn) + 0.25 * (i + 1), marker="v", s=26, color=st["color"],
                               edgecolor="black", lw=0.4, label=f"played: {st['label']}", zorder=4)
            ax.set_title(f"{t}: keys (MIDI note)", fontsize=9)
            ax.set_ylabel("MIDI note", fontsize=8)
            ax.set_xlim(0, float(first["time"].max()))  # the profiles' time axis
            ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=6)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Imitation: x / y profiles, left eye (the paper's) and right eye; targets {', '.join(targets)}",
                 fontsize=10)
    return _save(fig, path, dpi)


TRAIN_CURVES = ("loss", "recon", "kl", "nll")
HELDOUT = ("forward_model", "inverse_model", "imitation")


def training(path, curves: dict[str, pd.DataFrame], dpi: int = 110) -> Path:
    """Training curves from dvclive: each training curve in its own panel (log scale, so a
    curve is never hidden under another) and the held-out scores (MSE%) of Table 4's cases."""
    train = [n for n in TRAIN_CURVES if n in curves]
    held = [n for n in HELDOUT if n in curves]
    panels = len(train) + (1 if held else 0)
    fig, axes = plt.subplots(1, max(panels, 1), figsize=(4.2 * max(panels, 1), 3.2), squeeze=False)
    axes = axes[0]
    for ax, name in zip(axes, train):
        d = curves[name]
        yv = d[name].to_numpy(float)
        ax.plot(d["step"], yv, color="tab:blue")
        if (yv > 0).all():
            ax.set_yscale("log")
        ax.set_xlabel("epoch", fontsize=8)
        ax.set_ylabel(name + (" (log)" if (yv > 0).all() else ""), fontsize=8)
        ax.set_title(f"training {name} per epoch", fontsize=9)
    if held:
        ax = axes[len(train)]
        for name in held:
            d = curves[name]
            ax.plot(d["step"], d[name], "o-", ms=3, label=name)
        ax.set_yscale("log")
        ax.set_xlabel("epoch", fontsize=8)
        ax.set_ylabel("held-out MSE% (log)", fontsize=8)
        ax.set_title("held-out MSE% (Table 4's cases)", fontsize=9)
        ax.legend(fontsize=7)
    for ax in axes:
        ax.tick_params(labelsize=7)
    fig.suptitle(f"Training curves: {', '.join(train + held)}", fontsize=10)
    return _save(fig, path, dpi)
