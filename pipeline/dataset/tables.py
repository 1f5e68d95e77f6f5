"""Parquet tables in the layout's column names.

- complete table (test sets, sequential files): one column per channel (``q_t.elbow`` ...),
  plus ``row`` (the row number in its source);
- augmented table (training sets): ``case``, then ``input.<channel>`` and ``target.<channel>``.

The schema's metadata (key ``pipeline``) says which kind a file is and whether its rows are
sequential in time.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from pipeline import layout
from pipeline.errors import DataError
from pipeline.io import atomic_path

INPUT = [f"input.{c}" for c in layout.CHANNELS]
TARGET = [f"target.{c}" for c in layout.CHANNELS]


def write_table(path, df: pd.DataFrame, meta: dict) -> None:
    """A parquet file with ``meta`` in its schema's metadata (key ``pipeline``), atomically."""
    table = pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"pipeline": json.dumps(meta).encode()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def read_table(path, columns: list[str], kind: str) -> tuple[pd.DataFrame, dict]:
    """(the given columns, the ``pipeline`` metadata); a missing column or a file that is not
    parquet is a DataError naming it."""
    path = Path(path)
    try:
        pf = pq.ParquetFile(path)
    except FileNotFoundError:
        raise DataError(path, "no such file") from None
    except Exception as exc:
        raise DataError(path, f"not a readable parquet file ({exc})") from None
    names = set(pf.schema_arrow.names)
    missing = [c for c in columns if c not in names]
    if missing:
        raise DataError(path, f"missing column '{missing[0]}' ({len(missing)} of the {kind} table's "
                              f"columns are missing)", column=missing[0])
    raw = (pf.schema_arrow.metadata or {}).get(b"pipeline")
    meta = json.loads(raw) if raw else {}
    return pf.read(columns=columns).to_pandas(), meta


def _read(path, columns: list[str], kind: str) -> tuple[pd.DataFrame, dict]:
    df, meta = read_table(path, columns, kind)
    values = df[[c for c in columns if c not in ("case", "row")]].to_numpy(dtype=np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise DataError(path, "value is not finite", row=int(r), column=[x for x in columns if x not in ("case", "row")][c])
    return df, meta


def write_complete(path, rows: np.ndarray, row_numbers=None, sequential: bool = False, **meta) -> None:
    rows = np.asarray(rows, dtype=np.float32)
    df = pd.DataFrame(rows, columns=list(layout.CHANNELS))
    df.insert(0, "row", np.arange(len(rows)) if row_numbers is None else np.asarray(row_numbers))
    write_table(path, df, {"kind": "complete", "sequential": bool(sequential), **meta})


def read_complete(path) -> tuple[np.ndarray, np.ndarray, dict]:
    """(rows N x 28 float32, row numbers, metadata)."""
    df, meta = _read(path, ["row", *layout.CHANNELS], "complete")
    rows = df[list(layout.CHANNELS)].to_numpy(dtype=np.float32)
    if (np.abs(rows) > 1 + 1e-6).any():
        r, c = np.argwhere(np.abs(rows) > 1 + 1e-6)[0]
        raise DataError(path, f"value {rows[r, c]:.6g} outside [-1, 1] in a complete table",
                        row=int(r), column=layout.CHANNELS[c])
    return rows, df["row"].to_numpy(), meta


def write_augmented(path, inputs: np.ndarray, targets: np.ndarray, cases, **meta) -> None:
    df = pd.concat([
        pd.DataFrame({"case": pd.Series(list(cases), dtype="string")}),
        pd.DataFrame(np.asarray(inputs, dtype=np.float32), columns=INPUT),
        pd.DataFrame(np.asarray(targets, dtype=np.float32), columns=TARGET),
    ], axis=1)
    write_table(path, df, {"kind": "augmented", **meta})


def read_augmented(path) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """(inputs N x 28, targets N x 28, case names, metadata)."""
    df, meta = _read(path, ["case", *INPUT, *TARGET], "augmented")
    return (df[INPUT].to_numpy(dtype=np.float32), df[TARGET].to_numpy(dtype=np.float32),
            df["case"].to_numpy(dtype=object), meta)
