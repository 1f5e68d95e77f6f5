"""The study's validation folds and its prediction of self, on fixtures whose errors are known."""

import argparse
import json

import numpy as np
import pytest
import torch

from pipeline import layout
from pipeline.dataset import tables
from pipeline.evaluation import evaluate, self_prediction
from pipeline.metrics import SCORES
from pipeline.models import build_model, save_checkpoint
from pipeline import params as P
from tests.conftest import STUDY_PARAMS, synthetic_rows


def _zero_model():
    """A real MVAE whose every weight is 0: it predicts 0 for every column, whatever it sees."""
    model = build_model({"name": "mvae", "activation": "elu"}, seed=0)
    with torch.no_grad():
        for p in model.parameters():
            p.zero_()
    return model


def test_each_fold_is_scored_on_its_own_rows_and_the_folds_are_summarised(tmp_path):
    # fold k holds rows whose every value is c_k: a model that says 0 errs by c_k^2 / 4 * 100
    values = {"fold_0": 0.2, "fold_1": 0.4, "fold_2": 0.6}
    for name, c in values.items():
        split = tmp_path / "splits" / name
        tables.write_complete(split / "test.parquet", np.full((12, layout.DIM), c), np.arange(12), fragments=True)
        for seed in (0, 1):
            save_checkpoint(tmp_path / "models" / name / f"seed_{seed}.pt", _zero_model(), {"seed": seed})
    args = argparse.Namespace(params=str(STUDY_PARAMS), splits=str(tmp_path / "splits"), models=str(tmp_path / "models"),
                              metrics=str(tmp_path / "m.json"), table=str(tmp_path / "t.md"),
                              headline=str(tmp_path / "h.json"), normalisation=None, test=None)
    assert evaluate.run(args) == 0
    result = json.loads((tmp_path / "m.json").read_text())
    val = result["validation"]
    expected = {name: c * c / 4 * 100 for name, c in values.items()}
    for fold in val["folds"]:
        for s in SCORES:
            assert fold["summary"][s.name]["median"] == pytest.approx(expected[fold["fold"]], rel=1e-5)
    mean = np.mean(list(expected.values()))
    assert val["mean"]["imitation"] == pytest.approx(mean, rel=1e-5)
    assert val["spread"]["imitation"] == pytest.approx(np.std(list(expected.values())), rel=1e-5)
    assert val["worst_fold"]["imitation"] == pytest.approx(expected["fold_2"], rel=1e-5)
    # the margins: ours / paper per cell; the worst is the cell with the smallest paper value
    ratios = {s.name: mean / s.paper for s in SCORES}
    worst = max(ratios, key=ratios.get)
    assert val["margins"]["worst"]["cell"] == worst
    assert val["margins"]["worst"]["ratio"] == pytest.approx(ratios[worst], rel=1e-5)
    assert val["margins"]["at_or_below_paper"] == sum(r <= 1 for r in ratios.values())
    # pooled over the six trainings
    assert result["scores"]["validation"]["summary"]["imitation"]["n"] == 6
    assert json.loads((tmp_path / "h.json").read_text())["margins"]["worst_cell"] == worst


def test_prediction_of_self_beside_hand_computed_hold_and_constant_velocity():
    # v moves on a straight line at 0.01 per step (x_L, y_L, x_R, y_R all alike), from -0.5
    n = 40
    rows = synthetic_rows(n)
    line = -0.5 + 0.01 * np.arange(n + 1)
    v_t, v_prev = layout.BLOCKS["v_t"].slice, layout.BLOCKS["v_prev"].slice
    rows[:, v_t] = line[1:, None]
    rows[:, v_prev] = line[:-1, None]
    # two runs of row numbers (a fragment boundary between them): no step crosses it
    row_numbers = np.concatenate([np.arange(20), 100 + np.arange(20)])
    prm = P.load(STUDY_PARAMS)
    out = self_prediction.of_model(prm, _zero_model(), rows, row_numbers)
    b = out["baselines"]["one_step"]
    # hold: off by one step (0.01) in every v dim: MSE% = 0.01^2 / 4 * 100
    assert b["hold"]["mse_percent"] == pytest.approx(0.01 ** 2 / 4 * 100, rel=1e-4)
    assert b["constant_velocity"]["mse_percent"] == pytest.approx(0.0, abs=1e-9)
    # one step has a next row in 19 + 19 starts (not the last row of each run)
    assert out["one_step"]["rows"] == 38
    # the zero model predicts v = 0: its error is the mean of v^2 at the predicted rows
    nxt = np.concatenate([np.arange(1, 20), np.arange(21, 40)])
    assert out["one_step"]["mse_percent"] == pytest.approx(np.mean(line[1:][nxt] ** 2) / 4 * 100, rel=1e-4)
    # ten steps ahead: hold is ten steps off, constant velocity still exact
    ten = out["multi_step"]["10"]
    assert ten["rows"] == 20
    assert ten["baselines"]["hold"] == pytest.approx(0.1 ** 2 / 4 * 100, rel=1e-3)
    assert ten["baselines"]["constant_velocity"] == pytest.approx(0.0, abs=1e-9)
    assert out["multi_step"]["50"]["rows"] == 0
