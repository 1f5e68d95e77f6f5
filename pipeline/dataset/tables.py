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
from pipeline.io import atomic_path, check_input


def named(prefix: str, names) -> list[str]:
    """Column names ``<prefix>.<name>`` (``v.x_L``, ``q.elbow``, ``target.q_t.elbow``)."""
    return [f"{prefix}.{n}" for n in names]


INPUT = named("input", layout.CHANNELS)
TARGET = named("target", layout.CHANNELS)
# the imitation's trajectories (`imitate` writes them, the report reads them): one row per target,
# controller and step; v in px (target, tracked, true), q in deg, u in deg/s
TRAJECTORY = ["target", "controller", "step", "time", *named("target.v", layout.VISION), *named("v", layout.VISION),
              *named("v_true", layout.VISION), *named("q", layout.JOINTS), *named("u", layout.JOINTS), "status"]


NORMALISED = "normalised: [-1, 1] over the dataset's range; -2 = missing"


def features(df: pd.DataFrame, units: dict[str, str] | None = None) -> dict:
    """The table's features schema, in the spirit of LeRobot's ``meta/info.json`` (as the frames
    table's, pipeline.dataset.frames): a column ``<feature>.<axis>`` is one axis of a feature
    (``target.v.x_L``: axis ``x_L`` of ``target.v``), a column without a dot a scalar feature;
    per feature its dtype, shape, axis names, unit (``units``: feature -> unit) and columns."""
    units = units or {}
    grouped: dict[str, list[tuple[str | None, str]]] = {}
    for c in df.columns:
        feature, _, axis = c.rpartition(".")
        grouped.setdefault(feature or c, []).append((axis if feature else None, c))
    return {name: {"dtype": str(df[cols[0][1]].dtype), "shape": [len(cols)],
                   "names": None if cols[0][0] is None else [a for a, _ in cols],
                   "unit": units.get(name, ""), "columns": [c for _, c in cols]}
            for name, cols in grouped.items()}


def write_table(path, df: pd.DataFrame, meta: dict, units: dict[str, str] | None = None) -> None:
    """A parquet file with ``meta`` in its schema's metadata (key ``pipeline``), atomically; the
    metadata gets the table's features schema (``features``) unless ``meta`` brings its own."""
    if "features" not in meta:
        meta = {**meta, "features": features(df, units)}
    table = pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"pipeline": json.dumps(meta).encode()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


# what a column may hold: "float" (any number), "int" (integers), "bool", "string"
KINDS = {
    "float": (pa.types.is_floating, pa.types.is_integer),
    "int": (pa.types.is_integer,),
    "bool": (pa.types.is_boolean,),
    "string": (pa.types.is_string, pa.types.is_large_string, pa.types.is_dictionary),
}
_KIND_NAMES = {"float": "numbers", "int": "integers", "bool": "true/false values", "string": "text"}


def kind_of(dtype: str) -> str:
    """The kind of a numpy / schema dtype name ('float64' -> 'float', 'int64' -> 'int')."""
    if dtype.startswith("float"):
        return "float"
    if dtype.startswith(("int", "uint")):
        return "int"
    return {"bool": "bool", "string": "string", "str": "string"}[dtype]


def column_kinds(columns) -> dict[str, str]:
    """The kinds the schemas of this package give these columns: the layout's channels
    (bare, ``input.`` and ``target.``) are numbers, ``row`` integers, ``case`` text, and the
    frames table's columns (pipeline.dataset.frames.FEATURES) their feature's dtype."""
    from pipeline.dataset import frames

    known = {"row": "int", "case": "string"}
    for c in layout.CHANNELS:
        known[c] = known[f"input.{c}"] = known[f"target.{c}"] = "float"
    for name, (dtype, *_rest) in frames.FEATURES.items():
        for c in frames.columns(name):
            known[c] = kind_of(dtype)
    return {c: known[c] for c in columns if c in known}


def check_kinds(path, schema: pa.Schema, kinds: dict[str, str], table: str) -> None:
    """Each column of ``kinds`` holds its kind of value, else a DataError naming it."""
    for c, kind in kinds.items():
        if c not in schema.names:
            continue
        t = schema.field(c).type
        if not any(test(t) for test in KINDS[kind]):
            held = "text" if pa.types.is_string(t) or pa.types.is_large_string(t) else f"{t}"
            raise DataError(path, f"column '{c}' holds {held} values, expected {_KIND_NAMES[kind]} "
                                  f"(the {table} table's schema)", column=c)


def read_table(path, columns: list[str], kind: str, kinds: dict[str, str] | None = None) -> tuple[pd.DataFrame, dict]:
    """(the given columns, the ``pipeline`` metadata); a missing column, a column of the wrong
    kind (``kinds``, default: what this package's schemas say of the column's name, see
    column_kinds) or a file that is not parquet is a DataError naming it."""
    path = check_input(path, f"{kind} table (parquet)")
    try:
        pf = pq.ParquetFile(path)
    except Exception as exc:
        raise DataError(path, f"not a readable parquet file ({exc})") from None
    names = set(pf.schema_arrow.names)
    missing = [c for c in columns if c not in names]
    if missing:
        raise DataError(path, f"missing column '{missing[0]}' ({len(missing)} of the {kind} table's "
                              f"columns are missing)", column=missing[0])
    # every column this package's schemas know, read or not: a table that breaks its schema is bad
    check_kinds(path, pf.schema_arrow, column_kinds(pf.schema_arrow.names) if kinds is None else kinds, kind)
    raw = (pf.schema_arrow.metadata or {}).get(b"pipeline")
    try:
        meta = json.loads(raw) if raw else {}
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise DataError(path, "the schema's 'pipeline' metadata is not JSON") from None
    if not isinstance(meta, dict):
        raise DataError(path, "the schema's 'pipeline' metadata is not a JSON object")
    try:
        table = pf.read(columns=columns)
    except Exception as exc:
        raise DataError(path, f"not a readable parquet file ({exc})") from None
    for c in columns:
        if kinds is None and column_kinds([c]).get(c) in ("int", "bool", "string") and table.column(c).null_count:
            raise DataError(path, f"column '{c}' has {table.column(c).null_count} empty (null) values", column=c)
    try:
        df = table.to_pandas()
    except Exception as exc:  # the schema's pandas metadata damaged
        raise DataError(path, f"not a readable parquet file: its pandas metadata is damaged ({type(exc).__name__})") from None
    lost = [c for c in columns if c not in df.columns]
    if lost:
        raise DataError(path, f"not a readable parquet file: column '{lost[0]}' is in its schema but not in its data "
                              "(damaged metadata)", column=lost[0])
    return df, meta


def _read(path, columns: list[str], kind: str) -> tuple[pd.DataFrame, dict]:
    df, meta = read_table(path, columns, kind)
    if len(df) == 0:
        raise DataError(path, f"the {kind} table has no rows")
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
    write_table(path, df, {"kind": "complete", "sequential": bool(sequential), **meta},
                {b: NORMALISED for b in layout.BLOCKS})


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
    write_table(path, df, {"kind": "augmented", **meta},
                {f"{side}.{b}": NORMALISED for side in ("input", "target") for b in layout.BLOCKS})


def read_augmented(path) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """(inputs N x 28, targets N x 28, case names, metadata)."""
    df, meta = _read(path, ["case", *INPUT, *TARGET], "augmented")
    return (df[INPUT].to_numpy(dtype=np.float32), df[TARGET].to_numpy(dtype=np.float32),
            df["case"].to_numpy(dtype=object), meta)
