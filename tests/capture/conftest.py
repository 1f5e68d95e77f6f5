"""One short capture per session, shared by the capture tests."""

from __future__ import annotations

import pytest

from pipeline.capture.config import from_dict
from pipeline.capture.reading import iter_messages
from pipeline.capture.record import capture_to

SHORT = {"samples": 60, "seed": 7}  # this seed presses keys within 15 s (seed 0 only touches)


@pytest.fixture(scope="session")
def short_capture(tmp_path_factory):
    path = tmp_path_factory.mktemp("capture") / "babbling.mcap"
    stats = capture_to(from_dict(SHORT), path)
    return path, stats


@pytest.fixture(scope="session")
def messages(short_capture):
    """topic -> list of (log_time ns, decoded message)."""
    out: dict[str, list] = {}
    for topic, t, msg in iter_messages(short_capture[0]):
        out.setdefault(topic, []).append((t, msg))
    return out
