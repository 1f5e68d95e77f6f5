import argparse
import json

import numpy as np
import pytest

from pipeline import layout
from pipeline.dataset import tables
from pipeline.dataset.prepare import run as prepare
from pipeline.errors import DataError
from tests.conftest import paired_mat, small_params, write_mat


def _prepare(params, out):
    prepare(argparse.Namespace(params=str(params), out_dir=str(out)))
    inputs, targets, cases, _ = tables.read_augmented(out / "train.parquet")
    test, row_numbers, meta = tables.read_complete(out / "test.parquet")
    return inputs, targets, cases, test, meta, json.loads((out / "prepare.json").read_text())


def test_holdout_keeps_every_copy_of_a_sample_on_one_side(tmp_path, rows):
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)))
    inputs, targets, cases, test, meta, summary = _prepare(params, tmp_path / "out")
    assert summary["train_mat"]["distinct_samples"] == 200
    assert len(test) == 40 and len(targets) == 160 * 4
    train_set = {r.tobytes() for r in targets}
    assert not any(r.tobytes() in train_set for r in test)
    assert meta["sequential"] is False
    assert summary["train_mat"]["cases_in_file"] == {c: 200 for c in ("complete", "previous_only", "imitation", "vision_only")}


def test_training_rows_follow_the_named_masks(tmp_path, rows):
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)))
    inputs, targets, cases, *_ = _prepare(params, tmp_path / "out")
    sel = cases == "imitation"
    present = inputs[sel] != layout.MISSING
    assert present.all(0).tolist() == layout.mask_of(["q_prev", "v_t", "v_prev"]).tolist()
    assert np.array_equal(inputs[sel][:, present[0]], targets[sel][:, present[0]])


def test_a_dropped_case_is_not_in_the_training_set(tmp_path, rows):
    import yaml

    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)))
    d = yaml.safe_load(params.read_text())
    d["cases"]["imitation"]["train"] = False
    params.write_text(yaml.safe_dump(d, sort_keys=False))
    _, targets, cases, *_ = _prepare(params, tmp_path / "out")
    assert set(cases) == {"complete", "previous_only", "vision_only"} and len(targets) == 160 * 3


def test_a_test_file_is_used_whole_and_marked_sequential(tmp_path, rows):
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)),
                          write_mat(tmp_path / "test.mat", rows[:50], "final_database_test"))
    _, targets, _, test, meta, _ = _prepare(params, tmp_path / "out")
    assert len(targets) == 200 * 4 and len(test) == 50 and meta["sequential"] is True


def test_sequential_training_file_is_split_in_one_block_with_a_gap(tmp_path, rows):
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", rows))
    _, targets, _, test, _, _ = _prepare(params, tmp_path / "out")
    assert np.array_equal(test, rows[160:])
    assert np.array_equal(targets[:159], rows[:159])  # row 159 borders the test block: dropped


def test_a_missing_column_in_a_table_is_named(tmp_path, rows):
    import pandas as pd

    path = tmp_path / "t.parquet"
    pd.DataFrame(rows[:, :27], columns=list(layout.CHANNELS[:27])).assign(row=0).to_parquet(path)
    with pytest.raises(DataError, match="missing column 'u_prev.elbow'"):
        tables.read_complete(path)
