"""Put shuffled samples back into time order, in part, and split them by whole fragments.

Each complete row holds y_t and y_{t-1}. Where a sample's t-1 half (q, v, p, s, u at t-1)
equals another sample's t half exactly, the other sample is its predecessor in time. Linking
every such pair chains the shuffled samples of one recording into fragments of consecutive
samples (on the authors' training file: 1262 of its 1845 samples link into 583 fragments of
up to 25 samples; the rest stand alone).

Holding out whole fragments keeps a held-out sample's known neighbours in time out of
training: a random split of shuffled samples trains on the sample just before and just after
each test sample, which flatters the score (what a new recording cannot give).
"""

from __future__ import annotations

import numpy as np

from pipeline import layout

T_COLUMNS = [c for sig in layout.MODALITIES for c in layout.BLOCKS[f"{sig}_t"].columns]
PREV_COLUMNS = [c for sig in layout.MODALITIES for c in layout.BLOCKS[f"{sig}_prev"].columns]


def _key(values: np.ndarray) -> bytes:
    return np.ascontiguousarray(values, dtype=np.float32).tobytes()


def predecessors(rows: np.ndarray) -> np.ndarray:
    """For each row, the index of the row whose t half equals its t-1 half, or -1.

    A link is kept only when it is unambiguous both ways: exactly one row has that t half, and
    no other row claims the same predecessor (a still hand can repeat a state exactly)."""
    rows = np.asarray(rows)
    by_t: dict[bytes, list[int]] = {}
    for j, r in enumerate(rows[:, T_COLUMNS]):
        by_t.setdefault(_key(r), []).append(j)
    pred = np.full(len(rows), -1, dtype=np.int64)
    for i, r in enumerate(rows[:, PREV_COLUMNS]):
        found = by_t.get(_key(r), [])
        if len(found) == 1 and found[0] != i:
            pred[i] = found[0]
    claimed = np.bincount(pred[pred >= 0], minlength=len(rows))
    pred[(pred >= 0) & (claimed[np.maximum(pred, 0)] > 1)] = -1
    return pred


def chain(rows: np.ndarray) -> list[np.ndarray]:
    """Fragments: lists of row indices in time order, every row in exactly one, ordered by their
    first row. A row without a known predecessor starts a fragment."""
    pred = predecessors(rows)
    succ = np.full(len(rows), -1, dtype=np.int64)
    has = pred >= 0
    succ[pred[has]] = np.nonzero(has)[0]
    seen = np.zeros(len(rows), dtype=bool)
    def walk(start: int) -> np.ndarray:  # follow the links from start until a seen row or the end
        frag, k = [], int(start)
        while k >= 0 and not seen[k]:
            seen[k] = True
            frag.append(k)
            k = int(succ[k])
        return np.asarray(frag, dtype=np.int64)

    fragments = [walk(start) for start in np.nonzero(~has)[0]]
    # a closed loop of links has no start; break it at its lowest index
    fragments += [walk(start) for start in np.nonzero(~seen)[0] if not seen[start]]
    return sorted(fragments, key=lambda f: int(f[0]))


def fold_of(fragments: list[np.ndarray], folds: int, seed: int) -> np.ndarray:
    """Fold number per row: whole fragments to folds, balanced by row count (fragments in a
    seeded random order, largest first, each to the fold with fewest rows so far). A fragment
    longer than a fold (a sequential file is one fragment) is cut into contiguous pieces of at
    most a fold's size first, so that a sequential file gets contiguous folds."""
    n = sum(len(f) for f in fragments)
    size = -(-n // max(folds, 1))
    fragments = [f[i:i + size] for f in fragments for i in range(0, len(f), size)]
    if folds < 2 or folds > len(fragments):
        raise ValueError(f"cannot split {len(fragments)} fragments into {folds} folds")
    order = np.random.default_rng(seed).permutation(len(fragments))
    order = sorted(order, key=lambda i: -len(fragments[i]))  # stable: ties keep the random order
    sizes = np.zeros(folds, dtype=np.int64)
    out = np.full(n, -1, dtype=np.int64)
    for i in order:
        k = int(np.argmin(sizes))
        out[fragments[i]] = k
        sizes[k] += len(fragments[i])
    return out


def runs(fragment: np.ndarray, keep: np.ndarray) -> list[np.ndarray]:
    """The pieces of a fragment where ``keep`` holds, each a run of consecutive positions."""
    pos = np.nonzero(keep)[0]
    if not len(pos):
        return []
    cuts = np.nonzero(np.diff(pos) > 1)[0] + 1
    return [fragment[p] for p in np.split(pos, cuts)]


def summary(fragments: list[np.ndarray]) -> dict:
    lengths = np.array([len(f) for f in fragments])
    return {"fragments": int(len(fragments)), "samples": int(lengths.sum()),
            "samples_with_a_predecessor": int((lengths - 1).sum()),
            "samples_in_fragments_of_two_or_more": int(lengths[lengths > 1].sum()),
            "longest": int(lengths.max())}
