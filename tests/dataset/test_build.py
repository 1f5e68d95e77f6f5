"""The dataset stage on synthetic frames: pairing, normalisation, split (train, validation, test),
augmentation, bad input."""

import argparse
import json

import numpy as np
import pytest
import yaml

from pipeline import layout
from pipeline.dataset import build, frames as frames_table, tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.errors import DataError, ParamError
from tests.conftest import ROOT


def synthetic_frames(n=400, lost=(), gap_after=None, seed=0):
    """A frames table in physical units; `lost` sample positions have no left-eye hand;
    after row `gap_after` the sample numbers jump by 10 (a hole in the recording)."""
    rng = np.random.default_rng(seed)
    sample = np.arange(n)
    if gap_after is not None:
        sample[gap_after + 1:] += 10
    t = sample / 4.0
    q = np.stack([-35 + 10 * np.sin(0.05 * sample + i) for i in range(4)], 1)
    v = np.stack([160 + 80 * np.sin(0.05 * sample + i) for i in range(4)], 1)
    lost_lr = np.zeros((n, 2), bool)
    lost_lr[list(lost), 0] = True
    v[lost_lr[:, 0], :2] = np.nan
    touch = (rng.random(n) < 0.2).astype(int)
    sound = np.where(rng.random(n) < 0.15, rng.choice([60, 64, 72, 76], n), -1)
    values = {"sample": sample, "time": t, "cycle": sample // 6, "phase": (sample % 6) / 6, "q": q, "v": v,
              "v_true": np.nan_to_num(v), "v_features": v, "lost": lost_lr, "edge": np.zeros((n, 2), bool),
              "in_view": np.ones((n, 2), bool), "hand_pixels": np.full((n, 2), 2000), "p": touch,
              "touch_mean": touch * 0.05, "s": sound, "u": rng.uniform(-20, 20, (n, 4))}
    return frames_table.to_frame(values)


def write_frames(tmp_path, df, name="frames.parquet"):
    path = tmp_path / name
    frames_table.write(path, tmp_path / "meta", df, frames_table.info(len(df), 4.0, keyboard_notes=[60, 64, 72, 76]))
    return path


def params_file(tmp_path, **dataset):
    d = yaml.safe_load((ROOT / "params.yaml").read_text())
    d["dataset"] = {**(d.get("dataset") or {}), **dataset}
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


def run_stage(tmp_path, frames_path, **dataset):
    args = argparse.Namespace(params=str(params_file(tmp_path, **dataset)), frames=str(frames_path),
                              out_dir=str(tmp_path / "out"))
    return build.run(args)


def test_pairs_skip_gaps_and_lost_frames():
    df = synthetic_frames(50, lost=(10,), gap_after=30)
    bad = df[frames_table.columns("lost")].to_numpy(bool).any(1)
    k, why = build.pair_index(df["sample"].to_numpy(), df["time"].to_numpy(), bad, 4.0)
    assert 10 not in k and 11 not in k  # (9, 10) and (10, 11) hold the lost frame
    assert 31 not in k  # rows 30 and 31 are 11 samples apart
    assert why == {"candidates": 49, "kept": 46, "dropped_gap": 1, "dropped_lost": 2}


def test_pair_rows_hold_t_and_t_minus_1():
    df = synthetic_frames(20)
    sig = build.signals(df, 76)
    k = np.array([5, 6])
    y = build.pairs(sig, k)
    assert np.allclose(y[0, layout.BLOCKS["q_t"].slice], df[frames_table.columns("q")].to_numpy()[5])
    assert np.allclose(y[0, layout.BLOCKS["q_prev"].slice], df[frames_table.columns("q")].to_numpy()[4])
    assert np.allclose(y[1, layout.BLOCKS["u_prev"].slice], df[frames_table.columns("u")].to_numpy()[5])
    assert set(np.unique(y[:, layout.BLOCKS["p_t"].slice])) <= {-1.0, 1.0}
    s = y[:, layout.BLOCKS["s_t"].slice]
    assert ((s == -1) | np.isin(np.round(s * 76), [60, 64, 72, 76])).all()


def test_normalisation_round_trip(tmp_path):
    df = synthetic_frames(200)
    y = build.pairs(build.signals(df, 76), np.arange(1, 200))
    norm = Normalisation.fit(y)
    yn = norm.normalise(y)
    assert yn.min() >= -1 - 1e-6 and yn.max() <= 1 + 1e-6
    path = tmp_path / "n.json"
    norm.save(path)
    back = Normalisation.load(path).denormalise(yn)
    assert np.allclose(back, y, atol=1e-4)
    # t and t-1 share min and max
    assert np.array_equal(norm.lo[layout.BLOCKS["v_t"].slice], norm.lo[layout.BLOCKS["v_prev"].slice])


@pytest.mark.parametrize("blocks", [1, 3, 5])
def test_no_test_sample_borders_a_training_one(blocks):
    s = np.r_[np.arange(1, 300), np.arange(320, 500)]  # a hole in the middle
    train, test = build.split(s, 0.2, blocks, gap=4)
    ts, tr = s[test], s[train]
    assert not set(ts) & set(tr)
    d = np.abs(tr[:, None] - ts[None, :]).min(1)
    assert d.min() > 4  # no shared raw sample, no neighbour
    assert abs(len(test) / len(s) - 0.2) < 0.02
    assert len(build.runs(ts)) >= blocks


def _min_distance(a, b) -> int:
    return int(np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :]).min())


@pytest.mark.parametrize("position", ["start", "middle", "end"])
@pytest.mark.parametrize("blocks", [1, 3, 5])
def test_validation_is_whole_segments_of_training_time_apart_from_train_and_test(blocks, position):
    s = np.r_[np.arange(1, 300), np.arange(320, 700)]  # a hole in the first block's training part
    train0, test = build.split(s, 0.2, blocks, gap=4)
    train, val = build.carve_validation(s, train0, 0.1, blocks, gap=4, position=position)
    tr, va, ts = s[train], s[val], s[test]
    assert set(val) <= set(train0) and set(train) <= set(train0)  # carved from the training part
    assert _min_distance(tr, va) > 4 and _min_distance(va, ts) > 4 and _min_distance(tr, ts) > 4
    assert abs(len(val) / len(s) - 0.1) < 0.02
    # one segment of time per block, where asked in the block's training part
    segments = build.runs(va)
    edges = np.linspace(s.min(), s.max() + 1, blocks + 1)
    assert len(segments) == blocks or (blocks == 1 and position == "middle" and len(segments) == 2)  # across the hole
    for b, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        inside = va[(va >= lo) & (va < hi)]
        a, z = inside.min(), inside.max()
        before, after = tr[(tr >= lo) & (tr < a)], tr[(tr > z) & (tr < hi)]
        assert {"start": not len(before) and len(after), "end": len(before) and not len(after),
                "middle": len(before) and len(after)}[position], (b, a, z)
        assert ((ts > z) & (ts < hi)).any()  # the block's test part follows
    # the same input, the same split (no random draw)
    again = build.carve_validation(s, train0, 0.1, blocks, gap=4, position=position)
    assert np.array_equal(again[0], train) and np.array_equal(again[1], val)


def test_stage_writes_train_test_and_normalisation(tmp_path):
    path = write_frames(tmp_path, synthetic_frames(400, lost=(50, 51, 200)))
    assert run_stage(tmp_path, path) == 0
    out = tmp_path / "out"
    inputs, targets, cases, meta = tables.read_augmented(out / "train.parquet")
    rows, row_numbers, tmeta = tables.read_complete(out / "test.parquet")
    assert tmeta["sequential"] and np.all(np.diff(row_numbers) > 0)
    names = ["complete", "previous_only", "imitation", "vision_only"]
    assert sorted(set(cases)) == sorted(names)
    n_train = len(inputs) // 4
    assert meta["samples"] == n_train
    norm = json.loads((out / "normalisation.json").read_text())
    ds = norm["metadata"]["dataset"]
    assert norm["metadata"]["highest_note"] == 76
    assert ds["pairs"]["dropped_lost"] == 5 and ds["train_pairs"] == n_train and ds["test_pairs"] == len(rows)
    assert ds["train_pairs"] + ds["validation_pairs"] + ds["test_pairs"] + ds["dropped_for_split_gaps"] == ds["pairs"]["kept"]
    # the augmented targets are the complete rows; the case masks put -2 where absent
    m = cases == "vision_only"
    assert np.all(inputs[m][:, layout.columns_of(["q"])] == layout.MISSING)
    assert np.array_equal(inputs[cases == "complete"], targets[cases == "complete"])
    # test sample numbers are never next to a training one: rebuild the training samples
    train_runs = ds["train_runs"]
    train_samples = np.concatenate([np.arange(a, b + 1) for a, b in train_runs])
    assert np.abs(train_samples[:, None] - row_numbers[None, :]).min() > 4
    # the validation split: complete, in time order, apart from both
    vrows, vnumbers, vmeta = tables.read_complete(out / "validation.parquet")
    assert vmeta["sequential"] and vmeta["split"] == "validation" and np.all(np.diff(vnumbers) > 0)
    assert len(vrows) == ds["validation_pairs"] and [list(r) for r in build.runs(vnumbers)] == ds["validation_runs"]
    assert _min_distance(train_samples, vnumbers) > 4 and _min_distance(vnumbers, row_numbers) > 4
    assert abs(len(vrows) / ds["pairs"]["kept"] - 0.1) < 0.02


def test_the_stage_writes_the_same_bytes_twice(tmp_path):
    path = write_frames(tmp_path, synthetic_frames(400, lost=(50, 200)))
    outs = []
    for name in ("a", "b"):
        args = argparse.Namespace(params=str(params_file(tmp_path)), frames=str(path), out_dir=str(tmp_path / name))
        assert build.run(args) == 0
        outs.append({f: (tmp_path / name / f).read_bytes()
                     for f in ("train.parquet", "validation.parquet", "test.parquet", "normalisation.json")})
    assert outs[0] == outs[1]


def test_only_train_cases_augment(tmp_path):
    d = yaml.safe_load((ROOT / "params.yaml").read_text())
    d["cases"]["imitation"]["train"] = False
    d["dataset"] = d.get("dataset") or {}
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(d))
    path = write_frames(tmp_path, synthetic_frames(200))
    args = argparse.Namespace(params=str(tmp_path / "params.yaml"), frames=str(path), out_dir=str(tmp_path / "out"))
    assert build.run(args) == 0
    _, _, cases, _ = tables.read_augmented(tmp_path / "out" / "train.parquet")
    assert "imitation" not in set(cases) and len(set(cases)) == 3


@pytest.mark.parametrize("key,value,match", [
    ("test_fraction", 1.0, "dataset.test_fraction"),
    ("test_fraction", 0.0, "dataset.test_fraction"),
    ("validation_fraction", 0.0, "dataset.validation_fraction"),
    ("validation_fraction", 0.8, r"dataset.validation_fraction.*1 - test_fraction"),
    ("validation_position", "after", r"dataset.validation_position.*start, middle, end"),
    ("blocks", 0, "dataset.blocks"),
    ("gap", 0, "dataset.gap"),
    ("splits", 3, "dataset.splits"),
    ("cases", ["complete", "mirror"], r"dataset.cases\[1\].*mirror"),
])
def test_bad_params_name_the_key(tmp_path, key, value, match):
    path = write_frames(tmp_path, synthetic_frames(50))
    with pytest.raises(ParamError, match=match):
        run_stage(tmp_path, path, **{key: value})
    assert not (tmp_path / "out").exists()


def test_missing_column_is_a_data_error_and_writes_nothing(tmp_path):
    import pyarrow.parquet as pq

    path = write_frames(tmp_path, synthetic_frames(50))
    pq.write_table(pq.read_table(path).drop(["q.elbow"]), path)
    with pytest.raises(DataError, match="q.elbow") as e:
        run_stage(tmp_path, path)
    assert e.value.column == "q.elbow"
    assert not (tmp_path / "out").exists()


def test_note_above_highest_note_names_the_row(tmp_path):
    df = synthetic_frames(50)
    df.loc[7, "s.sound"] = 80
    with pytest.raises(DataError, match="highest_note") as e:
        run_stage(tmp_path, write_frames(tmp_path, df))
    assert e.value.row == 7 and e.value.column == "s.sound"


def test_cli_prints_the_error_without_a_traceback(tmp_path, capsys):
    from pipeline.cli import main

    path = write_frames(tmp_path, synthetic_frames(50))
    params = params_file(tmp_path, test_fraction=1.5)
    assert main(["dataset", "--params", str(params), "--frames", str(path), "--out-dir", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "dataset.test_fraction" in err and "Traceback" not in err


def test_every_table_carries_a_features_schema(tmp_path):
    """A table's metadata holds its features (LeRobot's info.json style): axes grouped by feature,
    dtype, unit and columns, derived from the columns the table has."""
    import pandas as pd

    from pipeline.dataset import tables

    df = pd.DataFrame({"target": ["a"], "step": [1], "v.x_L": [1.0], "v.y_L": [2.0], "q.elbow": [3.0]})
    tables.write_table(tmp_path / "t.parquet", df, {"kind": "test"}, {"v": "px"})
    _, meta = tables.read_table(tmp_path / "t.parquet", ["target"], "test")
    feats = meta["features"]
    assert list(feats) == ["target", "step", "v", "q"]
    assert feats["v"] == {"dtype": "float64", "shape": [2], "names": ["x_L", "y_L"], "unit": "px",
                          "columns": ["v.x_L", "v.y_L"]}
    assert feats["target"]["names"] is None and feats["q"]["unit"] == ""
    # a table that brings its own schema (frames, observed) keeps it
    tables.write_table(tmp_path / "u.parquet", df, {"kind": "test", "features": {"own": 1}})
    assert tables.read_table(tmp_path / "u.parquet", ["target"], "test")[1]["features"] == {"own": 1}
