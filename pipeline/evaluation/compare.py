"""`compare`: the paper's Table 4 for any set of models: forward / inverse / imitation, each
median [Q1; Q3] MSE% over seeds, read from the metrics JSON that `evaluate` writes for each
model, with the paper's numbers beside its six rows. Writes a markdown table, a JSON and an SVG
chart (drawn here: no plotting library needed).

    python -m pipeline compare --model mvae=reports/metrics.json --model vae=runs/vae/reports/metrics.json \
        --out reports/comparison.md --json reports/comparison.json --chart reports/comparison.svg

A label that names one of the paper's rows (mvae, vae, vae_aug, droniou, droniou_aug, ffnets)
gets that row's numbers; ``--paper-row label=row`` maps any other label to one (or ``none``).
"""

from __future__ import annotations

import math
from html import escape
from pathlib import Path

import numpy as np

from pipeline import paper
from pipeline.errors import DataError, PipelineError
from pipeline.metrics import summarise
from pipeline.io import read_json, write_json, write_text

CASES = ("forward_model", "inverse_model", "imitation")
CASE_LABELS = {"forward_model": "forward", "inverse_model": "inverse", "imitation": "imitation"}

# Table 4 of the paper: median, Q1, Q3 (MSE%) over 10 trainings, and the methods its rows name
PAPER = paper.TABLE4
PAPER_NAMES = paper.TABLE4_NAMES


def add_arguments(parser) -> None:
    parser.add_argument("--model", action="append", required=True, metavar="LABEL=METRICS_JSON",
                        help="a model's metrics.json from `evaluate`, under a label (repeat; table order)")
    parser.add_argument("--paper-row", action="append", default=[], metavar="LABEL=ROW",
                        help=f"compare LABEL with the paper's row ROW ({', '.join(PAPER)} or none)")
    parser.add_argument("--rows", default="auto", help="which scored row set of the metrics files (evaluate's key); "
                                                       "auto: a test file's window, else the validation, else all")
    parser.add_argument("--title", default="Comparison with other methods (paper, Table 4)", help="the table's title")
    parser.add_argument("--out", default="reports/comparison.md", help="the table (markdown)")
    parser.add_argument("--json", default="reports/comparison.json", help="the table's cells (JSON)")
    parser.add_argument("--chart", default="reports/comparison.svg", help="SVG chart ('' for none)")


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
        for path in (Path(ckpt), metrics_path.parent.parent / ckpt):
            if path.exists():
                try:
                    payload = torch.load(path, map_location="cpu", weights_only=True)
                    seconds.append(float(payload["train_seconds"]))
                except Exception:
                    pass
                break
    return seconds


def model_row(label: str, path, rows: str, paper_row: str | None) -> dict:
    path = Path(path)
    if not path.exists():
        raise DataError(path, "no such metrics file")
    metrics = read_json(path, dict, "metrics file of `evaluate`")  # missing, a folder, not JSON, not an object
    sets = metrics.get("scores", {})
    if rows == "auto":
        rows = next((k for k in sets if k.startswith("rows_")), "validation" if "validation" in sets else "all")
    if rows not in sets:
        raise DataError(path, f"no row set {rows!r}; the file has {sorted(sets)}")
    block = sets[rows]
    scores = {}
    for case in CASES:
        if case not in block.get("per_seed", {}):
            raise DataError(path, f"no per-seed scores for {case!r}")
        scores[case] = summarise(block["per_seed"][case])
    seconds = _train_seconds(metrics, path)
    return {
        "label": label, "metrics": str(path), "seeds": metrics.get("seeds", []), "rows": block.get("rows"),
        "scores": scores, "per_seed": {c: block["per_seed"][c] for c in CASES},
        "paper_row": paper_row,
        "paper": ({c: dict(zip(("median", "q1", "q3"), PAPER[paper_row][c])) for c in CASES}
                  if paper_row else None),
        "train_seconds": ({"median": float(np.median(seconds)), "n": len(seconds)} if seconds else None),
    }


def build(models: list[tuple[str, str]], paper_rows: dict[str, str] | None = None, rows: str = "all",
          title: str = "Comparison") -> dict:
    paper_rows = paper_rows or {}
    for label, row in paper_rows.items():
        if row != "none" and row not in PAPER:
            raise PipelineError(f"--paper-row {label}={row}: expected one of {sorted(PAPER)} or none")
    out = []
    for label, path in models:
        row = paper_rows.get(label, label if label in PAPER else None)
        out.append(model_row(label, path, rows, None if row == "none" else row))
    return {"title": title, "rows": rows, "cases": list(CASES), "unit": "MSE%", "models": out}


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
             f"rows scored: {result['rows']} ({models[0]['rows']} rows). Forward: input previous_only, "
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


def svg(result: dict) -> str:
    """Three panels (forward, inverse, imitation); per model a bar to the median, a whisker
    from Q1 to Q3, and a diamond at the paper's median. Log scale: the errors span 3 decades."""
    models = result["models"]
    values = [v for m in models for c in CASES for v in (m["scores"][c]["q1"], m["scores"][c]["q3"])]
    values += [m["paper"][c]["median"] for m in models if m["paper"] for c in CASES]
    lo = 10 ** math.floor(math.log10(max(min(v for v in values if v > 0), 1e-3)))
    hi = 10 ** math.ceil(math.log10(max(values)))
    label_w, panel_w, gap, row_h, top = 190, 250, 20, 22, 50
    height = top + row_h * len(models) + 50
    width = label_w + len(CASES) * (panel_w + gap)

    def x_of(panel: int, v: float) -> float:
        v = min(max(v, lo), hi)
        return label_w + panel * (panel_w + gap) + panel_w * (math.log10(v) - math.log10(lo)) / (math.log10(hi) - math.log10(lo))

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'font-family="sans-serif" font-size="11">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{width / 2}" y="16" text-anchor="middle" font-size="13">{escape(result["title"])}: '
           f'MSE% median, bar; [Q1; Q3], whisker; paper, diamond (log scale)</text>']
    for p, c in enumerate(CASES):
        x0 = label_w + p * (panel_w + gap)
        out.append(f'<text x="{x0 + panel_w / 2}" y="{top - 12}" text-anchor="middle" font-weight="bold">{CASE_LABELS[c]}</text>')
        decade = lo
        while decade <= hi * 1.0001:
            x = x_of(p, decade)
            out.append(f'<line x1="{x:.1f}" y1="{top - 4}" x2="{x:.1f}" y2="{top + row_h * len(models)}" stroke="#ddd"/>')
            out.append(f'<text x="{x:.1f}" y="{top + row_h * len(models) + 14}" text-anchor="middle">{decade:g}</text>')
            decade *= 10
        for i, m in enumerate(models):
            y = top + i * row_h + row_h / 2
            s = m["scores"][c]
            out.append(f'<rect x="{x0}" y="{y - 6}" width="{x_of(p, s["median"]) - x0:.1f}" height="12" fill="#4c78a8"/>')
            out.append(f'<line x1="{x_of(p, s["q1"]):.1f}" y1="{y}" x2="{x_of(p, s["q3"]):.1f}" y2="{y}" stroke="black" stroke-width="1.5"/>')
            out.append(f'<text x="{min(x_of(p, s["q3"]) + 4, x0 + panel_w - 30):.1f}" y="{y - 7}" font-size="9">{s["median"]:.2f}</text>')
            if m["paper"]:
                px = x_of(p, m["paper"][c]["median"])
                out.append(f'<path d="M{px:.1f},{y - 5} l5,5 l-5,5 l-5,-5 z" fill="#e45756" stroke="black" stroke-width="0.5"/>')
    for i, m in enumerate(models):
        y = top + i * row_h + row_h / 2 + 4
        out.append(f'<text x="{label_w - 8}" y="{y}" text-anchor="end">{escape(m["label"])}</text>')
    out.append(f'<text x="{width / 2}" y="{height - 8}" text-anchor="middle">MSE% (log scale)</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def run(args) -> int:
    models = _pairs(args.model, "--model")
    result = build(models, dict(_pairs(args.paper_row, "--paper-row")), args.rows, args.title)
    table = markdown(result)
    write_text(args.out, table)
    write_json(args.json, result)
    if args.chart:
        write_text(args.chart, svg(result))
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
