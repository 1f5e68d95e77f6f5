"""`experiments`: `dvc exp show`, readable: one row per commit and experiment, the params that
differ between the rows and the headline metrics only (``metrics/headline.json``).

`dvc exp show` prints every param and metric of every pipeline (hundreds of columns), and its
``--keep`` matches a column from its start (``params.yaml:cases...``). This reads
``dvc exp show --json`` and keeps: the experiment's name and commit, every param whose value
is not the same in all rows, and the headline values whose key matches ``--metrics`` (a
regular expression searched anywhere in the dotted key; ranges over seeds are left out
unless ``--ranges``).
"""

from __future__ import annotations

import json
import logging
import re
import shutil
import subprocess

from pipeline.errors import DataError, PipelineError

log = logging.getLogger(__name__)
HEADLINE = "metrics/headline.json"
# the headline's model cells (pipeline/headline.py): not the model-free baselines, the same in every row
DEFAULT_METRICS = (r"^(cells|prediction_one_step|prediction_multi_step|prediction_others|closed_loop)\."
                   r"(?!(.*\.)?(hold|constant_velocity)$)|^tracking\.median_px")


def add_arguments(parser) -> None:
    parser.add_argument("--metrics", default=DEFAULT_METRICS,
                        help="regular expression: headline keys shown (searched in the dotted key, e.g. 'closed_loop'); "
                             "default: the model's cells and the tracker's median")
    parser.add_argument("--ranges", action="store_true", help="also the min and max over seeds (range.*)")
    parser.add_argument("--file", default=HEADLINE, help="the headline metrics file (dvc.yaml's metrics:)")
    parser.add_argument("--all-commits", action="store_true", help="experiments of every commit, not only HEAD's")
    parser.add_argument("--json", dest="json_in", help="read this `dvc exp show --json` output instead of running dvc")


def flatten(d, prefix: str = "") -> dict:
    out = {}
    for k, v in (d or {}).items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, f"{key}."))
        else:
            out[key] = v
    return out


def rows_of(shown: list) -> list[dict]:
    """(name, rev, params, metrics) per commit and per experiment of `dvc exp show --json`."""
    out = []

    def add(entry, name):
        data = entry.get("data") or {}
        params = {}
        for file, block in (data.get("params") or {}).items():
            for k, v in flatten((block or {}).get("data")).items():
                params[k if file == "params.yaml" else f"{file}:{k}"] = v
        metrics = {}
        for file, block in (data.get("metrics") or {}).items():
            metrics[file] = flatten((block or {}).get("data"))
        rev = entry.get("rev") or ""
        out.append({"name": name, "rev": rev[:7] if re.fullmatch(r"[0-9a-f]{40}", rev) else rev, "params": params, "metrics": metrics,
                    "error": (entry.get("error") or {}).get("msg")})

    for commit in shown:
        add(commit, commit.get("name") or commit.get("rev", ""))
        for exp in commit.get("experiments") or []:
            for rev in exp.get("revs") or []:
                add(rev, rev.get("name") or exp.get("name") or rev.get("rev", "")[:7])
    return out


def table(rows: list[dict], file: str, pattern: str, ranges: bool) -> tuple[list[str], list[list[str]]]:
    """(header, cells): the params that differ between rows, then the headline values asked."""
    rx = re.compile(pattern)
    keys = sorted({k for r in rows for k in r["params"]})
    changed = [k for k in keys if len({json.dumps(r["params"].get(k), sort_keys=True) for r in rows}) > 1]
    mkeys = []
    for r in rows:
        for k in r["metrics"].get(file, {}):
            if k not in mkeys and rx.search(k) and (ranges or not k.startswith("range.")):
                mkeys.append(k)
    header = ["experiment", "rev", *changed, *mkeys]
    cells = []
    for r in rows:
        m = r["metrics"].get(file, {})
        fmt = lambda v: "-" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))  # noqa: E731
        cells.append([r["name"], r["rev"], *[fmt(r["params"].get(k)) for k in changed], *[fmt(m.get(k)) for k in mkeys]])
    return header, cells


def markdown(header, cells) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c) + " |" for c in cells]
    return "\n".join(lines)


def shown(args) -> list:
    if args.json_in:
        from pipeline.io import read_json

        data = read_json(args.json_in, list, "dvc exp show --json output")
        return data
    dvc = shutil.which("dvc")
    if dvc is None:
        raise PipelineError("dvc not found on the PATH: activate the project's virtual environment")
    cmd = [dvc, "exp", "show", "--json", *(["--all-commits"] if args.all_commits else [])]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise PipelineError(f"`{' '.join(cmd[1:])}` failed: {res.stderr.strip().splitlines()[-1:] or res.returncode}")
    try:
        return json.loads(res.stdout)
    except json.JSONDecodeError as exc:
        raise DataError("dvc exp show --json", f"not JSON ({exc})") from None


def run(args) -> int:
    try:
        re.compile(args.metrics)
    except re.error as exc:
        raise DataError("--metrics", f"not a regular expression ({exc})") from None
    rows = rows_of(shown(args))
    for r in rows:
        if r["error"]:
            log.warning("%s: %s", r["name"], r["error"])
    header, cells = table([r for r in rows if not r["error"]], args.file, args.metrics, args.ranges)
    print(markdown(header, cells))
    log.info("%d row(s), %d column(s)", len(cells), len(header))
    return 0
