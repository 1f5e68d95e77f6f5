"""Scores (MSE%, pixels, keys) and the target loaders, on small tables written here."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from pipeline.control import scoring, targets as T
from pipeline.dataset import frames as frames_table
from pipeline.dataset.tables import write_table
from pipeline.errors import DataError
from pipeline.layout import JOINTS


def test_mse_percent_and_pixels_on_known_errors():
    half = np.array([100.0, 50.0, 100.0, 50.0])
    tgt = np.zeros((2, 4))
    got = np.array([[3.0, 4.0, 0.0, 0.0], [0.0, 0.0, 6.0, 8.0]])
    s = scoring.vision(tgt, got, half)
    d = got / half
    assert s["mse_percent"] == pytest.approx(np.mean(d ** 2) / 4 * 100)
    assert s["px_mean_L"] == pytest.approx(2.5) and s["px_mean_R"] == pytest.approx(5.0)
    assert s["px_mean"] == pytest.approx(3.75)
    assert s["px_rmse"] == pytest.approx(np.sqrt((25 + 0 + 0 + 100) / 4))
    assert s["steps"] == 2


def test_rows_with_a_nan_are_not_scored():
    s = scoring.vision(np.zeros((2, 4)), np.array([[np.nan] * 4, [1.0, 0, 0, 0]]), np.ones(4))
    assert s["steps"] == 1 and s["px_mean_L"] == pytest.approx(1.0)
    assert scoring.vision(np.zeros((1, 4)), np.full((1, 4), np.nan), np.ones(4))["mse_percent"] is None


def test_keys_are_matched_in_order():
    assert scoring.lcs([60, 62, 64], [60, 64, 62, 64]) == 3
    s = scoring.notes([64, 67], [64, 64, 65])
    assert s["matched"] == 1 and s["precision"] == pytest.approx(1 / 3) and s["recall"] == pytest.approx(0.5)
    s = scoring.notes([64, 67], [])
    assert s["precision"] is None and s["recall"] == 0.0
    # order matters: the same notes played backwards match one
    assert scoring.notes([64, 67], [67, 64])["matched"] == 1


def _frames(n=40):
    rng = np.random.default_rng(0)
    df = pd.DataFrame({"sample": np.arange(n), "time": np.arange(n) / 4.0})
    for i, c in enumerate(T.V):
        df[c] = 100 + 10 * i + np.arange(n)
    for j in JOINTS:
        df[f"q.{j}"] = rng.uniform(-10, 10, n)
    return df


def test_babbling_segments_are_contiguous_windows_of_the_test_runs():
    df = _frames()
    test_rows = np.r_[5:18, 25:40]  # pair numbers: runs [5, 17] and [25, 39]
    segs = T.babbling(df, test_rows, steps=5, count=10, seed=0)
    assert len(segs) == 4  # samples 4-9, 10-15 | 24-29, 30-35
    for s in segs:
        assert len(s.sample) == 6 and np.all(np.diff(s.sample) == 1)
        assert any(s.sample[0] >= a - 1 and s.sample[-1] <= b for a, b in ((5, 17), (25, 39)))
        assert np.allclose(s.v, df.loc[s.sample, T.V].to_numpy())
        assert np.allclose(s.start_q, df.loc[s.sample[0], [f"q.{j}" for j in JOINTS]].to_numpy(float))
    assert [s.sample[0] for s in T.babbling(df, test_rows, 5, 2, seed=0)] == \
        [s.sample[0] for s in T.babbling(df, test_rows, 5, 2, seed=0)]  # deterministic
    with pytest.raises(DataError, match="segment_steps"):
        T.babbling(df, test_rows, steps=30, count=2, seed=0)


def observed_table(path, v, notes, fps=4.0):
    """An observed table in the observe stage's contract (the frames schema's columns for
    sample, time, v, v_true, v_features, lost, edge, in_view, hand_pixels, s)."""
    n = len(v)
    lost = ~np.isfinite(v)
    lost_eye = np.stack([lost[:, :2].any(1), lost[:, 2:].any(1)], 1)
    v = np.where(np.repeat(lost_eye, 2, axis=1), np.nan, v)
    df = pd.DataFrame({"sample": np.arange(n), "time": np.arange(n) / fps})
    for name, values in (("v", v), ("v_true", v), ("v_features", v), ("lost", lost_eye),
                         ("edge", np.zeros((n, 2), bool)), ("in_view", np.ones((n, 2), bool)),
                         ("hand_pixels", np.full((n, 2), 100)), ("s", np.full((n, 1), -1))):
        for c, col in zip(frames_table.columns(name), np.asarray(values).T):
            df[c] = col.astype(frames_table.FEATURES[name][0])
    write_table(path, df, {"kind": "observed", "agent": "piano_human", "fps": fps, "notes": notes})
    return path


def test_the_observed_table_loads_with_its_notes_and_a_nearest_start(tmp_path):
    frames = _frames()
    v = frames[T.V].to_numpy(float)[10:20].copy()
    v[0] = np.nan  # not yet tracked: left out
    v[4, 2] = np.nan  # lost in one eye: kept, the loop skips it
    notes = [{"time": 2.0, "note": 67, "velocity": 90}, {"time": 1.0, "note": 64, "velocity": 80}]
    path = observed_table(tmp_path / "piano_human.parquet", v, notes)
    train = np.ones(len(frames), bool)
    tgt = T.observed(path, "piano_human", frames, train, 4.0, "nearest")
    assert tgt.notes == [64, 67]  # in time order
    assert len(tgt.v) == 9 and np.isnan(tgt.v[3, 2:]).all() and np.isfinite(tgt.v[3, :2]).all()
    assert np.allclose(tgt.start_q, frames.loc[11, [f"q.{j}" for j in JOINTS]].to_numpy(float))
    train[11] = False  # the nearest frame is a test frame: not used
    tgt = T.observed(path, "piano_human", frames, train, 4.0, "nearest")
    assert not np.allclose(tgt.start_q, frames.loc[11, [f"q.{j}" for j in JOINTS]].to_numpy(float))
    tgt = T.observed(path, "piano_human", frames, train, 4.0, "babbling_start")
    assert np.allclose(tgt.start_q, [-35, 35, 0, 50])


def test_a_wrong_observed_table_is_a_data_error_naming_it(tmp_path):
    frames = _frames()
    v = frames[T.V].to_numpy(float)[:5]
    path = observed_table(tmp_path / "a.parquet", v, [], fps=30.0)
    with pytest.raises(DataError, match="fps"):
        T.observed(path, "x", frames, np.ones(len(frames), bool), 4.0, "nearest")
    bad = tmp_path / "b.parquet"
    write_table(bad, pd.DataFrame({"sample": [0, 1]}), {"kind": "observed"})
    with pytest.raises(DataError, match="b.parquet.*missing column"):
        T.observed(bad, "x", frames, np.ones(len(frames), bool), 4.0, "nearest")
