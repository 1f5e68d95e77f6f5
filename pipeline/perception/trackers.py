"""Hand trackers behind one interface, chosen by ``track.tracker``.

A tracker follows the hand through one eye's frames, fed in time order:
``tracker.update(bgr) -> Sighting`` (``pipeline.perception.hand.Sighting``: the hand's
position in px with pixel centres at i + 0.5, NaN when lost; whether it touches the border; its
support in pixels; a secondary point; the blob's shape for the hand-centre model). It is built
as ``cls(cfg, centre_model)`` from the ``track:`` params and, optionally, a per-eye hand-centre
model to apply to its blob. The offline stage (``track``), the others' tracking and the closed
loop's plant all build theirs with ``make``, so a new tracker is one module with such a class
plus an entry in ``REGISTRY``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from pipeline.errors import ParamError
from pipeline.perception.config import SECTION, TrackConfig
from pipeline.perception.hand import HandTracker, Sighting


class Tracker(Protocol):
    name: str

    def update(self, bgr: np.ndarray) -> Sighting: ...


REGISTRY: dict[str, type] = {HandTracker.name: HandTracker}


def check(cfg: TrackConfig, source: str = "params.yaml") -> type:
    """The tracker class ``cfg.tracker`` names, or a ParamError naming ``track.tracker``."""
    try:
        return REGISTRY[cfg.tracker]
    except KeyError:
        raise ParamError(f"{SECTION}.tracker", f"unknown tracker {cfg.tracker!r}; expected one of {sorted(REGISTRY)}",
                         source) from None


def make(cfg: TrackConfig, centre_model=None) -> Tracker:
    return check(cfg)(cfg, centre_model)
