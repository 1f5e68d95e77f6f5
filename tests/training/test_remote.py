"""train.executor: ray on a local Ray with 2 CPUs: the same checkpoints as the local pool."""

import os
from pathlib import Path

import yaml
import pytest
import torch

from pipeline.cli import main
from pipeline.models import load_checkpoint
from pipeline.training.remote import _remote_task
from pipeline.training.train import train_one
from tests.conftest import paired_mat, small_params, synthetic_rows, write_mat

ray = pytest.importorskip("ray", reason="Ray is the optional extra '.[ray]' (requirements-lock.txt pins it)")

# what differs between two runs of the same training: the clock
TIMING = {"train_seconds", "train_batch"}


def _folds(tmp_path, **train):
    rows = synthetic_rows(160)
    params = small_params(tmp_path, write_mat(tmp_path / "train.mat", paired_mat(rows)), folds=2, epochs=2,
                          seeds=[0, 1, 2], **train)
    d = yaml.safe_load(params.read_text())
    d["data"]["validation"]["seeds_per_fold"] = 2
    params.write_text(yaml.safe_dump(d, sort_keys=False))
    assert main(["prepare", "--params", str(params), "--out-dir", str(tmp_path / "data")]) == 0
    return params


def _train(params, tmp_path, name, *extra):
    out = tmp_path / name
    assert main(["train", "--params", str(params), "--splits", str(tmp_path / "data" / "splits"),
                 "--out-dir", str(out / "models"), "--live-dir", str(out / "live"), *extra]) == 0
    return out


def _set(params, **train):
    d = yaml.safe_load(params.read_text())
    d["train"].update(train)
    params.write_text(yaml.safe_dump(d, sort_keys=False))


def _same(a, b):
    m0, p0 = load_checkpoint(a)
    m1, p1 = load_checkpoint(b)
    for (k, x), y in zip(m0.state_dict().items(), m1.state_dict().values()):
        assert torch.equal(x, y), (a, k)
    drop = TIMING | {"state_dict"}
    for payload in (p0, p1):  # where it ran is the one param that differs
        payload["params"]["train"].pop("executor", None)
    assert {k: v for k, v in p0.items() if k not in drop} == {k: v for k, v in p1.items() if k not in drop}


def test_ray_tasks_write_the_local_pools_checkpoints_bit_for_bit(tmp_path):
    # 2 folds x 2 seeds in 2 batched groups, on 2 processes, then on a local Ray of 2 CPUs
    params = _folds(tmp_path, jobs=2)
    local = _train(params, tmp_path, "local")
    _set(params, executor="ray")
    remote = _train(params, tmp_path, "ray")
    assert not ray.is_initialized()  # the run's own local Ray is stopped after it
    names = sorted(str(p.relative_to(local / "models")) for p in (local / "models").rglob("*.pt"))
    assert names == ["fold_0/seed_0.pt", "fold_0/seed_1.pt", "fold_1/seed_0.pt", "fold_1/seed_1.pt"]
    assert sorted(str(p.relative_to(remote / "models")) for p in (remote / "models").rglob("*.pt")) == names
    for name in names:
        _same(local / "models" / name, remote / "models" / name)
        # the dvclive logs come back too, in the same layout, with the same values
        log = f"{name[:-3]}/plots/metrics/train/loss.tsv"
        values = [[line.split("\t")[-1] for line in (run / "live" / log).read_text().splitlines()]
                  for run in (local, remote)]
        assert len(values[0]) == 1 + 2 and values[0] == values[1]


def test_a_task_rebuilt_from_bytes_elsewhere_trains_as_here(tmp_path):
    # what a Ray worker on another machine does with one seed's task (no Ray needed to check it)
    params = _folds(tmp_path)
    split = tmp_path / "data" / "splits" / "fold_1"
    job = (1, str(params), str(split / "train.parquet"), str(split / "test.parquet"),
           str(tmp_path / "here" / "seed_1.pt"), str(tmp_path / "here_live"))
    train_one(*job)
    blobs = {os.path.abspath(p): Path(p).read_bytes() for p in job[1:4]}
    root = os.path.commonpath([os.path.dirname(p) for p in blobs])
    _, files = _remote_task("train_one", job, root, blobs)
    kinds = {(k, kind) for k, kind, _, _ in files}
    assert kinds == {(0, "out"), (0, "live")}
    ckpt = tmp_path / "there.pt"
    ckpt.write_bytes(next(data for _, kind, _, data in files if kind == "out"))
    _same(tmp_path / "here" / "seed_1.pt", ckpt)


def test_a_bad_executor_and_an_unreachable_cluster_are_named(tmp_path, capsys):
    params = _folds(tmp_path)
    _set(params, executor="slurm")
    assert _code(params, tmp_path) == 2
    assert "train.executor" in capsys.readouterr().err
    _set(params, executor="ray", ray={"address": "ray://127.0.0.1:1"})
    assert _code(params, tmp_path) == 2
    err = capsys.readouterr().err
    assert "train.ray.address" in err and "Traceback" not in err
    assert not list((tmp_path / "m").rglob("*.pt"))


def _code(params, tmp_path):
    return main(["train", "--params", str(params), "--splits", str(tmp_path / "data" / "splits"),
                 "--out-dir", str(tmp_path / "m"), "--live-dir", str(tmp_path / "live")])
