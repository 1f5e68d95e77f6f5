"""DVC keeps an experiment's metrics when the metrics file is in git (cache: false, not
ignored), as the main pipeline's metrics/headline.json is: a tiny pipeline in a temporary git
repository, one baseline run and one `dvc exp run -S`, then `dvc exp show --json`."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="needs git")

SCRIPT = """\
import json, pathlib, yaml
p = yaml.safe_load(open("params.yaml"))
pathlib.Path("metrics").mkdir(exist_ok=True)
json.dump({"cells": {"forward_model": p["train"]["lr"] * 10}}, open("metrics/headline.json", "w"))
"""

DVC_YAML = """\
stages:
  train:
    cmd: python train.py
    deps: [train.py]
    params: [train.lr]
    metrics:
      - metrics/headline.json:
          cache: false
"""


def run(cwd, *cmd):
    env = {**os.environ, "DVC_NO_ANALYTICS": "1", "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t",
           "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t",
           "PATH": os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", "")}
    got = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    assert got.returncode == 0, f"{cmd}: {got.stdout}\n{got.stderr}"
    return got.stdout


def metrics_of(row) -> dict:
    data = (row.get("data") or {}).get("metrics", {})
    return {path: v.get("data") for path, v in data.items()}


def test_an_experiment_keeps_its_headline_metrics(tmp_path):
    dvc = (sys.executable, "-m", "dvc")
    (tmp_path / "train.py").write_text(SCRIPT)
    (tmp_path / "params.yaml").write_text("train:\n  lr: 0.1\n")
    (tmp_path / "dvc.yaml").write_text(DVC_YAML)
    run(tmp_path, "git", "init", "-q", "-b", "main")
    run(tmp_path, *dvc, "init", "-q")
    run(tmp_path, *dvc, "repro", "-q")
    run(tmp_path, "git", "add", ".")
    run(tmp_path, "git", "commit", "-q", "-m", "baseline")
    run(tmp_path, *dvc, "exp", "run", "-q", "-S", "train.lr=0.3", "--name", "lr03")
    rows = json.loads(run(tmp_path, *dvc, "exp", "show", "--json"))
    base = next(r for r in rows if r.get("name") == "main")  # rows[0] is the workspace
    assert metrics_of(base) == {"metrics/headline.json": {"cells": {"forward_model": 1.0}}}
    exps = {e["name"]: e for e in base.get("experiments") or [] for e in e.get("revs", [])}
    assert "lr03" in exps, textwrap.shorten(json.dumps(rows), 400)
    assert metrics_of(exps["lr03"]) == {"metrics/headline.json": {"cells": {"forward_model": 3.0}}}
    diff = json.loads(run(tmp_path, *dvc, "exp", "diff", "main", "lr03", "--json"))
    assert diff["metrics"]["metrics/headline.json"]["cells.forward_model"]["diff"] == pytest.approx(2.0)
