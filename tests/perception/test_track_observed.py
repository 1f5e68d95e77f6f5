"""The track stage on short real observations: the observed tables, the tracker on the other
agent's hand, scores, and reading the table back with checks."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pandas as pd
import pytest

from pipeline.capture import mcap_io, observe as ob
from pipeline.cli import main
from pipeline.dataset import frames as frames_table, tables
from pipeline.errors import DataError
from pipeline.perception import observed as O, recording as R, track
from pipeline.simulation import piano

PARAMS = """
babble: {}
observe:
  seed: 0
  piano_human:
    melody: [62, 65]
    note_period: 3.2
    move_time: 1.0
    press_time: 0.5
    hold: 0.8
    lead_in: 1.0
    lead_out: 1.0
  free_motion:
    duration: 6.0
track:
  workers: 1
"""


def write_reference(path):
    """A babbling-like recording for the piano player's press points: keys 1 (D) and 3 (F)
    at their bottom stop with the robot's hand centre at its place for them (m; the babbling's
    default keyboard at (-0.33, 0.32, 0.026))."""
    points = {1: (-0.342, 0.228, 0.057), 3: (-0.346, 0.276, 0.059)}
    with open(path, "wb") as f:
        rec = mcap_io.Recording(f, topics=["/piano/keys", "/ground_truth/hand"])
        for i in range(12):
            key = 1 if i < 6 else 3
            dep = [0.0] * piano.NUM_KEYS
            dep[key] = piano.TRAVEL
            rec.json("/piano/keys", {"depression_m": dep, "sounding": []}, i * 250_000_000)
            rec.json("/ground_truth/hand", {"frame_id": "world", "position_m": list(points[key])}, i * 250_000_000)
        rec.finish()
    return path


@pytest.fixture(scope="module")
def observed(tmp_path_factory):
    """Both demonstrations recorded, then tracked, as the dvc stages do (CLI)."""
    d = tmp_path_factory.mktemp("observed")
    params = d / "params.yaml"
    params.write_text(PARAMS)
    ref = write_reference(d / "babbling.mcap")
    assert main(["observe", "--params", str(params), "--out-dir", str(d / "raw"), "--babbling", str(ref)]) == 0
    out = {"params": params, "dir": d}
    for agent in ob.AGENTS:
        frames, metrics = d / "processed" / f"{agent}.parquet", d / "metrics" / f"tracking_{agent}.json"
        assert main(["track", "--params", str(params), "--input", str(d / "raw" / f"{agent}.mcap"),
                     "--frames", str(frames), "--metrics", str(metrics)]) == 0
        out[agent] = {"mcap": d / "raw" / f"{agent}.mcap", "frames": frames, "metrics": metrics}
    return out


@pytest.mark.parametrize("agent", ob.AGENTS)
def test_observed_table_one_row_per_sample_in_the_frames_names(observed, agent):
    df, meta = O.read_observed(observed[agent]["frames"])
    expected = [c for f in ("sample", "time", "v", "v_true", "v_features", "lost", "edge", "in_view",
                            "hand_pixels", "s") for c in frames_table.columns(f)]
    assert list(df.columns) == expected == O.COLUMNS
    assert str(df["sample"].dtype) == "int64" and str(df["s.sound"].dtype) == "int64"
    n = len(list(R.iter_images(observed[agent]["mcap"], "left")))
    assert len(df) == n and np.array_equal(df["sample"], np.arange(n))
    assert np.allclose(df["time"], df["sample"] / 4.0)
    assert meta["kind"] == "observed" and meta["agent"] == agent and meta["fps"] == 4.0
    assert meta["source"] == str(observed[agent]["mcap"]) and meta["seed"] == 0
    assert not {"q", "u", "p"} & set(meta["features"])


def test_sound_column_and_notes_are_the_demonstrators(observed):
    df, meta = O.read_observed(observed["piano_human"]["frames"])
    assert [n["note"] for n in meta["notes"]] == [62, 65]
    assert [n["note"] for n in meta["notes_asked"]] == [62, 65]
    assert all(1 <= n["velocity"] <= 127 and n["time"] > 0 for n in meta["notes"])
    s = df["s.sound"].to_numpy()
    assert set(np.unique(s)) == {-1, 62, 65}
    # each note sounds from the first sample after its note-on
    for note in meta["notes"]:
        first = df.loc[df["s.sound"] == note["note"], "time"].min()
        assert note["time"] <= first <= note["time"] + 0.25 + 1e-9
    df_free, meta_free = O.read_observed(observed["free_motion"]["frames"])
    assert (df_free["s.sound"] == -1).all() and meta_free["notes"] == []


@pytest.mark.parametrize("agent", ob.AGENTS)
def test_tracker_follows_the_other_agents_hand(observed, agent):
    m = json.loads(observed[agent]["metrics"].read_text())
    assert m["agent"] == agent and m["frames"] > 20
    for eye in ("left", "right", "overall"):
        assert m[eye]["lost_in_view"] < 0.05
        assert m[eye]["visible"]["median_px"] <= 2.0 and m[eye]["visible"]["p95_px"] <= 5.0
        # the glove's box centre vs its visible top: a few px apart, not a different object
        assert m[eye]["mesh_centroid"]["median_px"] < 15
    df, _ = O.read_observed(observed[agent]["frames"])
    sig = R.read_observed_signals(observed[agent]["mcap"])
    for eye, side in R.SIDE.items():
        # every grey pixel the tracker keeps is the glove's (nothing else in view is grey)
        truth = sig.truth[eye]["hand_pixels"]
        found = df[f"hand_pixels.{side}"].to_numpy()
        ok = truth > 300
        assert ok.mean() > 0.8 and np.all(np.abs(found[ok] / truth[ok] - 1) < 0.05)
        err = np.hypot(df[f"v.x_{side}"] - sig.truth[eye]["visible_u"], df[f"v.y_{side}"] - sig.truth[eye]["visible_v"])
        assert np.nanmedian(err[ok]) < 2.0


def test_piano_metrics_count_the_notes(observed):
    m = json.loads(observed["piano_human"]["metrics"].read_text())
    assert m["notes"] == {"asked": 2, "played": 2, "played_as_asked": 2}


def test_default_outputs_are_per_agent_never_the_babbling_frames(observed, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["track", "--params", str(observed["params"]), "--input",
                 str(observed["free_motion"]["mcap"])]) == 0
    assert (tmp_path / "data/processed/others/free_motion.parquet").exists()
    assert (tmp_path / "reports/metrics/tracking_free_motion.json").exists()
    assert not (tmp_path / "data/processed/frames.parquet").exists()
    a, _ = O.read_observed(tmp_path / "data/processed/others/free_motion.parquet")
    b, _ = O.read_observed(observed["free_motion"]["frames"])
    pd.testing.assert_frame_equal(a, b)


def test_read_observed_rejects_other_tables(observed, tmp_path):
    df, meta = O.read_observed(observed["free_motion"]["frames"])
    tables.write_table(tmp_path / "frames_kind.parquet", df, {**meta, "kind": "frames"})
    with pytest.raises(DataError, match="not an observed table"):
        O.read_observed(tmp_path / "frames_kind.parquet")
    tables.write_table(tmp_path / "missing.parquet", df.drop(columns=["v.y_R"]), meta)
    with pytest.raises(DataError) as err:
        O.read_observed(tmp_path / "missing.parquet")
    assert err.value.column == "v.y_R"
    bad = df.copy()
    bad.loc[3, "v.x_L"] = np.nan  # lost must say so
    tables.write_table(tmp_path / "nan.parquet", bad, meta)
    with pytest.raises(DataError) as err:
        O.read_observed(tmp_path / "nan.parquet")
    assert err.value.column == "v.x_L" and err.value.row == 3
    with pytest.raises(DataError, match="no such file"):
        O.read_observed(tmp_path / "absent.parquet")


def test_truncated_observation_is_a_data_error_and_writes_nothing(observed, tmp_path):
    raw = observed["piano_human"]["mcap"].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(raw[: len(raw) // 2])
    args = argparse.Namespace(params=str(observed["params"]), input=str(cut), frames=str(tmp_path / "o.parquet"),
                              meta_dir=str(tmp_path / "meta"), metrics=str(tmp_path / "m.json"))
    with pytest.raises(DataError):
        track.run(args)
    assert not (tmp_path / "o.parquet").exists() and not (tmp_path / "m.json").exists()


def test_babbling_frames_give_the_range_share_and_the_robot_model_stays_the_robots(observed, tracked_with_model,
                                                                                   tmp_path):
    """With the babbling's frames table: the share outside its tracked v range is reported; the
    robot's hand-centre model is scored on the other hand but not applied unless asked."""
    params, bab = tracked_with_model["params"], tracked_with_model["frames"]
    out = {}
    for on in (False, True):
        p = tmp_path / f"p_{on}.yaml"
        p.write_text(params.read_text() + f"  centre_on_others: {str(on).lower()}\n")
        frames, metrics = tmp_path / f"free_{on}.parquet", tmp_path / f"free_{on}.json"
        assert main(["track", "--params", str(p), "--input", str(observed["free_motion"]["mcap"]), "--frames",
                     str(frames), "--metrics", str(metrics), "--babbling-frames", str(bab)]) == 0
        out[on] = json.loads(metrics.read_text()), O.read_observed(frames)[0]
    m, df = out[False]
    br = m["babbled_range"]
    babbled, _ = frames_table.read(bab)
    v = df[frames_table.columns("v")].to_numpy(float)
    babbled_v = babbled[frames_table.columns("v")].to_numpy(float)
    lo, hi = np.nanmin(babbled_v, 0), np.nanmax(babbled_v, 0)
    ok = np.isfinite(v).all(1)
    assert br["share_outside"] == pytest.approx(((v[ok] < lo) | (v[ok] > hi)).any(1).mean())
    assert m["centre_model"]["applied"] is False and "robot_model_here" in m["centre_model"]
    plain, _ = O.read_observed(observed["free_motion"]["frames"])  # tracked without the babbling's table
    pd.testing.assert_frame_equal(df, plain)
    m_on, df_on = out[True]
    assert m_on["centre_model"]["applied"] is True and not np.allclose(df_on["v.x_L"], plain["v.x_L"], equal_nan=True)
    assert m_on["overall"]["mesh_centroid"]["median_px"] == pytest.approx(m["centre_model"]["robot_model_here"]["median_px"])
