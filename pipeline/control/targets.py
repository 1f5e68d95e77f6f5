"""Targets to imitate: held-out babbling trajectories and an observed demonstration.

- babbling: contiguous runs of the test split (test.parquet's rows are sample numbers; a pair
  k uses samples k-1 and k, so a run of pairs [a, b] covers samples a-1..b), cut into
  windows of segment_steps + 1 samples; ``segments`` of them picked with the seed. The robot
  starts at the window's first q; the target is the tracked v of the babbling.
- observed (piano_human): an "observed table" (one row per sample, ``v.*`` tracked px, NaN
  when lost; parquet metadata ``pipeline`` = {"kind": "observed", "fps", "notes": note-ons}).
  The robot starts at the q of the training frame whose tracked v is nearest the target's
  first tracked v (``imitate.piano_start: nearest``) or at the babbling start pose.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from pipeline.dataset import frames as frames_table
from pipeline.dataset.tables import read_table
from pipeline.errors import DataError
from pipeline.layout import JOINTS
from pipeline.simulation.robot import START_DEG

log = logging.getLogger(__name__)

V = frames_table.columns("v")
V_TRUE = frames_table.columns("v_true")
OBSERVED_COLUMNS = ["sample", "time", *V, *V_TRUE, "lost.L", "lost.R", "in_view.L", "in_view.R", "s.sound"]


@dataclass
class Target:
    name: str
    kind: str  # babbling | observed
    sample: np.ndarray
    time: np.ndarray  # s
    v: np.ndarray  # N+1 x 4 px, NaN when lost
    start_q: np.ndarray  # deg, JOINTS order
    start: str  # how the start pose was chosen
    notes: list | None = None  # demonstrated note-ons (MIDI notes, in order)
    heard: np.ndarray | None = None  # per step (as v): the MIDI note struck in (time[k-1], time[k]], -1: none


def runs(samples) -> list[tuple[int, int]]:
    s = np.asarray(samples, dtype=np.int64)
    if len(s) == 0:
        return []
    cut = np.nonzero(np.diff(s) != 1)[0]
    return [(int(s[a]), int(s[b])) for a, b in zip(np.r_[0, cut + 1], np.r_[cut, len(s) - 1])]


def babbling(frames, test_samples, steps: int, count: int, seed: int, path="test.parquet") -> list[Target]:
    by_sample = {int(s): i for i, s in enumerate(frames["sample"].to_numpy())}
    windows = []
    for a, b in runs(test_samples):
        first = a - 1
        while first + steps <= b:
            windows.append(first)
            first += steps + 1
    if not windows:
        raise DataError(path, f"no contiguous run of {steps + 1} samples in the test split "
                              f"(imitate.segment_steps = {steps})")
    if len(windows) < count:
        log.warning("only %d windows of %d steps in the test split; imitate.segments asked %d",
                    len(windows), steps, count)
    rng = np.random.default_rng(seed)
    chosen = sorted(rng.choice(len(windows), size=min(count, len(windows)), replace=False).tolist())
    out = []
    for i, w in enumerate(chosen):
        samples = np.arange(windows[w], windows[w] + steps + 1)
        missing = [s for s in samples if int(s) not in by_sample]
        if missing:
            raise DataError("frames.parquet", f"sample {missing[0]} of the test split is not in the frames table",
                            column="sample")
        rows = frames.iloc[[by_sample[int(s)] for s in samples]]
        v = rows[V].to_numpy(float)
        out.append(Target(f"babbling_{i}", "babbling", samples, rows["time"].to_numpy(float), v,
                          rows[frames_table.columns("q")].to_numpy(float)[0], f"babbled q at sample {int(samples[0])}"))
    return out


def read_observed(path):
    """(df, meta) of an observed table: the perception package's reader when it exists."""
    try:
        from pipeline.perception.observed import read_observed as reader  # written by the observe stage
    except ImportError:
        reader = None
    if reader is not None:
        return reader(path)
    df, meta = read_table(path, OBSERVED_COLUMNS, "observed")
    if meta.get("kind") != "observed":
        raise DataError(path, f"metadata 'pipeline.kind' is {meta.get('kind')!r}, expected 'observed'")
    return df, meta


def observed(path, name: str, frames, train_mask, sample_rate: float, start: str) -> Target:
    df, meta = read_observed(path)
    fps = meta.get("fps")
    if fps is None or abs(float(fps) - sample_rate) > 1e-6:
        raise DataError(path, f"metadata 'fps' is {fps!r}, expected the babbling sample rate {sample_rate}",
                        column="fps")
    raw_notes = meta.get("notes")
    if not isinstance(raw_notes, list):
        raise DataError(path, "metadata 'notes' (the demonstrated note-ons) is missing", column="notes")
    try:
        ons = sorted(((float(n["time"]), int(n["note"])) for n in raw_notes))
        notes = [n for _, n in ons]
    except (KeyError, TypeError, ValueError):
        raise DataError(path, "metadata 'notes': expected a list of {time, note, velocity}", column="notes") from None
    sample = df["sample"].to_numpy(np.int64)
    if len(sample) < 2 or (np.diff(sample) != 1).any():
        r = int(np.argmax(np.diff(sample) != 1)) + 1 if len(sample) >= 2 else 0
        raise DataError(path, "expected at least two rows of consecutive sample numbers", row=r, column="sample")
    v = df[V].to_numpy(float)
    finite = np.nonzero(np.isfinite(v).all(1))[0]
    if len(finite) == 0:
        raise DataError(path, "the hand is never tracked in both eyes", column="v.x_L")
    first = int(finite[0])  # leading rows where the hand is not yet tracked are left out
    sample, v, time_s = sample[first:], v[first:], df["time"].to_numpy(float)[first:]
    if start == "nearest":
        pool = frames[train_mask]
        fv = pool[V].to_numpy(float)
        ok = np.isfinite(fv).all(1)
        i = int(np.argmin(np.linalg.norm(fv[ok] - v[0], axis=1)))
        row = pool[ok].iloc[i]
        q0 = row[frames_table.columns("q")].to_numpy(float)
        how = f"q of training frame {int(row['sample'])}, tracked v nearest the target's first tracked v (row {first})"
    else:
        q0 = np.array([START_DEG[j] for j in JOINTS], float)
        how = "the babbling start pose"
    return Target(name, "observed", sample, time_s, v, q0, how, notes, heard_steps(time_s, ons))


def heard_steps(time_s, ons) -> np.ndarray:
    """Per step k: the MIDI note whose note-on time falls in (time[k-1], time[k]] (the step in
    which the robot, moving towards v_k, hears it struck), -1 where none does; of two in one
    step, the later."""
    heard = np.full(len(time_s), -1, np.int64)
    k = np.searchsorted(np.asarray(time_s, float), [t for t, _ in ons], side="left")
    for (t, n), i in zip(ons, k):
        if 0 < i < len(heard):
            heard[i] = n
    return heard
