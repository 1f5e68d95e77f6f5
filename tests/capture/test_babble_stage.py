"""The babble and summary stages through the CLI, and what an interrupted capture leaves."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.capture.config import from_dict
from pipeline.capture.record import capture_to
from pipeline.capture.mcap_summary import summarize
from pipeline.cli import main


def _render_workers() -> list[int]:
    """pids of this process's children that are render workers."""
    pids = []
    for task in Path(f"/proc/{os.getpid()}/task").iterdir():
        pids += [int(c) for c in (task / "children").read_text().split()]
    out = []
    for pid in pids:
        try:
            if b"pipeline.capture.render_worker" in Path(f"/proc/{pid}/cmdline").read_bytes():
                out.append(pid)
        except FileNotFoundError:
            pass
    return out


@pytest.mark.parametrize("parallel", [False, True])
def test_interrupted_capture_leaves_no_file_and_no_process(tmp_path, parallel):
    out = tmp_path / "raw" / "babbling.mcap"

    def stop(k):
        if k == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        capture_to(from_dict({"samples": 20, "parallel_render": parallel}), out, on_sample=stop)
    assert not out.exists()
    assert list(out.parent.iterdir()) == []  # the temporary file is gone too
    if sys.platform.startswith("linux"):
        assert _render_workers() == []


def test_babble_stage_rejects_bad_params_without_a_traceback(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("babble:\n  u_max: 1000\n")
    out = tmp_path / "b.mcap"
    proc = subprocess.run([sys.executable, "-m", "pipeline", "babble", "--params", str(params),
                           "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "babble.u_max" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


def test_babble_then_summary(tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_text("babble:\n  samples: 8\n  parallel_render: true\n")
    out = tmp_path / "b.mcap"
    assert main(["babble", "--params", str(params), "--out", str(out)]) == 0
    assert out.exists()
    assert main(["summary", str(out)]) == 0
    text = capsys.readouterr().out
    assert "/camera/left/image" in text and "foxglove.CompressedImage" in text
    assert "320x240x3" in text and "duration: 1.750 s" in text
    line = next(l for l in text.splitlines() if l.strip().startswith("/joint_states"))
    assert line.split()[-1] == "8"


def test_summary_of_a_broken_file_is_a_data_error(tmp_path):
    from pipeline.errors import DataError

    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(DataError):
        summarize(bad)
