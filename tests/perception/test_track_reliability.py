"""`track` with its two workers: a worker's error is the one-process error line, a killed stage
leaves no process behind; `record tracking` names a frames table that does not fit."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from pipeline.cli import main
from pipeline.dataset import frames as frames_table, tables
from tests.test_reliability import _alive, _children


def _copy_with_bad_images(src, dst, topic="/camera/right/image", keep=5):
    """``src`` with the images of ``topic`` after the first ``keep`` replaced by bytes that do
    not decode (the rest of the message as it was)."""
    from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage

    with open(src, "rb") as f, open(dst, "wb") as g:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = Writer(g)
        w.start(profile="", library="test")
        for sid, s in summary.schemas.items():
            w.register_schema(s.name, s.encoding, s.data)
        ids = {}
        for cid, ch in summary.channels.items():
            ids[cid] = w.register_channel(ch.topic, ch.message_encoding, ch.schema_id, dict(ch.metadata))
        for m in reader.iter_metadata():
            w.add_metadata(m.name, dict(m.metadata))
        seen = 0
        for _, ch, msg in reader.iter_messages(log_time_order=True):
            data = msg.data
            if ch.topic == topic:
                seen += 1
                if seen > keep:
                    img = CompressedImage()
                    img.ParseFromString(data)
                    img.data = b"not an image"
                    data = img.SerializeToString()
            w.add_message(ids[ch.id], log_time=msg.log_time, data=data, publish_time=msg.publish_time,
                          sequence=msg.sequence)
        w.finish()


def test_a_workers_error_is_the_one_process_error_line(short_mcap, tmp_path, capsys):
    bad = tmp_path / "bad.mcap"
    _copy_with_bad_images(short_mcap, bad)
    lines = {}
    for n in (1, 2):
        params = tmp_path / f"p{n}.yaml"
        params.write_text(f"track:\n  workers: {n}\n")
        rc = main(["track", "--params", str(params), "--input", str(bad), "--frames", str(tmp_path / "f.parquet"),
                   "--meta-dir", str(tmp_path / "meta"), "--metrics", str(tmp_path / "t.json")])
        lines[n] = (rc, capsys.readouterr().err.strip().splitlines()[-1])
    assert lines[1] == lines[2] and lines[1][0] == 2
    assert lines[1][1].startswith(f"error: {bad}") and "does not decode" in lines[1][1]
    assert not (tmp_path / "f.parquet").exists() and not (tmp_path / "meta").exists()


def test_a_short_frames_table_given_to_record_tracking_is_named(tracked, tmp_path, capsys):
    paths, _ = tracked
    df, meta = frames_table.read(paths["frames"])
    short = tmp_path / "short.parquet"
    tables.write_table(short, df.iloc[:5], meta)
    rc = main(["record", "tracking", "--mcap", str(paths["mcap"]), "--frames", str(short),
               "--out", str(tmp_path / "tracking.rrd")])
    err = capsys.readouterr().err
    assert rc == 2 and f"error: {short} (column sample): no row for sample 5" in err
    assert not (tmp_path / "tracking.rrd").exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_killed_track_stage_leaves_no_process_behind(short_mcap, tmp_path):
    # killed as soon as its workers (and the resource tracker) exist
    params = tmp_path / "params.yaml"
    params.write_text("track:\n  workers: 2\n")
    parent = subprocess.Popen([sys.executable, "-m", "pipeline", "track", "--params", str(params),
                               "--input", str(short_mcap), "--frames", str(tmp_path / "f.parquet"),
                               "--meta-dir", str(tmp_path / "meta"), "--metrics", str(tmp_path / "t.json")],
                              cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seen: set[int] = set()
    try:
        deadline = time.time() + 60
        while time.time() < deadline and len(seen) < 3 and parent.poll() is None:
            seen |= _children(parent.pid)
            time.sleep(0.05)
        if len(seen) < 3:
            pytest.skip("the stage finished before its workers were seen")
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.time() + 30  # a few seconds; more on a busy machine
        while time.time() < deadline and any(_alive(p) for p in seen):
            time.sleep(0.2)
        assert not [p for p in seen if _alive(p)]
        assert not (tmp_path / "f.parquet").exists()
    finally:
        parent.kill()
        for p in seen:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
