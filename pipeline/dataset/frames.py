"""frames.parquet: one row per sample of a recording, named columns in physical units.

The features schema is in the spirit of LeRobot's ``meta/info.json``: every feature (``q``,
``v``, ``v_true`` ...) has a dtype, a shape, names for its axes, a unit and the columns that
hold it; ``meta/stats.json`` holds min, max, mean, std and count per feature (NaNs, i.e. lost
frames, left out). Column names derive from the layout: ``q.shoulder_pitch``, ``v.x_L``,
``u.elbow``, ``p.touch``, ``s.sound``. The parquet schema carries the same info (key
``pipeline``), so a reader needs only the one file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pipeline import layout
from pipeline.errors import DataError
from pipeline.dataset import tables
from pipeline.io import write_json
from pipeline.layout import EYE_SIDES


# feature -> (dtype, axis names, unit, description); the column of axis n is "<feature>.<n>",
# a scalar feature (no axis names) is the one column "<feature>"
FEATURES: dict[str, tuple[str, tuple[str, ...], str, str]] = {
    "sample": ("int64", (), "", "sample number in the recording (k: t_k = k / fps)"),
    "time": ("float64", (), "s", "log time of the sample, simulated seconds from the start"),
    "cycle": ("int64", (), "", "babbling cycle the sample belongs to"),
    "phase": ("float64", (), "", "phase within the babbling cycle, 0-1"),
    "q": ("float64", layout.SIGNALS["q"][0], "deg", "joint positions (encoders)"),
    "v": ("float64", layout.SIGNALS["v"][0], "px", "hand in the eyes, tracked (NaN when lost)"),
    "v_true": ("float64", layout.SIGNALS["v"][0], "px", "hand-mesh centroid projected (ground truth; scoring only)"),
    "v_features": ("float64", layout.SIGNALS["v"][0], "px", "mean of the tracked corner features (the paper's point)"),
    "lost": ("bool", EYE_SIDES, "", "no hand found in that eye: its v is NaN"),
    "edge": ("bool", EYE_SIDES, "", "the hand blob touches the image border (partly out of view)"),
    "in_view": ("bool", EYE_SIDES, "", "ground truth: the hand centre projects inside the image"),
    "hand_pixels": ("int64", EYE_SIDES, "px", "hand pixels found by the tracker in its window"),
    "p": ("int64", layout.SIGNALS["p"][0], "binary", "touch: 1 when the mean taxel activation > threshold, else 0"),
    "touch_mean": ("float64", (), "", "mean of the 60 taxel activations (0-1)"),
    "s": ("int64", layout.SIGNALS["s"][0], "midi", "MIDI note sounding (the latest struck), -1 when silent"),
    "u": ("float64", layout.SIGNALS["u"][0], "deg/s", "joint velocity commands sent (u_t)"),
}


def columns(feature: str) -> list[str]:
    names = FEATURES[feature][1]
    return tables.named(feature, names) if names else [feature]


ALL_COLUMNS = [c for f in FEATURES for c in columns(f)]


def info(n_rows: int, fps: float, **extra) -> dict:
    feats = {name: {"dtype": dt, "shape": [max(len(names), 1)], "names": list(names) or None, "unit": unit,
                    "columns": columns(name), "description": desc}
             for name, (dt, names, unit, desc) in FEATURES.items()}
    return {"codebase": "pipeline.dataset.frames", "total_frames": int(n_rows), "fps": float(fps),
            "features": feats, **extra}


def stats(df: pd.DataFrame) -> dict:
    out = {}
    for name in FEATURES:
        a = df[columns(name)].to_numpy(dtype=np.float64)
        finite = np.isfinite(a)
        cnt = finite.sum(0)
        with np.errstate(invalid="ignore"):
            out[name] = {
                "min": [float(np.nanmin(c)) if n else None for c, n in zip(a.T, cnt)],
                "max": [float(np.nanmax(c)) if n else None for c, n in zip(a.T, cnt)],
                "mean": [float(np.nanmean(c)) if n else None for c, n in zip(a.T, cnt)],
                "std": [float(np.nanstd(c)) if n else None for c, n in zip(a.T, cnt)],
                "count": [int(n) for n in cnt],
            }
    return out


def to_frame(values: dict[str, np.ndarray]) -> pd.DataFrame:
    """values: feature -> N x len(names) (or N) array -> a DataFrame in the schema's dtypes."""
    data = {}
    for name, (dt, names, _, _) in FEATURES.items():
        a = np.asarray(values[name])
        a = a.reshape(len(a), -1)
        if a.shape[1] != max(len(names), 1):
            raise ValueError(f"feature {name}: {a.shape[1]} columns, expected {max(len(names), 1)}")
        for col, v in zip(columns(name), a.T):
            data[col] = v.astype(dt)
    return pd.DataFrame(data)


def write(path, meta_dir, df: pd.DataFrame, meta: dict) -> None:
    """frames.parquet, meta/info.json and meta/stats.json, each written atomically."""
    st = stats(df)
    tables.write_table(path, df, meta)
    meta_dir = Path(meta_dir)
    write_json(meta_dir / "info.json", meta)
    write_json(meta_dir / "stats.json", st)


def read(path) -> tuple[pd.DataFrame, dict]:
    """(frames, info); a missing column or a wrong kind of file is a DataError naming it."""
    df, meta = tables.read_table(path, ALL_COLUMNS, "frames")
    if len(df) == 0:
        raise DataError(path, "the frames table has no rows")
    for name in ("q", "u", "time", "sample"):  # never NaN; v is NaN exactly where lost
        a = df[columns(name)].to_numpy(dtype=np.float64)
        if not np.isfinite(a).all():
            r, c = np.argwhere(~np.isfinite(a))[0]
            raise DataError(path, "value is not finite", row=int(r), column=columns(name)[c])
    return df, meta
