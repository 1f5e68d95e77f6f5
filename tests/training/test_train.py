import json

import pytest

import numpy as np
import torch

from pipeline import layout
from pipeline.cli import main
from pipeline.dataset.prepare import augment
from pipeline.models import build_model, load_checkpoint
from pipeline.models.losses import mvae_loss
from pipeline.params import Train
from pipeline.training.loop import fit
from tests.conftest import paired_mat, paper_cases, small_params, synthetic_rows, write_mat


def _data(n=120):
    rows = synthetic_rows(n)
    masks = {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()}
    inputs, targets, _ = augment(rows, masks)
    return inputs, targets


def _loss(model, x, y):
    model.eval()
    with torch.no_grad():
        return mvae_loss(model(torch.as_tensor(x)), torch.as_tensor(y), 0.0, 1.0)[0].item()


def test_training_lowers_the_loss_on_a_small_slice():
    x, y = _data()
    model = build_model({"name": "mvae", "activation": "elu", "sample_latent": False})
    before = _loss(model, x, y)
    fit(model, x, y, Train(epochs=30, batch_size=64, lr=2e-3), seed=0)
    assert _loss(model, x, y) < before - 0.5


def test_training_is_deterministic_for_a_seed():
    x, y = _data(60)
    outs = []
    for seed in (1, 1, 2):
        model = build_model({"name": "mvae", "activation": "elu"}, seed=seed)
        fit(model, x, y, Train(epochs=3, batch_size=32), seed=seed)
        outs.append(model(torch.as_tensor(x[:5])).mean.detach())
    assert torch.equal(outs[0], outs[1]) and not torch.equal(outs[0], outs[2])


def test_the_study_stages_end_to_end_on_a_test_file(tmp_path):
    rows = synthetic_rows(200)
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)),
                          write_mat(tmp_path / "test.mat", synthetic_rows(150, seed=1), "final_database_test"),
                          seeds=[0, 1], epochs=4)
    d, m = tmp_path / "data", tmp_path / "models"
    assert main(["prepare", "--params", str(params), "--out-dir", str(d)]) == 0
    assert main(["train", "--params", str(params), "--splits", str(d / "splits"), "--out-dir", str(m),
                 "--live-dir", str(tmp_path / "live")]) == 0
    # with a test file: every seed trains on the whole training file
    assert sorted(p.name for p in (m / "test").glob("*.pt")) == ["seed_0.pt", "seed_1.pt"]
    _, payload = load_checkpoint(m / "test" / "seed_1.pt")
    assert payload["seed"] == 1 and payload["train_cases"] == list(paper_cases())
    # dvclive: a loss per epoch, held-out scores every eval_every (2) epochs and at the end
    live = tmp_path / "live" / "test" / "seed_0"
    loss = (live / "plots" / "metrics" / "train" / "loss.tsv").read_text().strip().splitlines()
    assert len(loss) == 1 + 4
    assert [row.split("\t")[0] for row in loss[1:]] == ["0", "1", "2", "3"]  # the step is the epoch
    assert json.loads((live / "metrics.json").read_text())["train"]["loss"] == float(loss[-1].split("\t")[1])
    inverse = (live / "plots" / "metrics" / "heldout" / "inverse_model.tsv").read_text().strip().splitlines()
    assert len(inverse) == 1 + 2
    assert "seed: 0" in (live / "params.yaml").read_text()

    metrics, table, head = tmp_path / "metrics.json", tmp_path / "table.md", tmp_path / "head.json"
    assert main(["evaluate", "--params", str(params), "--splits", str(d / "splits"), "--models", str(m),
                 "--metrics", str(metrics), "--table", str(table), "--headline", str(head),
                 "--rows", "window"]) == 0  # as the study's evaluate stage: the window is the scored set
    result = json.loads(metrics.read_text())
    assert result["seeds"] == [0, 1] and result["scored"] == "rows_100_149"
    # a sequential test file: all rows and the authors' window (rows 100-1099, cut to 100-149)
    assert set(result["scores"]) == {"all", "rows_100_149"}
    assert result["scores"]["rows_100_149"]["rows"] == 50
    s = result["scores"]["all"]["summary"]["inverse_model"]
    assert s["n"] == 2 and s["q1"] <= s["median"] <= s["q3"]
    # the prediction of self runs on a sequential test file, references beside
    pred = result["prediction"]
    assert pred["one_step"]["n"] == 2 and set(pred["baselines"]["one_step"]) == {"hold", "constant_velocity"}
    text = table.read_text()
    assert "| q |" in text and "forward model" in text and "paper" in text and "Prediction of self" in text
    h = json.loads(head.read_text())
    assert h["protocol"] == "test file, rows_100_149" and len(h["cells"]) == 13
    assert h["cells"]["inverse_model"] == pytest.approx(result["scores"]["rows_100_149"]["summary"]["inverse_model"]["median"], abs=1e-4)


def test_the_study_stages_end_to_end_on_validation_folds(tmp_path, capsys):
    rows = synthetic_rows(200)
    shuffled = rows[np.random.default_rng(0).permutation(200)]
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(shuffled)), folds=3,
                          seeds=[0, 1], epochs=2)
    d, m = tmp_path / "data", tmp_path / "models"
    assert main(["prepare", "--params", str(params), "--out-dir", str(d)]) == 0
    assert main(["train", "--params", str(params), "--splits", str(d / "splits"), "--out-dir", str(m),
                 "--live-dir", str(tmp_path / "live")]) == 0
    # seeds_per_fold 1: the first seed on every fold
    assert sorted(str(p.relative_to(m)) for p in m.rglob("*.pt")) == [f"fold_{k}/seed_0.pt" for k in range(3)]
    metrics = tmp_path / "metrics.json"
    assert main(["evaluate", "--params", str(params), "--splits", str(d / "splits"), "--models", str(m),
                 "--metrics", str(metrics), "--table", str(tmp_path / "t.md"), "--headline", str(tmp_path / "h.json")]) == 0
    result = json.loads(metrics.read_text())
    val = result["validation"]
    assert [f["fold"] for f in val["folds"]] == ["fold_0", "fold_1", "fold_2"]
    cell = "inverse_model"
    per_fold = [f["summary"][cell]["median"] for f in val["folds"]]
    assert val["mean"][cell] == pytest.approx(np.mean(per_fold))
    assert result["scores"]["validation"]["summary"][cell]["n"] == 3
    assert "prediction" in result and "Validation: 3 folds by fragments" in (tmp_path / "t.md").read_text()
    assert json.loads((tmp_path / "h.json").read_text())["protocol"] == "3 folds by fragments"
    # a fold without the checkpoint of a seed its params name, or with one of a seed they do not:
    # an error naming the folder, the seed and train.seeds, no traceback, no metrics written
    import shutil
    capsys.readouterr()
    shutil.move(m / "fold_1" / "seed_0.pt", tmp_path / "kept.pt")
    shutil.copy(m / "fold_0" / "seed_0.pt", m / "fold_1" / "seed_7.pt")
    again = ["evaluate", "--params", str(params), "--splits", str(d / "splits"), "--models", str(m),
             "--metrics", str(tmp_path / "m2.json"), "--table", str(tmp_path / "t2.md")]
    assert main(again) == 2
    err = capsys.readouterr().err
    assert "fold_1" in err and "seed(s) [0]" in err and "train.seeds" in err and "Traceback" not in err
    shutil.move(tmp_path / "kept.pt", m / "fold_1" / "seed_0.pt")
    assert main(again) == 2
    err = capsys.readouterr().err
    assert "seed_7.pt" in err and "not of the seeds [0] that train.seeds" in err and not (tmp_path / "m2.json").exists()


def test_evaluate_reports_physical_units(tmp_path):
    from pipeline.dataset.normalisation import Normalisation

    rows = synthetic_rows(120)
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)), epochs=2)
    d = tmp_path / "data"
    assert main(["prepare", "--params", str(params), "--out-dir", str(d)]) == 0
    d = d / "splits" / "fold_0"
    assert main(["train", "--params", str(params), "--train", str(d / "train.parquet"), "--validation",
                 str(d / "test.parquet"), "--out", str(tmp_path / "m.pt"), "--live-dir", str(tmp_path / "live")]) == 0
    lo, hi = np.full(28, -1.0), np.full(28, 1.0)
    lo[:8], hi[:8] = -60.0, 60.0  # joints: half range 60 degrees
    norm_path = tmp_path / "norm.json"
    Normalisation(lo, hi, tuple(__import__("pipeline").layout.UNITS)).save(norm_path)
    metrics = tmp_path / "metrics.json"
    assert main(["evaluate", "--params", str(params), "--test", str(d / "test.parquet"), "--models",
                 str(tmp_path / "m.pt"), "--normalisation", str(norm_path), "--metrics", str(metrics),
                 "--table", str(tmp_path / "t.md")]) == 0
    result = json.loads(metrics.read_text())["scores"]["all"]
    q = result["physical"]["complete.q"]
    assert q["unit"] == "deg"
    # MSE% = rmse_scaled^2 / 4 * 100, and degrees = scaled x 60
    rmse_scaled = np.sqrt(result["summary"]["reconstruction_complete.q"]["median"] * 4 / 100)
    assert q["rmse"] == pytest.approx(60 * rmse_scaled, rel=1e-3)
    assert "In physical units" in (tmp_path / "t.md").read_text()


def test_input_noise_jitters_observed_values_but_never_the_missing_flag():
    x, y = _data(60)
    seen = []

    class Spy(torch.nn.Module):
        def __init__(self, inner):
            super().__init__()
            self.inner = inner

        def forward(self, batch):
            seen.append(batch.detach().clone())
            return self.inner(batch)

        def loss(self, *args):
            return self.inner.loss(*args)

    model = Spy(build_model({"name": "mvae", "activation": "elu"}, seed=0))
    fit(model, x, y, Train(epochs=1, batch_size=len(x), input_noise=0.05), seed=0)
    batch = seen[0]
    flags = batch == -2.0
    assert flags.sum() == (x == -2.0).sum()  # the flags are all there, exactly -2
    observed = batch[~flags]
    clean = torch.as_tensor(np.sort(x[x != -2.0]))
    assert not torch.allclose(torch.sort(observed).values, clean)  # the rest moved
    assert (torch.sort(observed).values - clean).abs().max() < 0.5


def test_the_simulated_train_stage_scores_its_curves_on_validation_and_never_reads_test(tmp_path):
    """dvc.yaml's train stage names the validation split, never the test split, and the
    command has no option for it; run on the dataset stage's output with test.parquet gone, it
    trains, and its held-out scores are those of the validation rows."""
    import argparse

    import yaml

    from pipeline.dataset import tables
    from pipeline.metrics import score_all
    from pipeline.models.inference import NumpyModel
    from pipeline.training import train
    from tests.conftest import ROOT
    from tests.dataset.test_build import params_file, synthetic_frames, write_frames

    stage = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["train"]
    named = [stage["cmd"], *map(str, stage["deps"])]
    assert not [x for x in named if "test.parquet" in x], named
    assert "--validation data/processed/validation.parquet" in stage["cmd"]
    parser = argparse.ArgumentParser()
    train.add_arguments(parser)
    assert parser.parse_args([]).validation == "data/processed/validation.parquet"
    with pytest.raises(SystemExit):
        parser.parse_args(["--test", "data/processed/test.parquet"])

    frames = write_frames(tmp_path, synthetic_frames(300))
    params = params_file(tmp_path)
    d = yaml.safe_load(params.read_text())
    d["train"].update({"epochs": 2, "eval_every": 1, "seeds": [0], "jobs": 1})
    params.write_text(yaml.safe_dump(d, sort_keys=False))
    out = tmp_path / "out"
    assert main(["dataset", "--params", str(params), "--frames", str(frames), "--out-dir", str(out)]) == 0
    (out / "test.parquet").unlink()
    assert main(["train", "--params", str(params), "--train", str(out / "train.parquet"), "--validation",
                 str(out / "validation.parquet"), "--out", str(tmp_path / "m.pt"),
                 "--live-dir", str(tmp_path / "live")]) == 0
    model, payload = load_checkpoint(tmp_path / "m.pt")
    rows, _, _ = tables.read_complete(out / "validation.parquet")
    masks = {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()}
    expected = score_all(NumpyModel(model).mean, rows, masks)
    assert payload["heldout"] == pytest.approx(expected, rel=1e-6)
    curve = (tmp_path / "live" / "seed_0" / "plots" / "metrics" / "heldout" / "inverse_model.tsv").read_text()
    assert float(curve.strip().splitlines()[-1].split("\t")[-1]) == pytest.approx(expected["inverse_model"], rel=1e-5)
