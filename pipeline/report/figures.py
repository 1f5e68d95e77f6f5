"""The paper's figures (PNG, matplotlib), drawn from the stages' tables and metrics.

Every figure has two functions: ``<name>_figure(data...)`` builds and lays out the matplotlib
Figure (tests/report/layout.py inspects it: no title or axis label clipped, no legend over
the data), and ``<name>(path, data..., dpi)`` writes it as a PNG atomically and returns the
path. Legends sit outside the axes (beside a panel, below the figure or in an empty panel)
so that they never hide data; long titles are wrapped to the figure's width.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402

from pipeline import layout  # noqa: E402
from pipeline.io import save_figure  # noqa: E402
from pipeline.report import inputs as I  # noqa: E402

TRUE, MEAN, BAND = "black", "tab:blue", "tab:blue"
CASE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
TARGET = "0.45"
WIDTH, HEIGHT = 320, 240
CONTROLLER_MARKERS = ("v", "^", "s", "D", "P", "X")  # key presses, one shape per controller


def _save(fig, path, dpi: int) -> Path:
    return save_figure(fig, path, dpi, format="png")


def _subplots(nrows, ncols, figsize, **kw):
    """plt.subplots with the constrained layout (it keeps room for the suptitle and for
    legends outside the axes)."""
    return plt.subplots(nrows, ncols, figsize=figsize, layout="constrained", **kw)


def wrap(text: str, width_in: float, fontsize: float) -> str:
    """``text`` broken into lines that fit ``width_in`` inches at ``fontsize`` points (an
    average character is about 0.55 em wide; 0.9 of the width is used)."""
    chars = max(20, int(0.9 * width_in * 72 / (0.55 * fontsize)))
    return "\n".join(textwrap.wrap(text, chars))


def suptitle(fig, text: str, fontsize: float = 10):
    return fig.suptitle(wrap(text, fig.get_figwidth(), fontsize), fontsize=fontsize)


def title(ax, text: str, fontsize: float = 9):
    """An axes title wrapped to the axes' width (its share of the figure's)."""
    width = ax.get_position().width * ax.figure.get_figwidth()
    return ax.set_title(wrap(text, width, fontsize), fontsize=fontsize)


def unique_handles(axes):
    """(handles, labels) of every labelled artist in ``axes``, each label once, in order."""
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels and not lab.startswith("_"):
                handles.append(h)
                labels.append(lab)
    return handles, labels


def legend_below(fig, handles, labels, fontsize: float = 7, ncol: int | None = None):
    """One legend for the figure, below every axes (constrained layout keeps room for it)."""
    if not handles:
        return None
    ncol = ncol or min(len(labels), 4)
    return fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=fontsize, frameon=False)


def legend_beside(ax, fontsize: float = 7, **kw):
    """The axes' legend outside it, on its right."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=fontsize, **kw)


def integer_axis(ax, values, pad: int = 1) -> None:
    """A MIDI-note axis: integer ticks only, the limits whole notes around ``values``."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if len(v):
        ax.set_ylim(np.floor(v.min()) - pad, np.ceil(v.max()) + pad)
    ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True, nbins=6))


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


def _band(ax, x, mean, std, colour, label=None, band_label=None):
    x, mean, std = gapped(x, mean, std)
    ax.plot(x, mean, color=colour, lw=1.2, label=label)
    ax.fill_between(x, mean - std, mean + std, color=colour, alpha=0.25, lw=0, label=band_label)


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


def plural(n: int, word: str) -> str:
    """'1 seed', '2 seeds'."""
    return f"{n} {word}" + ("" if n == 1 else "s")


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


# --- reconstruction ----------------------------------------------------------------------

def reconstruction_figure(truth, preds: dict, samples, window, units, highest_note: float | None = None):
    """One panel per channel at t (q, v, p, s, u): the truth and, per input case, the
    reconstructed mean with a +/- one std band, over test rows [start, stop); touch 0 / 1 and
    sound in MIDI notes (``highest_note``: normalisation.json's metadata). The legend sits in
    the grid's first empty panel."""
    start, stop = window
    stop = min(stop, len(truth))
    sl = slice(start, stop)
    cols = [c for b in layout.BLOCKS.values() if b.time == "t" for c in b.columns]
    ncol = 4
    nrow = int(np.ceil((len(cols) + 1) / ncol))  # + 1: a free panel for the legend
    fig, axes = _subplots(nrow, ncol, (3.4 * ncol, 2.1 * nrow), sharex=True, squeeze=False)
    x = np.asarray(samples)[sl]
    for ax, c in zip(axes.flat, cols):
        drawn = []
        for (case, (mean, std)), colour in zip(preds.items(), CASE_COLOURS):
            m = to_units(mean[sl, c], c, highest_note)
            s = _unit_std(std[sl, c], c, highest_note)
            _band(ax, x, m, s, colour, f"{case} input: mean", f"{case} input: +/- one std")
            drawn += [m - s, m + s]
        t = to_units(truth[sl, c], c, highest_note)
        _line(ax, x, t, color=TRUE, lw=1.0, label="true")
        name = f"{layout.CHANNELS[c]} ({_unit_label(c, units, highest_note)})"
        if layout.CHANNELS[c].startswith("s_") and highest_note:
            # every band on the axis, up to the ends of the note scale (0 and the highest note)
            drawn = np.concatenate([t, *drawn])
            integer_axis(ax, np.clip(drawn, 0.0, highest_note))
            if (drawn[np.isfinite(drawn)] > highest_note).any() or (drawn[np.isfinite(drawn)] < 0).any():
                name += f", bands cut at the scale's 0-{highest_note:g}"
        title(ax, name)
        ax.tick_params(labelsize=7)
    spare = list(axes.flat[len(cols):])
    for ax in spare:
        ax.axis("off")
    handles, labels = unique_handles(axes.flat[:len(cols)])
    spare[0].legend(handles, labels, loc="center", fontsize=7, frameon=False)
    for i, ax in enumerate(axes.flat[:len(cols)]):
        if i + ncol >= len(cols):  # no panel with data below it: its own sample axis
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("babbling sample", fontsize=8)
    suptitle(fig, f"Reconstruction on the test split, rows {start}-{stop - 1} ({span(x)}): mean and +/- one "
                  "predicted std")
    return fig


def reconstruction(path, truth, preds: dict, samples, window, units, dpi: int = 110,
                   highest_note: float | None = None) -> Path:
    return _save(reconstruction_figure(truth, preds, samples, window, units, highest_note), path, dpi)


# --- prediction --------------------------------------------------------------------------

def _source_panels(axes, d: pd.DataFrame, x_col: str, name: str, band_label: str = "+/- one predicted std"):
    for ax, v in zip(axes, I.V):
        x = d[x_col].to_numpy()
        _band(ax, x, d[f"mean.{v}"].to_numpy(float), d[f"std.{v}"].to_numpy(float), MEAN, "predicted mean",
              band_label)
        _line(ax, x, d[f"true.{v}"].to_numpy(float), color=TRUE, lw=1.0, label="true")
        title(ax, f"{name}: {v} (px)")
        ax.tick_params(labelsize=7)


def first_run(d: pd.DataFrame, window: int) -> pd.DataFrame:
    """The first ``window`` rows of the first contiguous run of sample numbers."""
    s = d["sample"].to_numpy(np.int64)
    cut = np.nonzero(np.diff(s) > 1)[0]
    end = int(cut[0]) + 1 if len(cut) else len(d)
    return d.iloc[:min(end, window)]


def one_step_figure(one: pd.DataFrame, source: str = "self", window: int = 160):
    """One-step-ahead prediction of the source's visual trajectory: the first contiguous run of
    samples (at most ``window``), named in the title."""
    d = first_run(one[one["source"].astype(str) == source].sort_values("sample"), window)
    fig, axes = _subplots(1, 4, (13, 3.2))
    _source_panels(axes, d, "sample", source)
    for ax in axes:
        ax.set_xlabel("sample", fontsize=8)
    legend_below(fig, *unique_handles(axes))
    suptitle(fig, f"One-step prediction ({source}, {span(d['sample'])}) from vision only")
    return fig


def one_step(path, one: pd.DataFrame, source: str = "self", window: int = 160, dpi: int = 110) -> Path:
    return _save(one_step_figure(one, source, window), path, dpi)


def swing_start(multi: pd.DataFrame, cycles: pd.DataFrame | None, index: int = 0, into: int = 2):
    """The start of the ``index``-th rollout that begins ``into`` samples after its babbling
    swing began (the paper's Fig. 6: two steps into a swing); without the cycles, the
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
IN_SCALE = ("model", "hold")  # the error panel's y axis covers these; a baseline beyond is marked off scale


def rows_per_step(curves: dict) -> str:
    """'795 rollouts' or '795 rollouts at n = 1 to 550 at n = 50' (fewer where the truth runs out)."""
    rows, steps = curves["rows"], curves["step"]
    if len(rows) == 0:
        return "no rollouts"
    if rows.min() == rows.max():
        return plural(int(rows[0]), "rollout")
    return f"{plural(int(rows[0]), 'rollout')} at n = {int(steps[0])} to {int(rows[-1])} at n = {int(steps[-1])}"


def _error_panel(ax, curves: dict, metrics: dict | None) -> None:
    """The error per eye against the steps ahead: the model and the baselines, the y axis
    set by the model and holding still; a baseline beyond it is clipped, its exit marked with
    a triangle on the top edge and its largest value in its legend label."""
    points = {name: list(curves[name]) for name in BASE_STYLE}
    dots = {}
    if metrics:
        h = sorted(int(k) for k in metrics)
        dots["model"] = (h, [metrics[str(k)].get("px_mean") for k in h])
        for name in ("hold", "constant_velocity"):
            ys = [(metrics[str(k)].get("baselines") or {}).get(name, {}).get("px_mean") for k in h]
            if all(y is not None for y in ys):
                dots[name] = (h, ys)
    in_scale = [y for name in IN_SCALE for y in points[name] + list(dots.get(name, ([], []))[1]) if np.isfinite(y)]
    top = 1.15 * max(in_scale) if in_scale else None
    for name, st in BASE_STYLE.items():
        y = np.asarray(curves[name], dtype=np.float64)
        st = dict(st)
        over = np.nonzero(y > top)[0] if top is not None else []
        if len(over):
            st["label"] += f" (off scale from n = {int(curves['step'][over[0]])}; {y[np.isfinite(y)].max():.0f} px at most)"
            ax.plot([curves["step"][over[0]]], [top], marker="^", color=st["color"], ms=7, clip_on=False, ls="none")
        ax.plot(curves["step"], y, lw=1.2, **st)
        if name in dots:
            ax.plot(*dots[name], "o", color=st["color"], ms=4, label="prediction.json horizons" if name == "model" else None)
    if top is not None:
        ax.set_ylim(0, top)
    ax.set_xlabel("steps ahead n", fontsize=8)
    ax.set_ylabel("px per eye", fontsize=8)
    title(ax, f"error at step n, {rows_per_step(curves)}")
    ax.tick_params(labelsize=7)


def band_note(metrics: dict | None) -> str:
    """What the rollout's band is, and how much of the truth it held at the longest horizon."""
    note = ("band: +/- one predicted std (px), the std the model outputs at each step, scaled by the one-step "
            "calibration (predict.calibrate) and not propagated along the rollout, so it does not grow with the error")
    if metrics:
        h = max(int(k) for k in metrics)
        inside = (metrics[str(h)] or {}).get("within_1std")
        if inside:
            note += f"; at n = {h} it holds {100 * float(np.mean(list(inside.values()))):.0f} % of the true positions"
    return note


def multi_step_figure(multi: pd.DataFrame, metrics: dict | None, source: str = "self", start_index: int = 0,
                      cycles: pd.DataFrame | None = None):
    """One open-loop rollout against the truth, per v channel, started two samples into a
    babbling swing (``cycles``: the frames' sample and cycle), and the error against the steps
    ahead over all rollouts for the model, holding still and constant velocity (the
    horizons of prediction.json marked)."""
    d = multi[multi["source"].astype(str) == source]
    start, cyc = swing_start(d, cycles, start_index)
    g = d[d["start"] == start].sort_values("step")
    fig, axes = _subplots(1, 5, (17, 3.8))
    into = "" if cyc is None else ", 2 samples into its swing"
    _source_panels(axes[:4], g, "step", f"from sample {start}", "+/- one predicted std (calibrated, not propagated)")
    if cyc is not None:
        own = cyc.get(start)
        nxt = [int(s - start) for s, c in cyc.items() if s > start and c != own and cyc.get(s - 1) != c
               and s - start <= g["step"].max()]
        for ax in axes[:4]:
            for i, x in enumerate(nxt):
                ax.axvline(x - 0.5, color="0.6", ls=":", lw=0.8, label="the next swing starts" if i == 0 else None)
    for ax in axes[:4]:
        ax.set_xlabel("steps ahead", fontsize=8)
    _error_panel(axes[4], baseline_curves(d.reset_index(drop=True)), metrics)
    legend_below(fig, *unique_handles(axes), ncol=4)
    suptitle(fig, f"Multi-step prediction ({source}): rollout from sample {start}{into}, the prediction fed back as "
                  f"the next input; {band_note(metrics)}")
    return fig


def multi_step(path, multi: pd.DataFrame, metrics: dict | None, source: str = "self", start_index: int = 0,
               dpi: int = 110, cycles: pd.DataFrame | None = None) -> Path:
    return _save(multi_step_figure(multi, metrics, source, start_index, cycles), path, dpi)


def others_figure(one: pd.DataFrame, sources, window: int = 160):
    """One-step prediction of each other agent's visual trajectory: a row per source, its
    first ``window`` tracked samples (a line breaks where the hand was not tracked)."""
    fig, axes = _subplots(len(sources), 4, (13, 2.7 * len(sources) + 0.9), squeeze=False)
    titles = []
    for row, src in zip(axes, sources):
        d = one[one["source"].astype(str) == src].sort_values("sample").head(window)
        _source_panels(row, d, "sample", src)
        titles.append(f"{src} {span(d['sample'])}")
    for ax in axes[-1]:
        ax.set_xlabel("sample", fontsize=8)
    legend_below(fig, *unique_handles(axes.flat))
    suptitle(fig, "Prediction of others' trajectories (one step, vision only): " + "; ".join(titles))
    return fig


def others(path, one: pd.DataFrame, sources, window: int = 160, dpi: int = 110) -> Path:
    return _save(others_figure(one, sources, window), path, dpi)


# --- babbling ----------------------------------------------------------------------------

def babbling_figure(frames: pd.DataFrame, window):
    """The paper's figure of the self-exploration data: q, v, u, p and s against time over
    babbling samples [start, stop) (lines break where the hand is lost); legends beside the
    panels, the notes on whole MIDI numbers."""
    from pipeline.dataset import frames as frames_table

    start, stop = window
    d = frames[(frames["sample"] >= start) & (frames["sample"] < stop)].sort_values("sample")
    x = d["sample"].to_numpy()
    panels = [("q", "joint positions q (deg)"), ("v", "hand in the eyes v (px)"), ("u", "commands u (deg/s)"),
              ("p", "touch p (0 / 1)"), ("s", "sound s (MIDI note;\nblank: silent)")]
    fig, axes = _subplots(len(panels), 1, (11, 1.9 * len(panels)), sharex=True)
    for ax, (f, label) in zip(axes, panels):
        notes = []
        for col in frames_table.columns(f):
            y = d[col].to_numpy(float)
            if f == "s":
                y = np.where(y >= 0, y, np.nan)
                notes.append(y)
            if f in ("p", "s"):
                ax.step(x, y, where="post", lw=1.0, label=col.split(".", 1)[1])
            else:
                _line(ax, x, y, lw=1.0, label=col.split(".", 1)[1])
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7)
        if f in ("q", "v", "u"):
            legend_beside(ax, fontsize=6)
        if f == "s":
            integer_axis(ax, np.concatenate(notes) if notes else [])
    axes[3].set_ylim(-0.1, 1.1)
    axes[3].set_yticks([0, 1])
    axes[-1].set_xlabel("babbling sample", fontsize=8)
    suptitle(fig, f"Self-exploration data (motor babbling), {span(x)}")
    return fig


def babbling(path, frames: pd.DataFrame, window, dpi: int = 110) -> Path:
    return _save(babbling_figure(frames, window), path, dpi)


# --- imitation ---------------------------------------------------------------------------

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


def _marker(runs: dict, ctrl) -> str:
    return CONTROLLER_MARKERS[list(runs).index(ctrl) % len(CONTROLLER_MARKERS)]


def zoom(ax, xs, ys, margin: float = 0.08, least: float = 10.0) -> None:
    """Axis limits around the finite points (xs, ys) with a margin of ``margin`` of the larger
    span (at least ``least`` px), equal scales, image rows growing downwards."""
    xs = np.asarray(xs, dtype=np.float64)
    ys = np.asarray(ys, dtype=np.float64)
    ok = np.isfinite(xs) & np.isfinite(ys)
    if not ok.any():
        ax.set_xlim(0, WIDTH)
        ax.set_ylim(HEIGHT, 0)
        return
    x0, x1, y0, y1 = xs[ok].min(), xs[ok].max(), ys[ok].min(), ys[ok].max()
    pad = max(least, margin * max(x1 - x0, y1 - y0))
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y1 + pad, y0 - pad)  # image rows grow downwards
    ax.set_aspect("equal", adjustable="box")


def imitation_image_figure(traj: pd.DataFrame, keys: dict | None = None):
    """Target and executed trajectories in the image plane of each eye, zoomed to the paths
    (the image's border drawn where it is in view); a row per target; key presses (``keys``:
    sources.key_presses) where the demonstration and each controller struck."""
    targets, runs = _runs(traj)
    keys = keys or {}
    fig, axes = _subplots(len(targets), 2, (8.5, 3.2 * len(targets) + 1.0), squeeze=False)
    for row, t in zip(axes, targets):
        first = max(runs[t].values(), key=len)  # the longest run holds the whole target
        k = keys.get(t, {})
        for ax, (eye, (x, y)) in zip(row, I.EYES.items()):
            ax.add_patch(Rectangle((0, 0), WIDTH, HEIGHT, fill=False, ec="0.8", lw=0.8, zorder=0))
            xs = [first[f"target.v.{x}"].to_numpy(float)]
            ys = [first[f"target.v.{y}"].to_numpy(float)]
            ax.plot(xs[0], ys[0], color=TARGET, lw=2.2, label="target")
            for ctrl, g in runs[t].items():
                ax.plot(g[f"v.{x}"], g[f"v.{y}"], lw=1.2, **controller_style(ctrl))
                xs.append(g[f"v.{x}"].to_numpy(float))
                ys.append(g[f"v.{y}"].to_numpy(float))
            if k.get("demonstrated"):
                pts = [_at_time(first, tt) for tt, _ in k["demonstrated"]]
                ax.scatter([p[f"target.v.{x}"] for p in pts], [p[f"target.v.{y}"] for p in pts], marker="*", s=60,
                           color="0.35", zorder=4, label="key struck: demonstration")
            for ctrl, played in k.get("played", {}).items():
                if ctrl in runs[t] and played:
                    pts = [_at_time(runs[t][ctrl], tt) for tt, _ in played]
                    st = controller_style(ctrl)
                    ax.scatter([p[f"v.{x}"] for p in pts], [p[f"v.{y}"] for p in pts], marker=_marker(runs[t], ctrl),
                               s=28, color=st["color"], edgecolor="black", lw=0.4, zorder=5,
                               label=f"key struck: {st['label']}")
            zoom(ax, np.concatenate(xs), np.concatenate(ys))
            title(ax, f"{t}: {I.EYE_NAMES[eye]} eye (px, zoomed to the paths)")
            ax.tick_params(labelsize=7)
    legend_below(fig, *unique_handles(axes.flat), ncol=3)
    suptitle(fig, f"Imitation in the image plane (px): targets {', '.join(targets)}")
    return fig


def imitation_image(path, traj: pd.DataFrame, dpi: int = 110, keys: dict | None = None) -> Path:
    return _save(imitation_image_figure(traj, keys), path, dpi)


def imitation_profiles_figure(traj: pd.DataFrame, keys: dict | None = None):
    """x and y against time, left eye and right eye: the target and each controller; a row per
    target, and for a target with key presses a fifth panel: the notes demonstrated and played
    (whole MIDI notes; a marker shape per controller)."""
    targets, runs = _runs(traj)
    keys = keys or {}
    ncol = 5 if any(keys.get(t) for t in targets) else 4
    fig, axes = _subplots(len(targets), ncol, (3.5 * ncol, 2.6 * len(targets) + 1.0), squeeze=False)
    for row, t in zip(axes, targets):
        first = max(runs[t].values(), key=len)  # the longest run holds the whole target
        for ax, v in zip(row, I.V):
            ax.plot(first["time"], first[f"target.v.{v}"], color=TARGET, lw=2.2, label="target")
            for ctrl, g in runs[t].items():
                ax.plot(g["time"], g[f"v.{v}"], lw=1.2, **controller_style(ctrl))
            title(ax, f"{t}: {v} (px)")
            ax.tick_params(labelsize=7)
        if ncol == 5:
            _keys_panel(row[4], t, runs[t], keys.get(t), float(first["time"].max()))
    for ax in axes[-1]:
        ax.set_xlabel("time (s)", fontsize=8)
    legend_below(fig, *unique_handles(axes.flat), ncol=4)
    suptitle(fig, f"Imitation: x / y profiles, left eye (the paper's) and right eye; targets {', '.join(targets)}")
    return fig


def _keys_panel(ax, target, runs: dict, k: dict | None, t_max: float) -> None:
    if not k:
        ax.axis("off")
        return
    notes = []
    if k.get("demonstrated"):
        tt, nn = zip(*k["demonstrated"])
        ax.scatter(tt, nn, marker="*", s=90, color="0.35", label="key struck: demonstration", zorder=3)
        notes += nn
    for ctrl in runs:
        played = k.get("played", {}).get(ctrl, [])
        if played:
            tt, nn = zip(*played)
            st = controller_style(ctrl)
            ax.scatter(tt, nn, marker=_marker(runs, ctrl), s=30, color=st["color"], edgecolor="black", lw=0.4,
                       label=f"key struck: {st['label']}", zorder=4, alpha=0.85)
            notes += nn
    title(ax, f"{target}: keys (MIDI note)")
    ax.set_ylabel("MIDI note", fontsize=8)
    ax.set_xlim(0, t_max)  # the profiles' time axis
    integer_axis(ax, notes)
    ax.tick_params(labelsize=7)


def imitation_profiles(path, traj: pd.DataFrame, dpi: int = 110, keys: dict | None = None) -> Path:
    return _save(imitation_profiles_figure(traj, keys), path, dpi)


# --- training ----------------------------------------------------------------------------

TRAIN_CURVES = ("loss", "recon", "kl", "nll")
HELDOUT = ("forward_model", "inverse_model", "imitation")
WEIGHT_COLOUR = "tab:red"


def _kl_weight(ax, curves: dict) -> str:
    """The KL term's weight on a second y axis of the KL panel; the panel's title says
    whether the logged KL entered the loss."""
    w = curves.get("kl_weight")
    if w is None:
        return "training kl per epoch"
    wv = w["kl_weight"].to_numpy(float)
    twin = ax.twinx()
    twin.plot(w["step"], wv, color=WEIGHT_COLOUR, lw=1.0, ls="--", label="kl weight (right axis)")
    twin.set_ylabel("kl weight in the loss", fontsize=8, color=WEIGHT_COLOUR)
    twin.tick_params(labelsize=7, colors=WEIGHT_COLOUR)
    if np.all(wv == 0):
        twin.set_ylim(-0.05, 1.0)
        return "training kl per epoch: logged, weighted 0 (not in the loss)"
    return "training kl per epoch and its weight in the loss"


def training_figure(curves: dict[str, pd.DataFrame]):
    """Training curves from dvclive: each training curve in its own panel (log scale, so a
    curve is never hidden under another), the KL with its weight in the loss, and the
    held-out scores (MSE%) of Table 4's cases."""
    train = [n for n in TRAIN_CURVES if n in curves]
    held = [n for n in HELDOUT if n in curves]
    panels = len(train) + (1 if held else 0)
    fig, axes = _subplots(1, max(panels, 1), (4.2 * max(panels, 1) + (1.5 if held else 0), 3.4), squeeze=False)
    axes = axes[0]
    for ax, name in zip(axes, train):
        d = curves[name]
        yv = d[name].to_numpy(float)
        ax.plot(d["step"], yv, color="tab:blue")
        log_scale = bool((yv > 0).all())
        if log_scale:
            ax.set_yscale("log")
        ax.set_xlabel("epoch", fontsize=8)
        ax.set_ylabel(name + (" (log)" if log_scale else ""), fontsize=8)
        title(ax, _kl_weight(ax, curves) if name == "kl" else f"training {name} per epoch")
    if held:
        ax = axes[len(train)]
        for name in held:
            d = curves[name]
            ax.plot(d["step"], d[name], "o-", ms=3, label=name)
        ax.set_yscale("log")
        ax.set_xlabel("epoch", fontsize=8)
        ax.set_ylabel("held-out MSE% (log)", fontsize=8)
        title(ax, "held-out MSE% (Table 4's cases)")
        legend_beside(ax)
    for ax in axes:
        ax.tick_params(labelsize=7)
    suptitle(fig, f"Training curves: {', '.join(train + held)}")
    return fig


def training(path, curves: dict[str, pd.DataFrame], dpi: int = 110) -> Path:
    return _save(training_figure(curves), path, dpi)
