"""Figures over seeds: the median with its range, and verdicts that hold over the whole range.

One seed is a smoke test: a figure a verdict rests on is a median over seeds (or repetitions)
with its spread. ``spread`` summarises a list of per-seed values; ``combine`` turns per-seed
metrics documents of one structure into one document of the same structure whose numbers are
the medians (so that every reader of a one-seed document reads the median unchanged), plus
the spread of every number; ``verdict`` compares per-seed values with a reference and says
"below" or "above" only when every seed agrees, else "inside the spread". ``of_split`` and
``checked`` tie a folder's checkpoints to the seeds the params say were trained there.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

MIN_FOR_QUARTILES = 5  # quartiles of fewer values say little: min-max only below this

BELOW, ABOVE, INSIDE = "below", "above", "inside the spread"


def of_split(prm, split: str | None = None) -> list[int]:
    """The seeds trained on a split (as the train stage's ``split_jobs`` trains them): every one
    of train.seeds on the main data and on a ``test`` split, the first
    ``data.validation.seeds_per_fold`` on a validation fold."""
    if split is None or split == "test" or prm.data is None:
        return list(prm.train.seeds)
    return list(prm.train.seeds[:prm.data.validation.seeds_per_fold])


def checked(paths: list, where, seeds, source: str = "params.yaml") -> list:
    """``paths`` (a folder's checkpoints, ``models.checkpoints``) restricted to, and required to
    be, ``seed_<n>.pt`` for each of ``seeds``, in that order. A seed without its checkpoint, or
    a checkpoint of a seed not listed, is a DataError naming the folder, the seeds and
    train.seeds of ``source``: no median is taken over another set of seeds than the params
    name. A single checkpoint file (not a folder) is returned as it is."""
    from pathlib import Path

    from pipeline.errors import DataError

    where = Path(where)
    if not where.is_dir():
        return list(paths)
    names = {Path(p).name for p in paths}
    want = [f"seed_{int(n)}.pt" for n in seeds]
    missing = [int(n) for n, w in zip(seeds, want) if w not in names]
    if missing:
        raise DataError(where, f"no checkpoint for seed(s) {missing} of the seeds {list(seeds)} that train.seeds in "
                               f"{source} trains here (found: {sorted(names)}): train them (dvc repro) or list only "
                               "the seeds trained")
    extra = sorted(names - set(want))
    if extra:
        raise DataError(where, f"checkpoint(s) {extra} are not of the seeds {list(seeds)} that train.seeds in {source} "
                               "trains here: remove them, or list their seeds in train.seeds")
    return [where / w for w in want]


def _number(x) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool)


def at(node, path: str):
    """The value at ``path`` ("a/b/c") of nested dicts, None where some key is missing."""
    for part in path.split("/"):
        node = node.get(part) if isinstance(node, dict) else None
    return node


def per_seed(doc: dict, path: str) -> list:
    """The value at ``path`` in each seed's figures of a stage's metrics (``per_seed`` keyed
    by ``seeds``), or the one value of a document without seeds."""
    if isinstance(doc.get("per_seed"), dict) and doc.get("seeds"):
        return [at(doc["per_seed"].get(str(k), {}), path) for k in doc["seeds"]]
    return [at(doc, path)]


def spread(values) -> dict:
    """median, min, max (and q1, q3 from MIN_FOR_QUARTILES values on) and n, of the finite values."""
    v = np.asarray([float(x) for x in values if x is not None], dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"median": None, "min": None, "max": None, "n": 0}
    out = {"median": float(np.median(v)), "min": float(v.min()), "max": float(v.max()), "n": int(v.size)}
    if v.size >= MIN_FOR_QUARTILES:
        q1, q3 = np.percentile(v, [25, 75])
        out["q1"], out["q3"] = float(q1), float(q3)
    return out


def combine(docs: dict[str, dict]) -> tuple[dict, dict]:
    """(medians, spreads) of per-seed documents ``{seed: doc}`` that share one structure.

    Every number found at the same place in every document becomes its median in the first
    result and its ``spread`` in the second (same nesting); anything else (strings, lists,
    values that differ in type) is taken from the first seed's document and has no spread.
    A number missing from some seeds is summarised over the seeds that have it."""
    if not docs:
        raise ValueError("no per-seed document to combine")
    items = list(docs.values())
    return _combine(items)


def _combine(items: list):
    first = items[0]
    if isinstance(first, dict):
        med, spr = {}, {}
        for k, v in first.items():
            sub = [d[k] for d in items if isinstance(d, dict) and k in d]
            m, s = _combine(sub)
            med[k] = m
            if s is not None and s != {}:
                spr[k] = s
        return med, spr
    if _number(first) and all(_number(x) or x is None for x in items):
        finite = [float(x) for x in items if x is not None and math.isfinite(float(x))]
        if not finite:
            return first, None
        s = spread(finite)
        med = s["median"]
        if isinstance(first, int) and all(isinstance(x, int) for x in items) and float(med).is_integer():
            med = int(med)
        return med, s
    return first, None


def verdict(ours, reference) -> str:
    """"below" when every seed's value is below the reference (one number, or one per seed,
    paired), "above" when every one is above, else "inside the spread"."""
    ours = [float(x) for x in ours if x is not None]
    if not ours:
        raise ValueError("no value to judge")
    if _number(reference) or reference is None:
        refs = [reference] * len(ours)
    else:
        refs = [float(r) for r in reference]
        if len(refs) != len(ours):
            raise ValueError(f"{len(ours)} values against {len(refs)} references: pair them by seed")
    if any(r is None for r in refs):
        raise ValueError("no reference to judge against")
    if all(o < r for o, r in zip(ours, refs)):
        return BELOW
    if all(o > r for o, r in zip(ours, refs)):
        return ABOVE
    return INSIDE


def at_or_below(ours, reference) -> str:
    """The paper's verdict ("yes" / "no" / "inside the spread"): yes only if every seed's value
    is at or below the paper's number, no only if every one is above it."""
    ours = [float(x) for x in ours if x is not None]
    if not ours:
        raise ValueError("no value to judge")
    if all(o <= reference for o in ours):
        return "yes"
    if all(o > reference for o in ours):
        return "no"
    return INSIDE


def fmt(s: dict | None, digits: int = 3) -> str:
    """'median [min-max]' (or the value alone for one seed)."""
    if not s or s.get("median") is None:
        return "n/a"
    if s.get("n", 1) <= 1 or s["min"] == s["max"]:
        return f"{s['median']:.{digits}f}"
    return f"{s['median']:.{digits}f} [{s['min']:.{digits}f}-{s['max']:.{digits}f}]"
