"""Ctrl-C (SIGINT) and SIGTERM at a random moment (seeded) of babble, track and train, each run
as `python -m pipeline` with its worker processes: exit code 130 / 143, every worker stopped,
nothing at the final paths, no temporary file, and a rerun succeeds."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.conftest import ROOT
from tests.test_reliability import _alive, _children

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")

SEED = 25


def _long_mcap(src: Path, dst: Path, times: int) -> None:
    """``src`` (a short capture) played ``times`` times in a row: a longer recording to track."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    with open(src, "rb") as f, open(dst, "wb") as g:
        reader = make_reader(f)
        summary = reader.get_summary()
        msgs = list(reader.iter_messages(log_time_order=True))
        meta = [(m.name, dict(m.metadata)) for m in make_reader(open(src, "rb")).iter_metadata()]
        w = Writer(g, compression=CompressionType.ZSTD)
        w.start(profile="", library="test")
        sids = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in sorted(summary.schemas.items())}
        cids = {cid: w.register_channel(c.topic, c.message_encoding, sids.get(c.schema_id, 0))
                for cid, c in sorted(summary.channels.items())}
        for name, m in meta:
            w.add_metadata(name, m)
        span = msgs[-1][2].log_time + 250_000_000
        seq: dict[int, int] = {}
        for k in range(times):
            for _, ch, m in msgs:
                seq[ch.id] = seq.get(ch.id, 0) + 1
                t = m.log_time + k * span
                w.add_message(cids[ch.id], log_time=t, data=m.data, publish_time=t, sequence=seq[ch.id])
        w.finish()


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    from pipeline.capture.config import from_dict
    from pipeline.capture.record import capture_to
    from pipeline.dataset import tables
    from pipeline.dataset.prepare import augment
    from pipeline import layout
    from tests.conftest import paper_cases, synthetic_rows

    d = tmp_path_factory.mktemp("signals")
    short = d / "short.mcap"
    capture_to(from_dict({"samples": 12, "seed": 7}), short)
    _long_mcap(short, d / "long.mcap", 100)  # 1200 frames: seconds of tracking on an idle machine, so the signal lands mid-work
    rows = synthetic_rows(400)
    masks = {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()}
    tables.write_augmented(d / "train.parquet", *augment(rows, masks))
    tables.write_complete(d / "test.parquet", rows[:100])
    base = yaml.safe_load((ROOT / "params.yaml").read_text())
    # the rerun ("short") trains in one process: spawning two workers that import torch took 10 s of it
    for name, babble_samples, epochs, jobs in (("long", 2000, 100_000, 2), ("short", 12, 2, 1)):
        p = {**base, "babble": {**base["babble"], "samples": babble_samples, "seed": 7, "parallel_render": True},
             "track": {**base["track"], "workers": 2, "point": "centroid"},
             "train": {**base["train"], "epochs": epochs, "eval_every": 1, "seeds": [0, 1], "jobs": jobs}}
        (d / f"{name}.yaml").write_text(yaml.safe_dump(p, sort_keys=False))
    return d


def _argv(stage: str, d: Path, params: str, out: Path) -> list[str]:
    p = str(d / f"{params}.yaml")
    return {"babble": ["babble", "--params", p, "--out", str(out / "babbling.mcap")],
            "track": ["track", "--params", p, "--input", str(d / f"{params}.mcap"), "--frames", str(out / "frames.parquet"),
                      "--meta-dir", str(out / "meta"), "--metrics", str(out / "tracking.json")],
            "train": ["train", "--params", p, "--train", str(d / "train.parquet"), "--validation", str(d / "test.parquet"),
                      "--out-dir", str(out / "models"), "--live-dir", str(out.parent / f"live-{out.name}")]}[stage]


WORKERS = {"babble": 1, "track": 2, "train": 2}  # the render worker; the pool's workers


@pytest.mark.parametrize("stage", ["babble", "track", "train"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_stage_and_its_workers_and_leaves_nothing(stage, sig, inputs, tmp_path):
    rng = np.random.default_rng([SEED, ["babble", "track", "train"].index(stage), int(sig)])
    out = tmp_path / "out"
    # the stage starts with SIGINT at its default, as from a terminal: a runner that starts the
    # suite in the background of a non-interactive shell hands it SIGINT ignored, which Python keeps
    parent = subprocess.Popen([sys.executable, "-m", "pipeline", *_argv(stage, inputs, "long", out)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen: set[int] = set()
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(seen) < WORKERS[stage] and parent.poll() is None:
            seen |= _children(parent.pid)
            time.sleep(0.05)
        assert len(seen) >= WORKERS[stage], f"the stage started {len(seen)} processes"
        time.sleep(float(rng.uniform(0.2, 1.0)))  # a random moment of the work
        seen |= _children(parent.pid)
        assert parent.poll() is None, "the stage ended before the signal"
        parent.send_signal(sig)
        err = parent.communicate(timeout=60)[1]
        stopped = time.time()
        while time.time() < stopped + 10 and any(_alive(p) for p in seen):
            time.sleep(0.05)
        assert not [p for p in seen if _alive(p)], "a worker outlived the stage"
        assert parent.returncode == 128 + sig, err[-2000:]
        assert "Traceback" not in err, err[-3000:]
        said = "interrupted (SIGINT)" if sig == signal.SIGINT else "terminated (SIGTERM)"
        assert said in err, err[-2000:]  # the stage's one line, flushed before the fast exit
        left = sorted(p for p in out.rglob("*") if p.is_file()) if out.exists() else []
        assert not left, f"left behind: {left}"
    finally:
        parent.kill()
        for p in seen:
            if _alive(p):
                import os

                os.kill(p, signal.SIGKILL)
    if sig == signal.SIGTERM:  # a rerun succeeds (on the short inputs, 12 frames: the long ones are for the signal)
        rerun = subprocess.run([sys.executable, "-m", "pipeline", *_argv(stage, inputs, "short", out)], cwd=ROOT,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=300)
        assert rerun.returncode == 0, rerun.stderr[-2000:]


# Run as a child of the test: a subreaper (orphans come to it) that starts the stage through a
# middle process standing for DVC (DVC_STAGE set), SIGKILLs the middle once the stage's workers
# run (as `dvc queue kill --force` does to `dvc exp exec-run`), then waits for the orphaned stage.
_REAPER = r"""
import ctypes, json, os, signal, subprocess, sys, time
sys.path.insert(0, os.getcwd())
from tests.test_reliability import _children
ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
workers, argv = int(sys.argv[1]), sys.argv[2:]
middle = subprocess.Popen([sys.executable, "-c", "import subprocess, sys; subprocess.run(sys.argv[1:])", *argv],
                          env={**os.environ, "DVC_STAGE": "train"}, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
stage, seen, deadline = None, set(), time.time() + 120
while time.time() < deadline and len(seen) < workers:
    stage = stage or next(iter(_children(middle.pid)), None)
    seen = _children(stage) if stage else set()
    time.sleep(0.05)
time.sleep(0.5)
seen |= _children(stage)
middle.kill()
middle.wait()
code, deadline = None, time.time() + 20
while code is None and time.time() < deadline:
    pid, status = os.waitpid(stage, os.WNOHANG)
    code = os.waitstatus_to_exitcode(status) if pid else None
    time.sleep(0.05)
if code is None:  # still running: the test fails, and leaves no process behind
    os.kill(stage, signal.SIGKILL)
    os.waitpid(stage, 0)
print(json.dumps({"stage": stage, "workers": sorted(seen), "code": code}))
"""


def test_a_stage_run_by_dvc_ends_when_dvc_is_killed(inputs, tmp_path):
    """``dvc queue kill --force`` SIGKILLs the DVC process that runs the stage, not the stage:
    the stage sees its parent gone, unwinds as on SIGTERM (exit 143), stops its workers and
    leaves nothing, instead of running on as an orphan."""
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-c", _REAPER, str(WORKERS["train"]), sys.executable, "-m", "pipeline",
                          *_argv("train", inputs, "long", out)], cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stderr[-2000:]
    got = __import__("json").loads(run.stdout.strip().splitlines()[-1])
    assert len(got["workers"]) >= WORKERS["train"], got
    assert got["code"] == 128 + signal.SIGTERM, got
    assert not [p for p in got["workers"] if _alive(p)], "a worker outlived the stage"
    left = sorted(p for p in out.rglob("*") if p.is_file()) if out.exists() else []
    assert not left, f"left behind: {left}"
