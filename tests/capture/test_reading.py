"""A recording whose end is missing is read from its complete records, as MCAP's own readers
do without a summary, with a warning that says how many messages were lost; a changed byte in
a complete file is a named error (the CRCs are checked)."""

from __future__ import annotations

import logging

import pytest

from pipeline.capture import reading
from pipeline.cli import main
from pipeline.errors import DataError
from tests.fuzz.mutate import CHUNK, records, rewrite_mcap


def test_a_truncated_recording_keeps_its_complete_chunks_and_counts_the_lost(short_capture, tmp_path, caplog):
    data = rewrite_mcap(short_capture[0].read_bytes(), None, chunk_size=40_000, order="keep")
    full = tmp_path / "full.mcap"
    full.write_bytes(data)
    total = reading.index(full).message_count
    chunks = [(s, e) for op, s, e in records(data) if op == CHUNK]
    assert len(chunks) > 3
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: (chunks[2][0] + chunks[2][1]) // 2])  # inside the third chunk
    with caplog.at_level(logging.WARNING, "pipeline.capture.reading"):
        idx = reading.index(cut)
    got = list(reading.iter_messages(cut))
    assert idx.recovered and 0 < len(got) == idx.message_count < total
    # the capture's metadata says how many samples it took: every per-sample topic's loss is
    # counted; events (/midi) after the cut cannot be
    midi_lost = (sum(1 for m in reading.iter_messages(full, ["/midi"]))
                 - sum(1 for m in got if m[0] == "/midi"))
    assert idx.lost == total - len(got) - midi_lost
    assert f"recovered {len(got)} complete messages, {idx.lost} messages lost (and any on /midi" in caplog.text
    assert [t for _, t, _ in got] == sorted(t for _, t, _ in got)
    assert [(a, t) for a, t, _ in got] == [(a, t) for a, t, _ in reading.iter_messages(full)][: len(got)]
    assert main(["summary", str(cut)]) == 0


def test_a_changed_byte_in_a_chunk_is_named(short_capture, tmp_path):
    data = bytearray(short_capture[0].read_bytes())
    op, start, end = next(r for r in records(bytes(data)) if r[0] == CHUNK)
    data[(start + end) // 2] ^= 0x10
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(DataError, match=f"{bad}: not a readable MCAP file, damaged"):
        list(reading.iter_messages(bad))
