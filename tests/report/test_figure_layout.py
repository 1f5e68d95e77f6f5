"""Every figure the report writes, checked as a reader sees it (tests/report/layout.py): no
title, axis label or legend clipped by the figure's edge, no legend over more than 2 % of an
axes' data points (layout.MAX_SHARE); and what each figure says about its data: the
multi-step band is the predicted std of the table, the error panel's axis is set by the
model, MIDI notes are whole numbers, the imitation panels are zoomed to the paths, the KL's
weight is shown."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from pipeline import layout
from pipeline.evaluation import compare
from pipeline.report import figures as FIG
from tests.report import layout as L
from tests.report.conftest import imitation_tables, prediction_tables
from tests.report.test_page import babbling_frames

MAX_SHARE = L.MAX_SHARE


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def bad_figure():
    """A title far wider than the figure and a legend in the middle of a dense line."""
    fig, ax = plt.subplots(figsize=(4, 3))
    x = np.linspace(0, 1, 400)
    ax.plot(x, np.full_like(x, 0.5), label="a flat line through the middle of the axes")
    ax.plot(x, x, label="a diagonal")
    ax.legend(loc="center", fontsize=12)
    fig.suptitle("A title that is much too long for a figure only four inches wide, clipped at both ends",
                 fontsize=12)
    return fig


def test_the_checks_fail_on_a_clipped_title_and_a_legend_over_the_data():
    found = L.problems(bad_figure(), MAX_SHARE)
    assert any(p.startswith("suptitle clipped") for p in found), found
    assert any("covers" in p and "legend of" in p for p in found), found


def test_the_checks_pass_the_same_figure_laid_out_properly():
    fig = bad_figure()
    FIG.suptitle(fig, fig._suptitle.get_text(), 12)
    fig.axes[0].get_legend().remove()
    FIG.legend_beside(fig.axes[0])
    fig.set_layout_engine("constrained")
    assert L.problems(fig, MAX_SHARE) == []


def test_a_corner_legend_over_the_peaks_of_a_wave_is_caught():
    """As the reconstruction's legend sat on the shoulder_pitch troughs (9 % of the points)."""
    fig, ax = plt.subplots(figsize=(4, 2.5))
    x = np.linspace(0, 40, 800)
    for i in range(3):
        ax.plot(x, np.sin(x / 2 + i), label=f"series {i}")
    ax.legend(loc="lower right", fontsize=7)
    found = L.problems(fig, MAX_SHARE)
    assert any("covers" in p for p in found) and L.problems(fig, 0.5) == []


def test_a_legend_outside_its_axes_over_the_next_panel_is_caught():
    fig, (a, b) = plt.subplots(1, 2, figsize=(6, 3))
    x = np.linspace(0, 1, 200)
    a.plot(x, x, label="left")
    b.plot(x, np.full_like(x, 0.5), label="right")
    a.legend(loc="center left", bbox_to_anchor=(1.1, 0.5), fontsize=14)  # over the right panel's line
    assert any("covers" in p for p in L.problems(fig, MAX_SHARE))


def recon_inputs(n=160, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n)
    truth = np.zeros((n, layout.DIM))
    for c in range(layout.DIM):
        truth[:, c] = 40 * np.sin(t / 6 + c)
    p, s = layout.channel_index("p_t.touch"), layout.channel_index("s_t.sound")
    truth[:, p] = np.where(t % 40 < 8, 1.0, -1.0)
    truth[:, s] = np.where(t % 40 < 8, 60 / 72, -1.0)
    preds = {}
    for case, noise in (("complete", 0.5), ("vision_only", 3.0)):
        mean = truth + rng.normal(0, noise, truth.shape)
        mean[:, s] = np.where(t % 40 < 8, 62 / 72, -1.0)
        std = np.full_like(truth, noise)
        std[:, s] = 0.1 if case == "vision_only" else 0.01  # the vision-only band: +/- 7 notes
        preds[case] = (mean, std)
    samples = 640 + t + (t >= 100) * 40  # a gap in the test split
    return truth, preds, samples


def multi_inputs():
    one, multi = prediction_tables(sources=("self", "piano_human"), n=60, starts=30, horizon=20)
    multi = multi.copy()
    # a model that drifts: its error grows with the step; the truth moves (constant velocity overshoots)
    for v in I_V:
        multi[f"true.{v}"] = 150 + 2.0 * (multi["start"] + multi["step"]) % 40
        multi[f"mean.{v}"] = multi[f"true.{v}"] + 0.8 * multi["step"]
    multi = multi[~((multi["start"] >= 30) & (multi["step"] > 15))]  # fewer rollouts at long horizons
    metrics = {str(h): {"px_mean": 0.8 * h, "within_1std": {v: 0.2 for v in I_V},
                        "baselines": {"hold": {"px_mean": 5.0}, "constant_velocity": {"px_mean": 30.0 * h}}}
               for h in (1, 10, 20)}
    frames = babbling_frames(first=0, n=80, cycle=6)
    return one, multi, metrics, frames[["sample", "cycle"]]


I_V = ("x_L", "y_L", "x_R", "y_R")


def keys_of(traj):
    t = traj["target"].iloc[-1]
    return {t: {"demonstrated": [(0.5, 60), (2.0, 62), (4.0, 64)],
                "played": {"model": [(0.6, 60), (2.1, 62)], "cartesian": [(0.55, 60), (4.1, 65)]}}}


def curves():
    ep = np.arange(200)
    out = {"loss": pd.DataFrame({"step": ep, "loss": 5 * np.exp(-ep / 30) + 0.1}),
           "recon": pd.DataFrame({"step": ep, "recon": 4 * np.exp(-ep / 30) + 0.1}),
           "kl": pd.DataFrame({"step": ep, "kl": 200 + 10 * ep}),
           "kl_weight": pd.DataFrame({"step": ep, "kl_weight": np.zeros(len(ep))})}
    for i, n in enumerate(FIG.HELDOUT):
        out[n] = pd.DataFrame({"step": ep[::50], n: (i + 1) * np.exp(-ep[::50] / 100)})
    return out


def comparison_result():
    s = lambda m, n: {"median": m, "q1": m * 0.9, "q3": m * 1.1, "n": n}
    return {"title": "Comparison on the simulated data (the main pipeline's quick schedule)", "models": [
        {"label": "mvae", "seeds": [0], "scores": {c: s(1.0, 1) for c in compare.CASES},
         "paper": {c: {"median": 1.1, "q1": 1.0, "q3": 1.2} for c in compare.CASES}},
        {"label": "vae", "seeds": [0, 1], "scores": {c: s(2.0, 2) for c in compare.CASES}, "paper": None}]}


def every_figure():
    """name -> Figure: every figure the report writes, from the fixtures' tables."""
    truth, preds, samples = recon_inputs()
    one, multi, metrics, cycles = multi_inputs()
    traj, _ = imitation_tables(steps=30)
    keys = keys_of(traj)
    return {
        "reconstruction": lambda: FIG.reconstruction_figure(truth, preds, samples, (0, 160), layout.UNITS, 72.0),
        "prediction_one_step": lambda: FIG.one_step_figure(one, "self"),
        "prediction_others": lambda: FIG.others_figure(one, ["piano_human"]),
        "prediction_multi_step": lambda: FIG.multi_step_figure(multi, metrics, "self", 0, cycles),
        "babbling": lambda: FIG.babbling_figure(babbling_frames(first=0, n=160, cycle=20), (0, 160)),
        "imitation_image": lambda: FIG.imitation_image_figure(traj, keys),
        "imitation_profiles": lambda: FIG.imitation_profiles_figure(traj, keys),
        "training": lambda: FIG.training_figure(curves()),
        "comparison": lambda: compare.chart_figure(comparison_result()),
    }


@pytest.mark.parametrize("name", list(every_figure()))
def test_no_title_is_clipped_and_no_legend_covers_the_data(name):
    fig = every_figure()[name]()
    assert L.problems(fig, MAX_SHARE) == []


def test_the_multi_step_band_is_the_tables_std_and_the_axis_is_the_models():
    one, multi, metrics, cycles = multi_inputs()
    fig = FIG.multi_step_figure(multi, metrics, "self", 0, cycles)
    start = FIG.swing_start(multi[multi["source"] == "self"], cycles)[0]
    g = multi[(multi["source"] == "self") & (multi["start"] == start)].sort_values("step")
    ax = fig.axes[0]  # x_L
    band = [c for c in ax.collections if c.get_label().startswith("+/- one predicted std")]
    assert len(band) == 1
    verts = band[0].get_paths()[0].vertices
    finite = verts[np.isfinite(verts).all(1)]
    height = finite[:, 1].max() - finite[:, 1].min()
    span_ = (g["mean.x_L"] + g["std.x_L"]).max() - (g["mean.x_L"] - g["std.x_L"]).min()
    assert height == pytest.approx(span_)  # the band drawn is mean +/- the table's std, in px
    sup = fig._suptitle.get_text().replace("\n", " ")
    assert "not propagated" in sup and "at n = 20 it holds 20 %" in sup
    err = fig.axes[4]
    cv = [line for line in err.get_lines() if line.get_label().startswith("constant velocity")][0]
    assert "off scale" in cv.get_label()
    drawn = {line.get_label(): np.nanmax(line.get_ydata()) for line in err.get_lines()}
    assert err.get_ylim()[1] == pytest.approx(1.15 * max(drawn["model"], drawn["hold still"], 20 * 0.8, 5.0))
    assert err.get_ylim()[1] < np.nanmax(cv.get_ydata())
    assert "rollouts at n = 1 to" in err.get_title().replace("\n", " ")  # n falls at long horizons


def test_midi_notes_are_whole_numbers():
    traj, _ = imitation_tables(steps=30)
    fig = FIG.imitation_profiles_figure(traj, keys_of(traj))
    keys_ax = [a for a in fig.axes if "keys (MIDI note)" in a.get_title()][0]
    ys = np.concatenate([c.get_offsets()[:, 1] for c in keys_ax.collections])
    assert np.array_equal(ys, np.round(ys)) and {60, 62, 64, 65} <= set(ys.astype(int))
    ticks = keys_ax.get_yticks()
    assert np.array_equal(ticks, np.round(ticks))
    fig = FIG.babbling_figure(babbling_frames(first=0, n=160, cycle=20), (0, 160))
    ticks = fig.axes[-1].get_yticks()
    assert np.array_equal(ticks, np.round(ticks))
    truth, preds, samples = recon_inputs()
    fig = FIG.reconstruction_figure(truth, preds, samples, (0, 160), layout.UNITS, 72.0)
    sound = [a for a in fig.axes if a.get_title().startswith("s_t.sound")][0]
    lo, hi = sound.get_ylim()
    assert lo <= 62 - 7.2 and hi >= 62 + 7.2  # the vision-only band (+/- 0.1 x 72) inside the axis
    assert np.array_equal(sound.get_yticks(), np.round(sound.get_yticks()))


def test_the_imitation_panels_are_zoomed_to_the_paths():
    traj, _ = imitation_tables(steps=30)
    fig = FIG.imitation_image_figure(traj, keys_of(traj))
    fig.draw_without_rendering()
    ax = fig.axes[0]
    d = traj[traj["target"] == traj["target"].iloc[0]]
    xs = np.concatenate([d["target.v.x_L"], d["v.x_L"]])
    x0, x1 = ax.get_xlim()
    assert x0 >= xs.min() - 0.5 * np.ptp(xs) and x1 <= xs.max() + 0.5 * np.ptp(xs)
    assert x0 < xs.min() and x1 > xs.max()  # every point inside, with a margin
    y0, y1 = ax.get_ylim()
    assert y0 > y1  # image rows grow downwards
    labels = set(fig.legends[0].get_texts()[i].get_text() for i in range(len(fig.legends[0].get_texts())))
    assert {"target", "key struck: demonstration"} <= labels
    assert any(lab.startswith("key struck: ") and "demonstration" not in lab for lab in labels)  # the controllers'


def test_the_kl_panel_says_its_weight():
    fig = FIG.training_figure(curves())
    titles = " ".join(a.get_title().replace("\n", " ") for a in fig.axes)
    assert "logged, weighted 0 (not in the loss)" in titles
    c = curves()
    c["kl_weight"]["kl_weight"] = 1.0
    titles = " ".join(a.get_title().replace("\n", " ") for a in FIG.training_figure(c).axes)
    assert "weighted 0" not in titles and "its weight in the loss" in titles


def test_one_seed_is_singular():
    fig = compare.chart_figure(comparison_result())
    labels = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert labels == ["mvae (1 seed)", "vae (2 seeds)"]
