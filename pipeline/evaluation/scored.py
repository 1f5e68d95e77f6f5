"""The row set of an `evaluate` metrics file that every reader scores.

`evaluate` writes, beside its row sets (``scores.all`` and, on a sequential test file, the
window ``scores.rows_<a>_<b>``), the name of the one every reader scores: ``scored`` (its
``--rows`` option: ``all``, or ``window``). The headline, the summary, the report and
`compare` read that one, so that one cell has one value wherever it stands.
"""

from __future__ import annotations

from pipeline.errors import DataError

ROWS = ("all", "window")  # evaluate --rows


def scored_set(sets, rows: str) -> str:
    """The scored set's name among ``sets`` for ``--rows``: the window's when asked and the
    file has one (a sequential test file), else all."""
    if rows == "window":
        return next((k for k in sets if k.startswith("rows_")), "all")
    return "all"


def scored_rows(doc: dict, src) -> str:
    """The row set of an `evaluate` metrics file every reader scores: the one it names under
    ``scored``, else ``all`` (a file written before the key); a name that is no row set of the
    file is a DataError naming the file and the key."""
    sets = doc.get("scores") if isinstance(doc.get("scores"), dict) else {}
    name = doc.get("scored", "all")
    if not isinstance(name, str) or name not in sets:
        raise DataError(src, f"'scored' is {name!r}, not a row set under 'scores' ({sorted(sets)})", column="scored")
    return name
