"""The dataset store: the project's DVC remote is a local folder by default, and `dvc push`
after a run then `dvc pull` in another clone bring the outputs back without rerunning."""

from __future__ import annotations

import configparser
import os
import subprocess
import sys

from tests.conftest import ROOT


def sh(cwd, *cmd):
    env = {**os.environ, "PATH": os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]}
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env)
    assert res.returncode == 0, f"{cmd}: {res.stdout}{res.stderr}"
    return res.stdout


def test_the_default_remote_is_a_local_folder_beside_the_cache():
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / ".dvc" / "config")
    name = cfg["core"]["remote"]
    url = cfg[f"'remote \"{name}\"'"]["url"]
    assert "://" not in url  # a folder: no plugin, no network
    assert (ROOT / ".dvc" / url).resolve().parent == ROOT.resolve()  # inside the checkout, git-ignored
    assert "/.dvc-store/" in (ROOT / ".gitignore").read_text()


def test_push_then_pull_in_another_clone_restores_the_outputs(tmp_path):
    repo, clone = tmp_path / "repo", tmp_path / "clone"
    repo.mkdir()
    sh(repo, "git", "init", "-q")
    sh(repo, "git", "config", "user.email", "t@example.invalid")
    sh(repo, "git", "config", "user.name", "t")
    sh(repo, "dvc", "init", "-q")
    (repo / ".dvc" / "config").write_text((ROOT / ".dvc" / "config").read_text())  # the project's remote
    (repo / ".gitignore").write_text("/.dvc-store/\n")
    (repo / "make.py").write_text("import pathlib\npathlib.Path('out').mkdir(exist_ok=True)\n"
                                  "pathlib.Path('out/data.bin').write_bytes(bytes(range(256)) * 100)\n")
    (repo / "dvc.yaml").write_text("stages:\n  make:\n    cmd: python make.py\n    deps: [make.py]\n    outs: [out]\n")
    sh(repo, "dvc", "repro", "-q")
    sh(repo, "git", "add", "-A")
    sh(repo, "git", "commit", "-qm", "run")
    sh(repo, "dvc", "push", "-q")
    assert any((repo / ".dvc-store").rglob("*"))
    sh(tmp_path, "git", "clone", "-q", str(repo), str(clone))
    # the clone's remote is its own .dvc-store: point it at the first one, as another machine would
    sh(clone, "dvc", "remote", "modify", "--local", "local", "url", str(repo / ".dvc-store"))
    sh(clone, "dvc", "pull", "-q")
    assert (clone / "out" / "data.bin").read_bytes() == (repo / "out" / "data.bin").read_bytes()
    assert "up to date" in sh(clone, "dvc", "status").lower() or "nothing" in sh(clone, "dvc", "status").lower()
