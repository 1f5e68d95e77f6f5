"""Readers of every table and metrics file the recordings, figures and page use: the one place
that knows the other stages' column names. A missing file or column is a DataError naming it.

Column names are derived from ``pipeline.layout``:

- prediction tables (``predict``): ``source``, ``sample``, [``start``, ``step``],
  ``true.<v>``, ``mean.<v>``, ``std.<v>`` for <v> in x_L y_L x_R y_R (px);
- imitation trajectories (``imitate``): ``target``, ``controller``, ``step``, ``time``,
  ``target.v.<v>``, ``v.<v>``, ``v_true.<v>`` (px), ``q.<joint>`` (deg), ``u.<joint>`` (deg/s),
  ``status``; notes: ``target``, ``controller``, ``time``, ``note``, ``velocity``;
- frames (``track``): ``sample``, ``v.<v>``, ``v_true.<v>`` (px).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq

from pipeline import layout
from pipeline.dataset.tables import TRAJECTORY, read_table
from pipeline.errors import DataError
from pipeline.io import field as get  # noqa: F401 (the readers' lookup, used as I.get)
from pipeline.io import read_json

V = layout.SIGNALS["v"][0]  # x_L, y_L, x_R, y_R
EYES = layout.EYE_VISION  # eye (L, R) -> its (x, y) v channels
EYE_NAMES = {side: eye for eye, side in layout.SIDE.items()}  # L -> left

PREDICTION_ONE = ["source", "sample", *[f"{k}.{v}" for k in ("true", "mean", "std") for v in V]]
PREDICTION_MULTI = [*PREDICTION_ONE, "start", "step"]
IMITATION = TRAJECTORY
NOTES = ["target", "controller", "time", "note", "velocity"]
FRAMES = ["sample", *[f"v.{v}" for v in V], *[f"v_true.{v}" for v in V]]

# The imitation controllers as `imitate` names them (pipeline/control/imitate.py) -> (RGB, label),
# for the figures, the recordings and the page: the model in the loop; the paper's baseline, the
# iCub Cartesian controller placing its end-effector (palm) frame at the triangulated target; and
# the oracle reference that places the hand-mesh centre, the tracked point (docs/imitation.md).
CONTROLLERS = {
    "model": ((44, 160, 44), "model (MVAE loop)"),
    "cartesian": ((230, 171, 2), "Cartesian (end-effector)"),
    "cartesian_hand_centre": ((148, 103, 189), "oracle: Cartesian on the hand centre"),
    "memory": ((23, 190, 207), "memory: the babbled posture recalled for the target (no model)"),
}
OTHER_CONTROLLER = (140, 86, 75)  # any other controller: its own name, in brown
REFERENCES = ("cartesian_hand_centre",)  # drawn dashed: a reference, not a contender


def controller_colour(name) -> tuple[int, int, int]:
    return CONTROLLERS.get(str(name), (OTHER_CONTROLLER, ""))[0]


def controller_label(name) -> str:
    """The readable name of an imitation controller (its own name if it is not a known one)."""
    return CONTROLLERS.get(str(name), (None, str(name)))[1]


def _read(path, columns, kind) -> pd.DataFrame:
    df, _ = read_table(path, columns, kind)
    return df


def prediction_one_step(path) -> pd.DataFrame:
    return _read(path, PREDICTION_ONE, "one-step prediction")


def prediction_multi_step(path) -> pd.DataFrame:
    return _read(path, PREDICTION_MULTI, "multi-step prediction")


def _first_repetition(path, columns, kind) -> pd.DataFrame:
    """The table's rows of its first repetition (``seed`` column, when it has one: imitate runs
    one repetition per seed; the figures and recordings draw the first, the metrics hold all)."""
    df, meta = read_table(path, columns, kind)
    if "seed" not in pq.read_schema(path).names:  # a table of one repetition, without the column
        return df
    seeds = pd.read_parquet(path, columns=["seed"])["seed"].astype(str)
    first = str((meta.get("seeds") or [seeds.iloc[0] if len(seeds) else None])[0])
    return df[(seeds == first).to_numpy()].reset_index(drop=True)


def imitation(path) -> pd.DataFrame:
    return _first_repetition(path, IMITATION, "imitation trajectories")


def notes(path) -> pd.DataFrame:
    return _first_repetition(path, NOTES, "imitation notes")


def frames(path) -> pd.DataFrame:
    return _read(path, FRAMES, "frames")


def frames_info(path) -> dict | None:
    """The frames table's own info (``frames.info``: the tracker's noise, the hand-centre
    model...), from its parquet metadata alone; None where the table or its info is absent."""
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        raw = (pq.read_schema(path).metadata or {}).get(b"pipeline")
        info = json.loads(raw) if raw else None
    except (OSError, ValueError, pa.ArrowException):
        return None
    return info if isinstance(info, dict) else None


def metrics(path) -> dict:
    return read_json(path, dict, "metrics file")  # missing, a folder, not UTF-8, not JSON, not an object


def optional(path, reader, why: str):
    """(value, None) or (None, reason) when the file does not exist; a file that exists but
    does not fit is still an error."""
    if path is None:
        return None, f"no input given ({why})"
    if not Path(path).exists():
        return None, f"`{path}` does not exist ({why})"
    return reader(path), None


def dvclive_curves(folder) -> dict[str, pd.DataFrame]:
    """Every ``plots/metrics/**/<name>.tsv`` of a dvclive folder: name -> (step, name)."""
    folder = Path(folder)
    files = sorted((folder / "plots" / "metrics").rglob("*.tsv"))
    if not files:
        raise DataError(folder, "no plots/metrics/**/*.tsv: not a dvclive folder")
    out = {}
    for f in files:
        try:
            d = pd.read_csv(f, sep="\t")
        except Exception as exc:
            raise DataError(f, f"not a readable TSV ({exc})") from None
        name = f.stem
        if "step" not in d.columns or name not in d.columns:
            raise DataError(f, f"expected columns 'step' and '{name}'", column=name)
        out[name] = d
    return out
