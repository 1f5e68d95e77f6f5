"""The figures a reviewer reads: titles that name the rows they draw, no line across a gap in
time, touch and sound in their own units, the multi-step rollout started two samples into a
swing with its baselines (the comparison chart: tests/evaluation/test_compare.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from pipeline import layout
from pipeline.report import figures as FIG
from tests.report.conftest import imitation_tables, prediction_tables
from tests.report.test_page import babbling_frames


@pytest.fixture
def titles(monkeypatch):
    """figure file name -> (suptitle, the axes' titles), captured as each figure is saved."""
    seen = {}
    save = FIG._save

    def spy(fig, path, dpi, **kw):
        flat = lambda t: t.replace("\n", " ")  # noqa: E731  (titles are wrapped to the figure's width)
        seen[path.name] = (flat(fig._suptitle.get_text()) if fig._suptitle else "", [flat(a.get_title()) for a in fig.axes])
        seen[path.name + ":lines"] = [line for a in fig.axes for line in a.get_lines()]
        seen[path.name + ":bars"] = sum(len(a.patches) for a in fig.axes)
        seen[path.name + ":errorbars"] = [(c.has_xerr, a.get_title()) for a in fig.axes for c in a.containers
                                          if hasattr(c, "has_xerr")]
        return save(fig, path, dpi, **kw)

    monkeypatch.setattr(FIG, "_save", spy)
    return seen


def test_gapped_breaks_a_line_at_a_gap_in_time():
    x, y = FIG.gapped([1, 2, 3, 10, 11], [5, 6, 7, 8, 9])
    assert np.isnan(x[3]) and np.isnan(y[3]) and list(x[:3]) == [1, 2, 3] and list(x[4:]) == [10, 11]
    x, _ = FIG.gapped([1, 2, 3], [0, 0, 0])
    assert not np.isnan(x).any()
    assert FIG.span([640, 641, 642, 1442, 1443]) == "samples 640-642, 1442-1443"


def test_touch_and_sound_are_drawn_in_their_own_units():
    p, s = layout.CHANNELS.index("p_t.touch"), layout.CHANNELS.index("s_t.sound")
    assert list(FIG.to_units(np.array([-1.0, 1.0]), p, 72)) == [0.0, 1.0]
    snd = FIG.to_units(np.array([-1.0, 64 / 72]), s, 72)
    assert np.isnan(snd[0]) and snd[1] == pytest.approx(64)  # silent: no note drawn
    q = layout.CHANNELS.index("q_t.elbow")
    assert FIG.to_units(np.array([42.0]), q, 72)[0] == 42.0  # physical already


def test_the_titles_name_the_rows_they_draw(tmp_path, titles):
    one, multi = prediction_tables(sources=("self", "piano_human"), n=8, starts=9, horizon=5)
    one.loc[one.index[5:8], "sample"] += 100  # a gap in the test split after sample 14
    FIG.one_step(tmp_path / "one.png", one, "self", dpi=30)
    sup, _ = titles["one.png"]
    assert "samples 10-14" in sup and "self" in sup  # the first contiguous run, named
    lines = titles["one.png:lines"]
    assert all(np.nanmax(line.get_xdata()) <= 14 for line in lines)
    FIG.others(tmp_path / "others.png", one, ["piano_human"], dpi=30)
    assert "piano_human samples 10-17" in titles["others.png"][0]

    frames = babbling_frames(first=5, n=20, cycle=6)
    FIG.multi_step(tmp_path / "multi.png", multi, None, "self", 0, 30, frames[["sample", "cycle"]])
    sup, axes = titles["multi.png"]
    assert "from sample 14, 2 samples into its swing" in sup  # cycle 2 starts at sample 12
    assert any("error at step n" in t for t in axes)
    labels = {line.get_label().split(" (")[0] for line in titles["multi.png:lines"]}  # '(off scale ...)'
    assert {"model", "hold still", "constant velocity"} <= labels

    traj, _ = imitation_tables()
    FIG.imitation_image(tmp_path / "im.png", traj, 30)
    assert "babbling_0, piano_human" in titles["im.png"][0]
    keys = {"piano_human": {"demonstrated": [(0.5, 60), (1.0, 62)], "played": {"model": [(0.6, 60)]}}}
    FIG.imitation_profiles(tmp_path / "prof.png", traj, 30, keys)
    assert any("keys (MIDI note)" in t for t in titles["prof.png"][1])

    FIG.babbling(tmp_path / "bab.png", babbling_frames(), (95, 110), 30)
    assert "samples 95-109" in titles["bab.png"][0]
    curves = {n: pd.DataFrame({"step": [0, 1, 2], n: [3.0, 2.0, 1.0]}) for n in ("loss", "recon", "forward_model")}
    FIG.training(tmp_path / "train.png", curves, 30)
    sup, axes = titles["train.png"]
    assert "loss, recon, forward_model" in sup and len([a for a in axes if a]) == 3  # one panel per curve
