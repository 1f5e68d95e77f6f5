"""`compare`: the paper's Table 4 for any set of models: forward / inverse / imitation, each
median [Q1; Q3] MSE% over seeds, read from the metrics JSON that `evaluate` writes for each
model, with the paper's numbers beside its six rows. Writes a markdown table, a JSON and the
chart (matplotlib; SVG or PNG by the file's suffix: the report's figure is the same chart).

    python -m pipeline compare --model mvae=reports/metrics.json --model vae=runs/vae/reports/metrics.json \
        --out reports/comparison.md --json reports/comparison.json --chart reports/comparison.svg

A label that names one of the paper's rows (mvae, vae, vae_aug, droniou, droniou_aug, ffnets)
gets that row's numbers; ``--paper-row label=row`` maps any other label to one (or ``none``).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from pipeline import paper
from pipeline.errors import DataError, PipelineError
from pipeline.metrics import summarise
from pipeline.io import read_json, save_figure, write_json, write_text

CASES = ("forward_model", "inverse_model", "imitation")
CASE_LABELS = {"forward_model": "forward", "inverse_model": "inverse", "imitation": "imitation"}

# Table 4 of the paper: median, Q1, Q3 (MSE%) over 10 trainings, and the methods its rows name
PAPER = paper.TABLE4
PAPER_NAMES = paper.TABLE4_NAMES

log = logging.getLogger(__name__)


def add_arguments(parser) -> None:
    parser.add_argument("--model", action="append", required=True, metavar="LABEL=METRICS_JSON",
                        help="a model's metrics.json from `evaluate`, under a label (repeat; table order)")
    parser.add_argument("--paper-row", action="append", default=[], metavar="LABEL=ROW",
                        help=f"compare LABEL with the paper's row ROW ({', '.join(PAPER)} or none)")
    parser.add_argument("--rows", default="auto", help="which scored row set of the metrics files (evaluate's key); "
                                                       "auto: the set the first file names under 'scored' (evaluate --rows), else a "
                                                       "test file's window, else the validation, else all")
    parser.add_argument("--title", default="Comparison with other methods (paper, Table 4)", help="the table's title")
    parser.add_argument("--out", default="reports/comparison.md", help="the table (markdown)")
    parser.add_argument("--json", default="reports/comparison.json", help="the table's cells (JSON)")
    parser.add_argument("--chart", default="reports/comparison.svg",
                        help="the chart, SVG or PNG by its suffix ('' for none)")


def _pairs(items: list[str], what: str) -> list[tuple[str, str]]:
    out = []
    for item in items:
        label, sep, value = item.partition("=")
        if not sep or not label or not value:
            raise PipelineError(f"{what}: expected LABEL=VALUE, got {item!r}")
        out.append((label, value))
    return out


def _train_seconds(metrics: dict, metrics_path: Path) -> list[float]:
    """Training time of each seed, from the checkpoints the metrics name, where they can be found
    (paths as `evaluate` saw them: relative to its working folder, the metrics' folder's parent)."""
    import torch

    seconds = []
    for ckpt in metrics.get("checkpoints", []):
        if not isinstance(ckpt, str):
            continue
        for path in (Path(ckpt), metrics_path.parent.parent / ckpt):
            if path.is_file():
                try:
                    payload = torch.load(path, map_location="cpu", weights_only=True)
                    seconds.append(float(payload["train_seconds"]))
                except Exception:
                    pass
                break
    return seconds


AUTO_ORDER = "the file's `scored` set, else a test file's window (rows_<a>_<b>), else validation, else all"


def row_set(path, sets: dict, rows: str, scored: str | None = None) -> str:
    """The row set of ``scores`` to read: ``rows``, or with ``auto`` the one the file names under
    ``scored`` (``evaluate --rows``: what the headline, summary and report read), else the first
    of AUTO_ORDER the file has; a file without it is a DataError naming the file and the key."""
    if rows != "auto":
        if rows not in sets:
            raise DataError(path, f"no row set {rows!r} under 'scores'; the file has {sorted(sets)}", column=f"scores/{rows}")
        return rows
    named = scored if isinstance(scored, str) and scored in sets else None  # evaluate --rows, as every reader
    chosen = named or next((k for k in sets if k.startswith("rows_")), None)
    chosen = chosen or next((k for k in ("validation", "all") if k in sets), None)
    if chosen is None:
        raise DataError(path, f"no row set to score under 'scores' (expected {AUTO_ORDER}); the file has {sorted(sets)}",
                        column="scores")
    return chosen


def _per_seed(path, block, rows: str, case: str) -> list[float]:
    where = f"scores/{rows}/per_seed/{case}"
    per_seed = block.get("per_seed") if isinstance(block, dict) else None
    if not isinstance(per_seed, dict) or case not in per_seed:
        raise DataError(path, f"no per-seed scores for {case!r} (expected a list of numbers at '{where}')", column=where)
    values = per_seed[case]
    if (not isinstance(values, list) or not values
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in values)):
        raise DataError(path, f"'{where}' is {json.dumps(values)[:60]}, expected a non-empty list of finite numbers "
                              "(one MSE% per seed)", column=where)
    return [float(v) for v in values]


def model_row(label: str, path, rows: str, paper_row: str | None) -> dict:
    path = Path(path)
    if not path.exists():
        raise DataError(path, "no such metrics file")
    metrics = read_json(path, dict, "metrics file of `evaluate`")  # missing, a folder, not JSON, not an object
    sets = metrics.get("scores", {})
    if not isinstance(sets, dict):
        raise DataError(path, f"'scores' is {type(sets).__name__}, expected an object of row sets (evaluate's metrics)",
                        column="scores")
    rows = row_set(path, sets, rows, metrics.get("scored"))
    block = sets[rows]
    per_seed = {case: _per_seed(path, block, rows, case) for case in CASES}
    seeds = metrics.get("seeds", [])
    if not isinstance(seeds, list):
        raise DataError(path, f"'seeds' is {type(seeds).__name__}, expected a list", column="seeds")
    if not isinstance(metrics.get("checkpoints", []), list):
        raise DataError(path, "'checkpoints' is not a list", column="checkpoints")
    seconds = _train_seconds(metrics, path)
    n_rows = block.get("rows")
    return {
        "label": label, "metrics": str(path), "seeds": seeds, "row_set": rows,
        "rows": n_rows if isinstance(n_rows, int) and not isinstance(n_rows, bool) else None,
        "scores": {c: summarise(v) for c, v in per_seed.items()}, "per_seed": per_seed,
        "paper_row": paper_row,
        "paper": ({c: dict(zip(("median", "q1", "q3"), PAPER[paper_row][c])) for c in CASES}
                  if paper_row else None),
        "train_seconds": ({"median": float(np.median(seconds)), "n": len(seconds)} if seconds else None),
    }


def build(models: list[tuple[str, str]], paper_rows: dict[str, str] | None = None, rows: str = "all",
          title: str = "Comparison") -> dict:
    """The table's cells. Every model is scored on the same row set: ``rows``, or with ``auto``
    the one the first file has by AUTO_ORDER (named in the table); a file without it, or
    whose ``auto`` choice differs, is a DataError naming it."""
    paper_rows = paper_rows or {}
    for label, row in paper_rows.items():
        if row != "none" and row not in PAPER:
            raise PipelineError(f"--paper-row {label}={row}: expected one of {sorted(PAPER)} or none")
    out = []
    for label, path in models:
        row = paper_rows.get(label, label if label in PAPER else None)
        m = model_row(label, path, rows if not out else out[0]["row_set"], None if row == "none" else row)
        out.append(m)
    chosen = out[0]["row_set"]
    note = None
    if chosen != "all":
        note = (f"scored on the row set '{chosen}'" + (f" ({AUTO_ORDER}; the files have no 'all')" if rows == "auto" else ""))
        log.warning("compare: %s", note)
    return {"title": title, "rows": chosen, "rows_requested": rows, "rows_note": note, "cases": list(CASES),
            "unit": "MSE%", "models": out}


def fmt(s: dict | None) -> str:
    if s is None:
        return "-"
    if s.get("n", 2) == 1:
        return f"{s['median']:.2f}"
    return f"{s['median']:.2f} [{s['q1']:.2f}; {s['q3']:.2f}]"


def markdown(result: dict) -> str:
    models = result["models"]
    best = {c: min(m["scores"][c]["median"] for m in models) for c in CASES}
    head = "| model | seeds | " + " | ".join(f"{CASE_LABELS[c]} (ours) | {CASE_LABELS[c]} (paper)" for c in CASES) \
        + " | train s / seed |"
    lines = [f"# {result['title']}", "",
             f"MSE% = mean squared error on the [-1, 1] scale / 4 x 100; median [Q1; Q3] over seeds; "
             f"rows scored: {result['rows']} ({models[0]['rows']} rows)"
             + (f"; {result['rows_note']}" if result.get("rows_note") else "") + ". Forward: input previous_only, "
             "scored on q_t v_t p_t s_t; inverse: input vision_only, scored on u_t; imitation: input "
             "imitation, scored on q_t v_t p_t s_t. Bold: the lowest median of ours in a column.", "",
             head, "|---|---|" + "---|---|" * len(CASES) + "---|"]
    for m in models:
        cells = []
        for c in CASES:
            ours = fmt(m["scores"][c])
            if m["scores"][c]["median"] == best[c]:
                ours = f"**{ours}**"
            cells += [ours, fmt(m["paper"][c]) if m["paper"] else "-"]
        secs = f"{m['train_seconds']['median']:.0f}" if m["train_seconds"] else "-"
        name = m["label"] + (f" ({PAPER_NAMES[m['paper_row']]})" if m["paper_row"] else "")
        lines.append(f"| {name} | {len(m['seeds'])} | " + " | ".join(cells) + f" | {secs} |")
    lines += ["", "Paper: Zambelli, Cully, Demiris, RAS 2019, Table 4 (10 trainings each)."
              " Train seconds: median over seeds of each checkpoint's training time.", ""]
    return "\n".join(lines)


# the chart's SVG the same bytes for the same numbers (fixed element ids, no date), its text as text
SVG_RC = {"svg.hashsalt": "pipeline.evaluation.compare", "svg.fonttype": "none"}


def chart(path, result: dict, dpi: int = 110, min_seeds: int = 5) -> Path:
    """The paper's comparison chart (its Fig. 11), as PNG or SVG by the path's suffix: per case,
    a point per model at its median MSE% with whiskers Q1-Q3 (only from ``min_seeds`` seeds or
    more), the paper's median as a red diamond with its Q1-Q3; log axis, no bars (a bar length
    means nothing on a log axis)."""
    import matplotlib

    fig = chart_figure(result, min_seeds)
    extra = {"metadata": {"Date": None}} if Path(path).suffix.lower() == ".svg" else {}
    with matplotlib.rc_context(SVG_RC):
        return save_figure(fig, path, dpi, **extra)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def chart_limits(models: list[dict]) -> tuple[float, float]:
    """The log axis' decades around every median and quartile, ours and the paper's."""
    values = [m["scores"][c][k] for m in models for c in CASES for k in ("q1", "median", "q3")]
    values += [m["paper"][c][k] for m in models if m.get("paper") for c in CASES for k in ("q1", "median", "q3")]
    values = [v for v in values if v > 0]
    lo = 10.0 ** np.floor(np.log10(min(values))) if values else 1e-2
    hi = 10.0 ** np.ceil(np.log10(max(values))) if values else 1e2
    return lo, hi


def chart_figure(result: dict, min_seeds: int = 5):
    """The chart's matplotlib figure: a panel per case, a row per model (the first on top)."""
    import matplotlib.ticker

    plt = _pyplot()
    models = result["models"]
    fig, axes = plt.subplots(1, len(CASES), figsize=(4.2 * len(CASES), 0.45 * len(models) + 1.8), sharey=True)
    lo, hi = chart_limits(models)
    for ax, c in zip(axes, CASES):
        _chart_panel(ax, models, c, min_seeds)
        ax.set_xscale("log")
        ax.set_xlim(lo, hi)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(axis="x", color="0.9")
        ax.set_title(CASE_LABELS[c], fontsize=10)
        ax.set_xlabel("MSE% (log axis)", fontsize=8)
        ax.tick_params(labelsize=8)
    axes[0].set_yticks(np.arange(len(models)), [f"{m['label']} ({_seeds(len(m.get('seeds', [])))})" for m in models])
    axes[0].set_ylim(len(models) - 0.5, -0.5)  # the first model on top
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[1:]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=len(labels), frameon=False)
    fig.suptitle(f"{result.get('title', 'Comparison')}: models {', '.join(m['label'] for m in models)}", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    return fig


def _seeds(n: int) -> str:
    """'1 seed', '2 seeds'."""
    return f"{n} seed" + ("" if n == 1 else "s")


def _chart_panel(ax, models: list[dict], case: str, min_seeds: int) -> None:
    """One case: per model our median (whiskers from ``min_seeds`` seeds) and the paper's."""
    for i, m in enumerate(models):
        sc = m["scores"][case]
        whisk = sc.get("n", 0) >= min_seeds
        ax.errorbar([sc["median"]], [i - 0.12],
                    xerr=[[sc["median"] - sc["q1"]], [sc["q3"] - sc["median"]]] if whisk else None,
                    fmt="o", color="tab:blue", ecolor="black", capsize=3, ms=5,
                    label="ours: median" + (" [Q1; Q3]" if whisk else "") if i == 0 else None)
        seeds = "" if whisk else (f" ({_seeds(sc['n'])})" if "n" in sc else " (? seeds)")
        ax.text(max(sc["q3"] if whisk else sc["median"], sc["median"]) * 1.15, i - 0.12, f"{sc['median']:.2f}" + seeds,
                fontsize=6.5, va="center")
        p = (m.get("paper") or {}).get(case)
        if p:
            ax.errorbar([p["median"]], [i + 0.18], xerr=[[p["median"] - p["q1"]], [p["q3"] - p["median"]]],
                        fmt="D", color="tab:red", ecolor="tab:red", capsize=2, ms=4,
                        label="paper: median [Q1; Q3]" if not any((mm.get("paper") or {}).get(case)
                                                                  for mm in models[:i]) else None)


def run(args) -> int:
    models = _pairs(args.model, "--model")
    result = build(models, dict(_pairs(args.paper_row, "--paper-row")), args.rows, args.title)
    table = markdown(result)
    write_text(args.out, table)
    write_json(args.json, result)
    if args.chart:
        chart(args.chart, result)
    print(table)
    return 0


if __name__ == "__main__":  # until `compare` is registered in pipeline/cli.py
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog="python -m pipeline.evaluation.compare", description=__doc__.splitlines()[0])
    add_arguments(parser)
    try:
        sys.exit(run(parser.parse_args()))
    except PipelineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
