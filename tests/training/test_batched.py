import logging

import numpy as np
import yaml
import pytest
import torch

from pipeline import layout
from pipeline.cli import main
from pipeline.dataset.prepare import augment
from pipeline.metrics import score_all
from pipeline.models import build_model, load_checkpoint
from pipeline.models.inference import NumpyModel
from pipeline.params import KLWeight, Train
from pipeline.training.batched import fit_batched, why_not_batchable
from pipeline.training.loop import fit
from tests.conftest import paired_mat, paper_cases, small_params, synthetic_rows, write_mat

MVAE = {"name": "mvae", "activation": "elu", "sample_latent": False, "init": "torch"}
MASKS = {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()}
# every per-seed draw and schedule fit has: input noise by case on the lr's decay, dropout,
# weight decay, a KL weight that changes, the cosine
CFG = Train(epochs=3, batch_size=64, lr=2e-3, nll_beta=0.5, weight_decay=0.01, input_noise=0.2,
            input_noise_schedule="lr", input_noise_cases={"complete": 0.0}, input_dropout=0.1,
            kl=KLWeight(schedule="linear", start=0.0, end=0.5, epochs=2))


def _table(n, seed=0):
    inputs, targets, cases = augment(synthetic_rows(n, seed=seed), MASKS)
    return inputs, targets, cases


def _max_diff(a, b):
    return max((p - q).abs().max().item() for p, q in zip(a.parameters(), b.parameters()))


def test_each_seed_of_a_batch_trains_as_it_would_alone():
    # two tables of different lengths (two folds): 7 and 5 steps an epoch of 64 rows
    big, small = _table(120), _table(90, seed=1)
    tables = [big, small, big]
    seeds = [3, 3, 8]
    batched = [build_model(MVAE, seed=s) for s in seeds]
    logs = fit_batched(batched, [t[0] for t in tables], [t[1] for t in tables], CFG, seeds,
                       cases=[t[2] for t in tables])
    test = synthetic_rows(40, seed=5)
    for model, seed, (inputs, targets, cases), log in zip(batched, seeds, tables, logs):
        alone = build_model(MVAE, seed=seed)
        want = fit(alone, inputs, targets, CFG, seed, cases=cases)
        assert _max_diff(alone, model) < 1e-5
        assert not model.training
        assert log["loss"] == pytest.approx(want["loss"], rel=1e-5)
        assert log["lr"] == pytest.approx(want["lr"]) and log["kl_weight"] == want["kl_weight"]
        assert set(log) == set(want)
        ours = score_all(NumpyModel(model).mean, test, MASKS)
        theirs = score_all(NumpyModel(alone).mean, test, MASKS)
        assert ours == pytest.approx(theirs, rel=1e-4, abs=1e-6)


def test_seeds_in_a_batch_differ_and_the_training_moves_them():
    inputs, targets, cases = _table(60)
    models = [build_model(MVAE, seed=s) for s in (0, 1)]
    start = build_model(MVAE, seed=0)
    fit_batched(models, inputs, targets, Train(epochs=2, batch_size=32), [0, 1], cases=cases)
    assert _max_diff(models[0], models[1]) > 1e-2
    assert _max_diff(models[0], start) > 1e-3


def test_a_model_that_draws_in_its_forward_pass_is_not_batchable():
    inputs, targets, _ = _table(20)
    rng = torch.get_rng_state()
    assert why_not_batchable(build_model(MVAE, seed=0), inputs, targets, CFG) is None
    sampled = build_model(dict(MVAE, sample_latent=True), seed=0)
    why = why_not_batchable(sampled, inputs, targets, CFG)
    assert why is not None and "random" in why
    assert torch.equal(torch.get_rng_state(), rng)  # the probe leaves the global generator as it was
    with pytest.raises(ValueError, match="cannot train batched"):
        fit_batched([sampled], inputs, targets, CFG, [0])


def _study(tmp_path, **train):
    rows = synthetic_rows(200)
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)),
                          write_mat(tmp_path / "test.mat", synthetic_rows(120, seed=1), "final_database_test"),
                          epochs=2, **train)
    d = tmp_path / "data"
    assert main(["prepare", "--params", str(params), "--out-dir", str(d)]) == 0
    return params, d / "splits" / "test"


def test_the_stage_writes_one_loadable_checkpoint_per_batched_seed(tmp_path, caplog):
    params, split = _study(tmp_path, seeds=[0, 1, 2], jobs=1)
    out = tmp_path / "models"
    with caplog.at_level(logging.INFO):
        assert main(["train", "--params", str(params), "--train", str(split / "train.parquet"), "--validation",
                     str(split / "test.parquet"), "--out-dir", str(out), "--seed", "0", "--seed", "2",
                     "--live-dir", str(tmp_path / "live")]) == 0
    assert "2 training(s) in 1 batched group(s) of 2" in caplog.text
    assert sorted(p.name for p in out.glob("*.pt")) == ["seed_0.pt", "seed_2.pt"]
    weights = []
    for seed in (0, 2):
        model, payload = load_checkpoint(out / f"seed_{seed}.pt")
        assert payload["seed"] == seed and payload["train_batch"]["size"] == 2
        assert set(payload["heldout"]) == set(score_all(NumpyModel(model).mean, synthetic_rows(5), MASKS))
        weights.append(model.state_dict()["encoders.0.weight"])
        loss = (tmp_path / "live" / f"seed_{seed}" / "plots" / "metrics" / "train" / "loss.tsv").read_text()
        assert len(loss.strip().splitlines()) == 1 + 2
    assert not torch.equal(*weights)


def test_the_stage_trains_an_unbatchable_model_one_seed_per_task(tmp_path, caplog):
    params, split = _study(tmp_path, seeds=[0, 1], jobs=1)
    text = params.read_text().replace("sample_latent: false", "sample_latent: true")
    assert text != params.read_text()
    params.write_text(text)
    out = tmp_path / "models"
    with caplog.at_level(logging.INFO):
        assert main(["train", "--params", str(params), "--train", str(split / "train.parquet"), "--validation",
                     str(split / "test.parquet"), "--out-dir", str(out), "--live-dir", str(tmp_path / "live")]) == 0
    assert "one training per task: model mvae cannot train batched" in caplog.text
    for seed in (0, 1):
        _, payload = load_checkpoint(out / f"seed_{seed}.pt")
        assert "train_batch" not in payload and payload["seed"] == seed


def test_batch_seeds_false_keeps_one_training_per_task(tmp_path, caplog):
    params, split = _study(tmp_path, seeds=[0, 1], jobs=1, batch_seeds=False)
    with caplog.at_level(logging.INFO):
        assert main(["train", "--params", str(params), "--train", str(split / "train.parquet"), "--validation",
                     str(split / "test.parquet"), "--out-dir", str(tmp_path / "m"), "--live-dir",
                     str(tmp_path / "live")]) == 0
    assert "train.batch_seeds is false" in caplog.text
    _, payload = load_checkpoint(tmp_path / "m" / "seed_1.pt")
    assert "train_batch" not in payload


@pytest.mark.parametrize("model_params", [{"name": "vae", "sample_latent": False}, {"name": "ffnets"},
                                          {"name": "poe"}], ids=lambda m: m["name"])
def test_the_comparisons_batchable_models_train_as_alone(model_params):
    inputs, targets, cases = _table(40)
    cfg = Train(epochs=2, batch_size=32, input_noise=0.05, input_dropout=0.3, weight_decay=0.01)
    batched = [build_model(model_params, seed=s) for s in (0, 1)]
    fit_batched(batched, inputs, targets, cfg, [0, 1], cases=cases)
    for seed, model in zip((0, 1), batched):
        alone = build_model(model_params, seed=seed)
        fit(alone, inputs, targets, cfg, seed, cases=cases)
        assert _max_diff(alone, model) < 1e-5


def test_a_diverging_member_is_named_by_its_seed():
    from pipeline.errors import DivergedError

    inputs, targets, cases = _table(40)
    models = [build_model(MVAE, seed=s) for s in (4, 7)]
    with pytest.raises(DivergedError, match=r"seed [47]\)") as info:
        fit_batched(models, inputs, targets, Train(epochs=20, batch_size=32, lr=1e6), [4, 7], cases=cases)
    assert info.value.key == "train.lr"


def test_the_stage_batched_or_not_writes_the_same_weights_on_folds(tmp_path):
    rows = synthetic_rows(160)
    mat = write_mat(tmp_path / "train.mat", paired_mat(rows[np.random.default_rng(0).permutation(160)]))
    params = small_params(tmp_path, mat, folds=2, seeds=[0, 1], epochs=2)  # seeds_per_fold 1: seed 0 on each fold
    assert main(["prepare", "--params", str(params), "--out-dir", str(tmp_path / "data")]) == 0
    weights = {}
    for batch in (True, False):
        p = tmp_path / f"batch_{batch}.yaml"
        d = yaml.safe_load(params.read_text())
        d["train"]["batch_seeds"] = batch
        p.write_text(yaml.safe_dump(d))
        assert main(["train", "--params", str(p), "--splits", str(tmp_path / "data" / "splits"), "--out-dir",
                     str(tmp_path / f"m_{batch}"), "--live-dir", str(tmp_path / f"live_{batch}")]) == 0
        found = sorted((tmp_path / f"m_{batch}").rglob("*.pt"))
        assert ("train_batch" in load_checkpoint(found[0])[1]) == batch
        weights[batch] = {str(f.relative_to(f.parents[1])): load_checkpoint(f)[0].state_dict() for f in found}
    assert sorted(weights[True]) == ["fold_0/seed_0.pt", "fold_1/seed_0.pt"]  # two folds in one group
    assert weights[True].keys() == weights[False].keys()
    for name, state in weights[True].items():
        for k, v in state.items():
            assert torch.allclose(v, weights[False][name][k], atol=1e-5), (name, k)
