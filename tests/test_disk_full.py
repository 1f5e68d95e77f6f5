"""A full disk, for the stages that write large files (babble, track, dataset, train, record):
the outputs go to a small tmpfs left with half the room the stage's outputs need, so the
disk fills mid-stage. Each must end in one `error:` line saying the disk is full and where,
nothing at its final paths, no temporary file; once the space is freed, a rerun succeeds.

Mounting needs root (the CI container runs as root); elsewhere the test is skipped."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from pipeline.cli import main
from tests.conftest import ROOT


def _mount(folder: Path, size: str) -> bool:
    folder.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                          capture_output=True).returncode == 0


def _files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file())


def _size(paths) -> int:
    return sum(p.stat().st_size for p in paths)


@pytest.fixture(scope="module")
def disk(tmp_path_factory):
    """A 4 MB tmpfs (unmounted at the end); skipped where mounting is not permitted."""
    folder = tmp_path_factory.mktemp("disk") / "mnt"
    if not _mount(folder, "4m"):
        pytest.skip("mounting a tmpfs is not permitted here (needs root)")
    yield folder
    subprocess.run(["umount", "-l", str(folder)], check=False)


def _fill(disk: Path, leave: int) -> Path:
    """A filler file leaving ``leave`` bytes free on the tmpfs."""
    st = os.statvfs(disk)
    filler = disk / "filler"
    free = st.f_bavail * st.f_frsize
    with open(filler, "wb") as f:
        f.write(b"\0" * max(0, free - leave))
    return filler


@pytest.fixture(scope="module")
def stages(tmp_path_factory):
    """Each stage's command (with OUT for its output folder), run once on the normal disk to
    give the next stage its input and to measure its outputs' size."""
    work = tmp_path_factory.mktemp("disk_inputs")
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["babble"]["samples"] = 12
    params["babble"]["seed"] = 7
    params["track"].update({"workers": 1, "point": "centroid", "noise_px": 0.0})
    params["train"].update({"epochs": 2, "eval_every": 1, "seeds": [0], "jobs": 1})
    params["dataset"].update({"blocks": 1, "gap": 1})  # 11 pairs: a test, a validation and a training part
    p = work / "params.yaml"
    p.write_text(yaml.safe_dump(params, sort_keys=False))
    s = {
        "babble": lambda out: ["babble", "--params", p, "--out", out / "babbling.mcap"],
        "track": lambda out: ["track", "--params", p, "--input", work / "babble" / "babbling.mcap",
                              "--frames", out / "frames.parquet", "--meta-dir", out / "meta",
                              "--metrics", out / "tracking.json"],
        "dataset": lambda out: ["dataset", "--params", p, "--frames", work / "track" / "frames.parquet",
                                "--out-dir", out],
        "train": lambda out: ["train", "--params", p, "--train", work / "dataset" / "train.parquet",
                              "--validation", work / "dataset" / "validation.parquet", "--out-dir", out,
                              "--live-dir", work / "live"],
        "record": lambda out: ["record", "reconstruction", "--params", p, "--test", work / "dataset" / "test.parquet",
                               "--model", work / "train" / "seed_0.pt",
                               "--normalisation", work / "dataset" / "normalisation.json",
                               "--out", out / "reconstruction.rrd"],
    }
    sizes = {}
    for name, argv in s.items():
        out = work / name
        assert main([str(a) for a in argv(out)]) == 0, name
        sizes[name] = _size(_files(out))
    return s, sizes


@pytest.mark.parametrize("name", ["babble", "track", "dataset", "train", "record"])
def test_a_full_disk_is_named_and_leaves_nothing(name, disk, stages, capsys):
    argv, sizes = stages
    out = disk / name
    filler = _fill(disk, sizes[name] // 2)
    try:
        rc = main([str(a) for a in argv[name](out)])
        err = capsys.readouterr().err
        line = [l for l in err.splitlines() if l.startswith("error:")]
        assert rc == 2 and line and "Traceback" not in err, err[-2000:]
        assert "the disk is full" in line[-1] and str(out) in line[-1], line[-1]
        assert _files(disk) == [filler], "outputs or temporary files left behind"
    finally:
        filler.unlink()
    assert main([str(a) for a in argv[name](out)]) == 0  # the space freed: the rerun succeeds
    assert _size(_files(out)) > 0
    shutil.rmtree(out)
