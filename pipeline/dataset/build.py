"""`dataset`: frames.parquet -> train.parquet (augmented), validation.parquet and test.parquet
(sequential), normalisation.json.

1. Pairs: y_k = [q_k, q_{k-1}, v_k, v_{k-1}, p_k, p_{k-1}, s_k, s_{k-1}, u_k, u_{k-1}] from
   consecutive samples k-1, k; a pair across a gap in time or with a lost frame (either eye)
   is dropped. v is the tracked position, never the ground truth.
2. Physical units -> the layout's: touch 0/1 -> -1/1; sound -1 silent, else note / highest_note.
3. Normalisation: min/max per channel over every kept pair (t and t-1 share them), so that the
   test rows are inside [-1, 1] too (the authors normalised the whole recording).
4. Split: ``blocks`` contiguous blocks of time, the last ``test_fraction`` of each block is test;
   training pairs closer than ``gap`` samples to a test pair are dropped. Then the validation
   split is carved from the training part: in each block ``validation_fraction`` (of the
   block's pairs) of its training pairs, one contiguous segment of time in the middle of them
   (``validation_position``: so that, like a test segment, it has training time on both
   sides); training pairs closer than ``gap`` samples to a validation pair are dropped too.
   So no raw sample is shared and no pair has a neighbour in time on another side.
5. The training part is augmented with the cases; the validation and test parts are kept
   complete, in time order, with their sample numbers as ``row`` (consecutive numbers = a
   contiguous run). The training curves (`train`) are scored on the validation split, and
   every choice made on the data is measured there; the test split is scored once, at the end
   (`evaluate`, `predict`, `imitate`), and `train` never reads it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline import layout, params as P
from pipeline.dataset import frames as frames_table, tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.prepare import augment
from pipeline.errors import DataError
from pipeline.io import write_json

log = logging.getLogger(__name__)
SECTION = "dataset"


POSITIONS = ("start", "middle", "end")  # where the validation segment sits in a block's training part


@dataclass(frozen=True)
class DatasetConfig:
    test_fraction: float = 0.2  # share of the pairs held out, in (0, 1)
    validation_fraction: float = 0.1  # share of the pairs carved from the training part for validation
    validation_position: str = "middle"  # where in each block's training part: start, middle or end
    blocks: int = 5  # contiguous blocks of time; the last test_fraction of each is test
    gap: int = 4  # samples: no training pair within this many samples of a test pair
    highest_note: int = 76  # s = note / highest_note (-1 silent)
    drop_edge: bool = False  # also drop pairs whose hand blob touches an image border
    cases: tuple[str, ...] | None = None  # augmentation cases; None = every case with train: true


def config_from(prm: P.Params) -> DatasetConfig:
    src = prm.source
    cfg = P.from_dict(DatasetConfig, prm.raw.get(SECTION), SECTION, src)
    P.require(0 < cfg.test_fraction < 1, f"{SECTION}.test_fraction", "expected a number in (0, 1)", src)
    P.require(0 < cfg.validation_fraction < 1 - cfg.test_fraction, f"{SECTION}.validation_fraction",
              f"expected a number in (0, 1 - test_fraction) = (0, {1 - cfg.test_fraction:g})", src)
    P.require(cfg.validation_position in POSITIONS, f"{SECTION}.validation_position",
              f"expected one of {', '.join(POSITIONS)}", src)
    P.require(cfg.blocks >= 1, f"{SECTION}.blocks", "expected an integer >= 1", src)
    P.require(cfg.gap >= 1, f"{SECTION}.gap", "expected an integer >= 1 (a pair spans two samples)", src)
    P.require(0 < cfg.highest_note <= 127, f"{SECTION}.highest_note", "expected a MIDI note in 1-127", src)
    if cfg.cases is not None:
        P.require(len(cfg.cases) > 0, f"{SECTION}.cases", "expected a non-empty list of case names or null", src)
        for i, name in enumerate(cfg.cases):
            P.require(name in prm.cases, f"{SECTION}.cases[{i}]",
                      f"unknown case '{name}'; expected one of {list(prm.cases)}", src)
    return cfg


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file with dataset: and cases: sections")
    parser.add_argument("--frames", default="data/processed/frames.parquet", help="per-sample table from `track`")
    parser.add_argument("--out-dir", default="data/processed", help="train/test parquet and normalisation.json")


def signals(df, highest_note: int, path="frames.parquet") -> dict[str, np.ndarray]:
    """Per-sample signals in the layout's physical units (N x width each)."""
    s = df[frames_table.columns("s")].to_numpy(dtype=np.float64)
    if (s > highest_note).any():
        r = int(np.argmax((s > highest_note).any(1)))
        raise DataError(path, f"note {int(s[r, 0])} is above dataset.highest_note ({highest_note})",
                        row=r, column="s.sound")
    p = df[frames_table.columns("p")].to_numpy(dtype=np.float64)
    if not np.isin(p, (0, 1)).all():
        r = int(np.argmax(~np.isin(p, (0, 1)).all(1)))
        raise DataError(path, "touch must be 0 or 1", row=r, column="p.touch")
    return {"q": df[frames_table.columns("q")].to_numpy(np.float64),
            "v": df[frames_table.columns("v")].to_numpy(np.float64),
            "p": 2.0 * p - 1.0, "s": np.where(s < 0, -1.0, s / highest_note),
            "u": df[frames_table.columns("u")].to_numpy(np.float64)}


def pair_index(sample: np.ndarray, time_s: np.ndarray, bad: np.ndarray, fps: float) -> tuple[np.ndarray, dict]:
    """Row numbers k (of the frames table) whose pair (k-1, k) is kept, and why others were not."""
    k = np.arange(1, len(sample))
    step = (sample[k] - sample[k - 1] == 1) & (np.abs(time_s[k] - time_s[k - 1] - 1.0 / fps) < 0.25 / fps)
    lost = bad[k] | bad[k - 1]
    keep = step & ~lost
    why = {"candidates": int(len(k)), "kept": int(keep.sum()), "dropped_gap": int((~step).sum()),
           "dropped_lost": int((step & lost).sum())}
    return k[keep], why


def pairs(sig: dict, k: np.ndarray) -> np.ndarray:
    y = np.empty((len(k), layout.DIM))
    for name, val in sig.items():
        y[:, layout.BLOCKS[f"{name}_t"].slice] = val[k]
        y[:, layout.BLOCKS[f"{name}_prev"].slice] = val[k - 1]
    return y


def split(sample_of_pair: np.ndarray, test_fraction: float, blocks: int, gap: int):
    """(train positions, test positions) into the pairs, both in time order. Blocks are cut by
    sample number (time), so a gap in the recording does not shift them."""
    s = np.asarray(sample_of_pair)
    if len(s) < 2:
        raise DataError("(split)", f"{len(s)} pairs: nothing to split")
    edges = _block_edges(s, blocks)
    test = np.zeros(len(s), bool)
    for b in range(blocks):
        inb = np.nonzero((s >= edges[b]) & (s < edges[b + 1]))[0]
        n_test = int(round(test_fraction * len(inb)))
        if n_test:
            test[inb[len(inb) - n_test:]] = True
    test_pos = np.nonzero(test)[0]
    if len(test_pos) == 0:
        raise DataError("(split)", f"test_fraction {test_fraction} of {len(s)} pairs in {blocks} blocks leaves no test pair")
    train_pos = _farther_than(s, np.nonzero(~test)[0], test_pos, gap)
    if len(train_pos) == 0:
        raise DataError("(split)", "no training pair left after the split and its gaps")
    return train_pos, test_pos


def _block_edges(s: np.ndarray, blocks: int) -> np.ndarray:
    return np.linspace(s.min(), s.max() + 1, blocks + 1)


def _farther_than(s: np.ndarray, cand: np.ndarray, held: np.ndarray, gap: int) -> np.ndarray:
    """The positions ``cand`` whose sample number is more than ``gap`` from every held position's
    (``held`` in time order)."""
    hs = s[held]
    j = np.searchsorted(hs, s[cand])
    near = np.minimum(np.abs(s[cand] - hs[np.clip(j - 1, 0, len(hs) - 1)]),
                      np.abs(s[cand] - hs[np.clip(j, 0, len(hs) - 1)]))
    return cand[near > gap]


def carve_validation(sample_of_pair: np.ndarray, train_pos: np.ndarray, validation_fraction: float,
                     blocks: int, gap: int, position: str = "middle") -> tuple[np.ndarray, np.ndarray]:
    """(train positions, validation positions), both in time order: in each of ``split``'s
    blocks, ``validation_fraction`` x (the block's pairs) consecutive training pairs are
    validation, one whole segment of time at the ``position`` (start, middle, end) of the
    block's training pairs; training pairs within ``gap`` samples of a validation pair are
    dropped. Deterministic: no random draw. In the middle, a validation segment has training
    time on both sides, as each test segment has (the block's training before it, the next
    block's after it), so that it stands to training as the test does."""
    if position not in POSITIONS:
        raise ValueError(f"position must be one of {POSITIONS}, got {position!r}")
    s = np.asarray(sample_of_pair)
    train_pos = np.asarray(train_pos)
    edges = _block_edges(s, blocks)
    val = np.zeros(len(s), bool)
    for b in range(blocks):
        n_val = int(round(validation_fraction * np.count_nonzero((s >= edges[b]) & (s < edges[b + 1]))))
        inb = train_pos[(s[train_pos] >= edges[b]) & (s[train_pos] < edges[b + 1])]
        n_val = min(n_val, len(inb))
        if n_val:
            first = {"start": 0, "middle": (len(inb) - n_val) // 2, "end": len(inb) - n_val}[position]
            val[inb[first:first + n_val]] = True
    val_pos = np.nonzero(val)[0]
    if len(val_pos) == 0:
        raise DataError("(split)", f"validation_fraction {validation_fraction} of {len(s)} pairs in {blocks} blocks "
                                   "leaves no validation pair")
    train_pos = _farther_than(s, train_pos[~val[train_pos]], val_pos, gap)
    if len(train_pos) == 0:
        raise DataError("(split)", "no training pair left after the validation split and its gaps")
    return train_pos, val_pos


def runs(samples: np.ndarray) -> list[list[int]]:
    """Contiguous runs of sample numbers: [[first, last], ...]."""
    if len(samples) == 0:
        return []
    cut = np.nonzero(np.diff(samples) != 1)[0]
    starts = np.r_[0, cut + 1]
    stops = np.r_[cut, len(samples) - 1]
    return [[int(samples[a]), int(samples[b])] for a, b in zip(starts, stops)]


def run(args) -> int:
    prm = P.load(args.params)
    cfg = config_from(prm)
    log.info("dataset params: %s", cfg)
    df, info = frames_table.read(args.frames)
    fps = float(info.get("fps") or 4.0)
    sig = signals(df, cfg.highest_note, args.frames)
    lost = df[frames_table.columns("lost")].to_numpy(bool).any(1)
    bad = lost | (df[frames_table.columns("edge")].to_numpy(bool).any(1) if cfg.drop_edge else False)
    sample = df["sample"].to_numpy(np.int64)
    if (np.diff(sample) <= 0).any():
        r = int(np.argmax(np.diff(sample) <= 0)) + 1
        raise DataError(args.frames, "samples are not in increasing order", row=r, column="sample")
    k, why = pair_index(sample, df["time"].to_numpy(np.float64), bad, fps)
    if cfg.drop_edge:
        why["dropped_lost_or_edge"] = why.pop("dropped_lost")
    if len(k) < 2:
        raise DataError(args.frames, f"only {len(k)} pairs of consecutive, tracked samples")
    y = pairs(sig, k)
    norm = Normalisation.fit(y)
    yn = norm.normalise(y)
    train_pos, test_pos = split(sample[k], cfg.test_fraction, cfg.blocks, cfg.gap)
    train_pos, val_pos = carve_validation(sample[k], train_pos, cfg.validation_fraction, cfg.blocks, cfg.gap,
                                          cfg.validation_position)
    case_names = list(cfg.cases) if cfg.cases is not None else prm.train_cases
    cases = {name: prm.case_masks[name] for name in case_names}
    inputs, targets, names = augment(yn[train_pos], cases)

    test_samples = sample[k][test_pos]
    val_samples = sample[k][val_pos]
    summary = {
        "pairs": why, "train_pairs": int(len(train_pos)), "validation_pairs": int(len(val_pos)),
        "test_pairs": int(len(test_pos)),
        "dropped_for_split_gaps": int(len(k) - len(train_pos) - len(val_pos) - len(test_pos)),
        "train_rows": int(len(inputs)), "cases": case_names,
        "test_runs": runs(test_samples), "validation_runs": runs(val_samples), "train_runs": runs(sample[k][train_pos]),
        "highest_note": cfg.highest_note, "fps": fps, "frames": str(args.frames),
        "config": {**cfg.__dict__, "cases": case_names},
    }
    out = Path(args.out_dir)
    # computed in full above; written last, each file atomically
    tables.write_augmented(out / "train.parquet", inputs, targets, names, source=str(args.frames),
                           samples=int(len(train_pos)), augmentation=case_names)
    row_is = "sample number; consecutive numbers are a contiguous run"
    tables.write_complete(out / "validation.parquet", yn[val_pos], row_numbers=val_samples, sequential=True,
                          source=str(args.frames), row_is=row_is, runs=summary["validation_runs"], split="validation")
    tables.write_complete(out / "test.parquet", yn[test_pos], row_numbers=test_samples, sequential=True,
                          source=str(args.frames), row_is=row_is, runs=summary["test_runs"])
    norm_dict = norm.to_dict()
    norm_dict["metadata"] = {"sound": f"-1 silent, else MIDI note / {cfg.highest_note}",
                             "highest_note": cfg.highest_note, "touch": "-1 no contact, 1 contact",
                             "fitted_on": "every kept pair (train, validation and test)", "dataset": summary}
    write_json(out / "normalisation.json", norm_dict)
    log.info("pairs: %d candidates, %d kept, %d dropped across a gap, %d with a lost frame",
             why["candidates"], why["kept"], why["dropped_gap"], why.get("dropped_lost", why.get("dropped_lost_or_edge")))
    log.info("split: %d train pairs x %d cases = %d rows; %d validation pairs in %d runs; %d test pairs in %d runs; "
             "%d dropped at the split gaps", len(train_pos), len(cases), len(inputs), len(val_pos),
             len(summary["validation_runs"]), len(test_pos), len(summary["test_runs"]), summary["dropped_for_split_gaps"])
    return 0
