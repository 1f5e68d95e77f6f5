"""`python -m pipeline experiments` on a real repository with two experiments beside the baseline."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from pipeline import experiments as E

MAKE = """import json, yaml
p = yaml.safe_load(open("params.yaml"))
json.dump({"closed_loop": {"piano": {"model": p["train"]["epochs"] / 100}},
           "cells": {"reconstruction_complete.q": 0.1}, "prediction_one_step": {"model": 0.05, "hold": 0.2},
           "range": {"closed_loop": {"piano": {"model": {"min": 0.0, "max": 1.0}}}},
           "tracking": {"p95_px_lower_better": 3.0}}, open("metrics/headline.json", "w"))
"""
DVC_YAML = """stages:
  headline:
    cmd: python make.py
    deps: [make.py]
    params: [train, cases]
    metrics:
      - metrics/headline.json:
          cache: false
"""


def sh(cwd, *cmd):
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    assert res.returncode == 0, f"{cmd}: {res.stderr}"
    return res.stdout


@pytest.mark.skipif(shutil.which("dvc") is None and not os.path.exists(os.path.join(os.path.dirname(sys.executable), "dvc")),
                    reason="dvc is not installed")
def test_two_experiments_beside_the_baseline_with_the_changed_params_only(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PATH", os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    repo = tmp_path / "repo"
    (repo / "metrics").mkdir(parents=True)
    (repo / "params.yaml").write_text("train:\n  epochs: 10\n  lr: 0.1\ncases:\n  imitation:\n    train: true\n")
    (repo / "make.py").write_text(MAKE)
    (repo / "dvc.yaml").write_text(DVC_YAML)
    sh(repo, "git", "init", "-q")
    sh(repo, "git", "config", "user.email", "t@example.invalid")
    sh(repo, "git", "config", "user.name", "t")
    sh(repo, "dvc", "init", "-q")
    sh(repo, "dvc", "repro", "-q")
    sh(repo, "git", "add", "-A")
    sh(repo, "git", "commit", "-qm", "baseline")
    sh(repo, "dvc", "exp", "run", "-q", "-n", "no-imitation", "-S", "cases.imitation.train=false")
    sh(repo, "git", "checkout", "-q", "--", ".")  # back to the baseline
    sh(repo, "dvc", "exp", "run", "-q", "-n", "longer", "-S", "train.epochs=20")
    monkeypatch.chdir(repo)
    from pipeline.cli import main

    assert main(["experiments"]) == 0
    out = capsys.readouterr().out
    lines = out.strip().splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    assert header[:2] == ["experiment", "rev"]
    assert "cases.imitation.train" in header and "train.epochs" in header
    assert "train.lr" not in header  # the same in every row
    assert "closed_loop.piano.model" in header and "range.closed_loop.piano.model.min" not in header
    assert "cells.reconstruction_complete.q" in header and "prediction_one_step.model" in header
    assert "prediction_one_step.hold" not in header  # a model-free baseline: the same in every row
    assert len(header) < 40
    body = "\n".join(lines[2:])
    assert "no-imitation" in body and "longer" in body and "| 0.2 |" in body
    assert main(["experiments", "--metrics", "("]) == 2


def test_the_table_keeps_the_params_that_differ():
    shown = [{"rev": "abc1234", "name": "main", "data": {"params": {"params.yaml": {"data": {"a": 1, "b": 2}}},
                                                        "metrics": {E.HEADLINE: {"data": {"closed_loop": {"x": 0.5}}}}},
              "experiments": [{"revs": [{"rev": "def5678", "name": "e1", "data": {
                  "params": {"params.yaml": {"data": {"a": 1, "b": 3}}},
                  "metrics": {E.HEADLINE: {"data": {"closed_loop": {"x": 0.25}}}}}}]}]}]
    header, cells = E.table(E.rows_of(shown), E.HEADLINE, E.DEFAULT_METRICS, False)
    assert header == ["experiment", "rev", "b", "closed_loop.x"]
    assert cells == [["main", "abc1234", "2", "0.5"], ["e1", "def5678", "3", "0.25"]]
