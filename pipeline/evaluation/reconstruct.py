"""`reconstruct`: N x 28 rows in the layout (-2 = missing) -> mean and log-variance, from the
latent's mean (no sampling). Input: .npy, .csv, .parquet or .mat; output: .npz."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from pipeline import layout
from pipeline.dataset.matfile import check_rows, load_mat
from pipeline.errors import DataError
from pipeline.dataset.tables import check_kinds
from pipeline.io import atomic_path, check_input, check_output, read_text
from pipeline.models import load_checkpoint
from pipeline.models.inference import NumpyModel


def add_arguments(parser) -> None:
    parser.add_argument("--checkpoint", required=True, help="a model checkpoint (.pt)")
    parser.add_argument("--input", required=True, help=".npy, .csv, .parquet or .mat with N x 28 rows")
    parser.add_argument("--output", required=True, help="the .npz to write (mean, log_var)")
    parser.add_argument("--units", choices=("normalised", "physical"), default="normalised",
                        help="normalised: rows on the [-1, 1] scale, -2 = missing (the training tables'); physical: "
                             "degrees, pixels, deg/s, touch -1/1, MIDI note or -1, NaN = missing, turned to the model's "
                             "scale with --normalisation; the .npz then also holds mean_physical and std_physical")
    parser.add_argument("--normalisation", help="normalisation.json of the model's dataset (with --units physical)")


def load_rows(path) -> np.ndarray:
    """N x 28 float32 rows from any supported file, checked like the authors' format."""
    path = check_input(path, ".npy, .csv, .parquet or .mat file of N x 28 rows")
    if path.suffix.lower() == ".mat":
        mat = load_mat(path, complete=False)
        return mat.inputs if mat.paired else mat.targets
    x = read_numbers(path)
    check_rows(path, x, allow_missing=True)
    return x.astype(np.float32)


def physical_rows(path, norm) -> np.ndarray:
    """N x 28 rows in physical units (NaN = missing) -> the model's scale, -2 where missing."""
    path = check_input(path, ".npy, .csv or .parquet file of N x 28 rows in physical units")
    if path.suffix.lower() == ".mat":
        raise DataError(path, "a .mat file holds rows on the [-1, 1] scale: use --units normalised")
    x = read_numbers(path)
    if np.isinf(x).any():
        r, c = map(int, np.argwhere(np.isinf(x))[0])
        raise DataError(path, "an infinite value; expected numbers, NaN where missing", row=r, column=layout.CHANNELS[c])
    missing = np.isnan(x)
    with np.errstate(invalid="ignore"):
        scaled = norm.normalise(np.where(missing, 0.0, x))
    scaled[missing] = layout.MISSING
    return scaled.astype(np.float32)


def read_numbers(path) -> np.ndarray:
    """N x 28 float64 numbers from a .npy, .csv or .parquet file (the shape and dtype checked)."""
    ext = path.suffix.lower()
    if ext == ".npy":
        try:
            x = np.load(path, allow_pickle=False)
        except Exception as exc:
            raise DataError(path, f"not a readable .npy file ({exc})") from None
    elif ext == ".csv":
        x = _read_csv(path)
    elif ext == ".parquet":
        x = _read_parquet(path)
    else:
        raise DataError(path, f"unsupported extension '{ext}'; expected .npy, .csv, .parquet or .mat")
    if x.ndim != 2 or x.shape[1] != layout.DIM or len(x) == 0:
        raise DataError(path, f"shape {x.shape}; expected N x {layout.DIM} rows in the layout")
    if not np.issubdtype(x.dtype, np.number) or np.issubdtype(x.dtype, np.complexfloating):
        raise DataError(path, f"dtype {x.dtype} is not real numbers; expected N x {layout.DIM} numbers")
    return x.astype(np.float64)


def _read_csv(path: Path) -> np.ndarray:
    import pandas as pd

    text = read_text(path, "CSV file")  # a binary or UTF-16 file is a DataError here
    first = text.splitlines()[:1]
    has_header = bool(first) and any(c.strip() in layout.CHANNELS for c in first[0].split(","))
    try:
        df = pd.read_csv(io.StringIO(text), header=0 if has_header else None)
    except Exception as exc:
        raise DataError(path, f"not a readable CSV file ({exc})") from None
    if has_header:
        missing = [c for c in layout.CHANNELS if c not in df.columns]
        if missing:
            raise DataError(path, f"missing column '{missing[0]}'", column=missing[0])
        df = df[list(layout.CHANNELS)]
    if len(df) == 0:
        raise DataError(path, f"no rows; expected N x {layout.DIM} rows in the layout")
    for i, c in enumerate(df.columns):
        if not pd.api.types.is_numeric_dtype(df[c]):
            bad = pd.to_numeric(df[c], errors="coerce").isna() & df[c].notna()
            r = int(np.argmax(bad.to_numpy())) if bad.any() else 0
            raise DataError(path, f"non-numeric value {df[c].iloc[r]!r}: the layout's columns hold numbers",
                            row=r, column=c if has_header else f"{i} ({layout.CHANNELS[i % layout.DIM]})")
    return df.to_numpy(dtype=np.float64)


def _read_parquet(path: Path) -> np.ndarray:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:
        raise DataError(path, f"not a readable parquet file ({exc})") from None
    missing = [c for c in layout.CHANNELS if c not in table.column_names]
    if missing:
        raise DataError(path, f"missing column '{missing[0]}' (columns must be the layout's channel names)",
                        column=missing[0])
    check_kinds(path, table.schema, {c: "float" for c in layout.CHANNELS}, "reconstruct input")
    return table.select(list(layout.CHANNELS)).to_pandas().to_numpy(dtype=np.float64)


def run(args) -> int:
    out = check_output(args.output)
    if out.suffix != ".npz":
        raise DataError(out, "the output must end in .npz")
    norm = None
    if args.units == "physical":
        if not args.normalisation:
            raise DataError(args.input, "--units physical needs --normalisation (the model's normalisation.json)")
        from pipeline.dataset.normalisation import Normalisation

        norm = Normalisation.load(args.normalisation)
        rows = physical_rows(args.input, norm)
    else:
        rows = load_rows(args.input)
    model, _ = load_checkpoint(args.checkpoint)
    mean, log_var = NumpyModel(model)(rows)
    arrays = {"mean": mean.astype(np.float32), "log_var": log_var.astype(np.float32)}
    if norm is not None:
        arrays["mean_physical"] = norm.denormalise(mean.astype(np.float64))
        arrays["std_physical"] = np.exp(0.5 * log_var.astype(np.float64)) * norm.half_range
    with atomic_path(out) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
    print(f"wrote {out}: {', '.join(arrays)}, {len(rows)} x {layout.DIM}")
    return 0
