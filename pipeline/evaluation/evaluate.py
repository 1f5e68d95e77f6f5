"""`evaluate`: score every checkpoint on a complete test table, as the paper does.

Writes JSON metrics (per seed and median [Q1; Q3] over seeds, for all rows and, on a
sequential file, for the authors' window of rows 100-1099) and a markdown table with the
paper's numbers beside ours.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from pipeline import params as P, seeds as S
from pipeline.dataset import tables
from pipeline import layout
from pipeline.paper import TABLE3_UNITS as U
from pipeline.dataset.normalisation import Normalisation, physical_errors
from pipeline.errors import DataError
from pipeline.evaluation import self_prediction
from pipeline.evaluation.scored import ROWS, scored_set
from pipeline.metrics import SCORES, predict_cases, score_all, summarise
from pipeline.io import write_json, write_text
from pipeline.models import check_model_params, checkpoints, load_checkpoint
from pipeline.models.inference import NumpyModel

log = logging.getLogger(__name__)


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file (evaluate:, cases:)")
    parser.add_argument("--test", default="data/processed/test.parquet", help="complete test table")
    parser.add_argument("--models", default="models/mvae", help="a folder of *.pt (seed_<n>.pt), or one .pt file")
    parser.add_argument("--metrics", default="reports/metrics/reconstruction.json", help="scores (JSON)")
    parser.add_argument("--table", default="reports/tables/reconstruction.md", help="scores beside the paper's (markdown)")
    parser.add_argument("--splits", help="a folder of <split>/test.parquet (the study's prepare): each split's "
                                         "models (<models>/<split>/) on its own test table; folds are summarised")
    parser.add_argument("--headline", help="also write the headline cells here (small JSON, for dvc exp show)")
    parser.add_argument("--normalisation", help="normalisation.json of the dataset: errors in degrees, pixels, deg/s too")
    parser.add_argument("--rows", choices=ROWS, default="all",
                        help="the row set every reader scores (written as 'scored': the headline, summarise, the "
                             "report and compare read it): all, or window (a sequential test file's window, "
                             "evaluate.window)")


def row_sets(rows: np.ndarray, meta: dict, window) -> dict[str, np.ndarray]:
    """Which rows are scored: all, and on a sequential file the authors' window too."""
    sets = {"all": np.arange(len(rows))}
    if meta.get("sequential"):
        start, stop = window
        if len(rows) < stop:
            log.warning("sequential test file has %d rows: the window [%d, %d) is cut to [%d, %d)",
                        len(rows), start, stop, start, len(rows))
        if len(rows) > start:
            sets[f"rows_{start}_{min(stop, len(rows)) - 1}"] = np.arange(start, min(stop, len(rows)))
    return sets


# physical units only where they mean something: joints, vision, motor commands
PHYSICAL = ("q", "v", "u")
PHYSICAL_CASES = {"complete": "complete", "partial": "vision_only"}


def physical(preds: dict[str, np.ndarray], truth: np.ndarray, norm: Normalisation) -> dict[str, dict]:
    """MAE and RMSE in physical units per modality, for complete and vision-only input."""
    out = {}
    for tag, case in PHYSICAL_CASES.items():
        for m in PHYSICAL:
            cols = layout.columns_of([m])
            out[f"{tag}.{m}"] = {"unit": norm.units[cols[0]], **physical_errors(preds[case], truth, norm, cols)}
    return out


def fmt(s: dict) -> str:
    d = 3 if s["median"] < 0.1 else 2
    return f"{s['median']:.{d}f} [{s['q1']:.{d}f}; {s['q3']:.{d}f}]" if s["n"] > 1 else f"{s['median']:.{d}f}"


def markdown(result: dict) -> str:
    lines = []
    by_name = {s.name: s for s in SCORES}
    for set_name, block in result["scores"].items():
        n = result["seeds"]
        scored = " (the scored set: `scored`, what the headline, summary and report read)" \
            if set_name == result.get("scored") else ""
        lines += [f"### Rows scored: {set_name} ({block['rows']} rows, {len(n)} seed(s)){scored}", "",
                  "MSE% = mean squared error on the [-1, 1] scale / 4 x 100; "
                  + ("median [Q1; Q3] over seeds." if len(n) > 1 else "one seed."), "",
                  "**Table 2: reconstruction** (input: complete / vision only; scored on each modality)", "",
                  "| modality | complete (ours) | complete (paper) | vision only (ours) | vision only (paper) |",
                  "|---|---|---|---|---|"]
        for m in layout.MODALITIES:
            c, v = f"reconstruction_complete.{m}", f"reconstruction_partial.{m}"
            lines.append(f"| {m} | {fmt(block['summary'][c])} | {by_name[c].paper:.2f} | "
                         f"{fmt(block['summary'][v])} | {by_name[v].paper:.2f} |")
        lines += ["", "**Table 4: the three cases of the comparison**", "",
                  "| case | input | scored on | ours | paper |", "|---|---|---|---|---|"]
        for name in ("forward_model", "inverse_model", "imitation"):
            s = by_name[name]
            lines.append(f"| {s.label} | {s.case} | {', '.join(s.on)} | {fmt(block['summary'][name])} | {s.paper:.2f} |")
        if "physical" in block:
            lines += ["", "**In physical units** (RMSE, as the paper's figures, which are RMS values; the mean "
                      "absolute error in brackets; median over seeds; v per image axis). "
                      f"The paper: joints {U['q'][0][1]} / {U['q'][1][1]} deg, vision {U['v'][0][1]} px, "
                      f"motor {U['u'][0][1]} / {U['u'][1][1]} deg/s (complete / vision only).", "",
                      "| modality | unit | complete: RMSE (MAE) | vision only: RMSE (MAE) |", "|---|---|---|---|"]
            ph = block["physical"]
            for m in PHYSICAL:
                c, v = ph[f"complete.{m}"], ph[f"partial.{m}"]
                lines.append(f"| {m} | {c['unit']} | {c['rmse']:.2f} ({c['mae']:.2f}) | {v['rmse']:.2f} ({v['mae']:.2f}) |")
        met = sum(block["summary"][s.name]["median"] <= s.paper for s in SCORES)
        lines += ["", f"Medians at or below the paper's: {met} of {len(SCORES)}.", ""]
    if "validation" in result:
        lines += validation_markdown(result["validation"])
    if "prediction" in result:
        lines += prediction_markdown(result["prediction"])
    return "\n".join(lines)


def validation_markdown(val: dict) -> list[str]:
    p = val["protocol"]
    folds = [f["fold"] for f in val["folds"]]
    lines = [f"### Validation: {p['folds']} folds by {p['by']}, {p['seeds_per_fold']} seed(s) each", "",
             "Each fold's cell is the median over its seeds; the mean over folds is what defaults are "
             "chosen by, through the worst cell's margin (ours / paper, the largest of the 13). "
             "A new recording is harder than any fold of the training file: a default is good when "
             "every cell sits well under the paper's.", "",
             "| cell | " + " | ".join(folds) + " | mean | spread (sd) | paper | ours / paper |",
             "|---|" + "---|" * (len(folds) + 4)]
    ratio = val["margins"]["ratio"]
    for s in SCORES:
        cells = [f"{f['summary'][s.name]['median']:.3f}" for f in val["folds"]]
        lines.append(f"| {s.name} | " + " | ".join(cells) + f" | {val['mean'][s.name]:.3f} | "
                     f"{val['spread'][s.name]:.3f} | {s.paper:.2f} | {ratio[s.name]:.2f} |")
    w = val["margins"]["worst"]
    lines += ["", f"Worst cell: {w['cell']} at {w['ratio']:.2f} of the paper's; "
                  f"{val['margins']['at_or_below_paper']} of {len(SCORES)} fold means at or below the paper's.", ""]
    return lines


def prediction_markdown(pred: dict) -> list[str]:
    b = pred["baselines"]["one_step"]
    one = pred["one_step"]
    lines = ["### Prediction of self (v from vision only, open loop; MSE%)", "",
             f"The paper: {pred['paper']['one_step']} one step, {pred['paper']['multi_step_50']} at 50 steps. "
             "Hold still and constant velocity use no model.", "",
             "| steps ahead | ours, median [Q1; Q3] | mean over steps 1..n | hold still | constant velocity | rows |",
             "|---|---|---|---|---|---|",
             f"| 1 | {fmt(one)} | {one['median']:.3f} | {b['hold']:.3f} | {b['constant_velocity']:.3f} | {one['rows']} |"]
    for h, m in pred["multi_step"].items():
        if h == "1" or not m.get("rows"):
            lines.append(f"| {h} | no rows |  |  |  | 0 |") if h != "1" else None
            continue
        lines.append(f"| {h} | {fmt(m)} | {fmt(m['mean_to'])} | {m['baselines']['hold']:.3f} | "
                     f"{m['baselines']['constant_velocity']:.3f} | {m['rows']} |")
    best = min(b, key=b.get)
    verdict = "beats" if one["median"] < b[best] else "does not beat"
    lines += ["", f"One step: the model {verdict} the better reference ({best}, {b[best]:.3f}).", ""]
    return lines


def score_checkpoints(paths, rows: np.ndarray, sets: dict, masks: dict, norm) -> tuple[list, dict, dict]:
    """(seeds, per-seed scores per row set, physical errors per row set) of every checkpoint."""
    per_seed: dict[str, dict[str, list[float]]] = {k: {s.name: [] for s in SCORES} for k in sets}
    units: dict[str, list[dict]] = {k: [] for k in sets}
    seeds = []
    for path in paths:
        model, payload = load_checkpoint(path)
        seeds.append(payload.get("seed"))
        predict = NumpyModel(model).mean
        for set_name, idx in sets.items():
            preds = predict_cases(predict, rows[idx], masks)
            for name, value in score_all(predict, rows[idx], masks, preds).items():
                per_seed[set_name][name].append(value)
            if norm is not None:
                units[set_name].append(physical(preds, rows[idx], norm))
    return seeds, per_seed, units


def score_block(idx, per_seed: dict, units: list) -> dict:
    block = {"rows": len(idx), "summary": {name: summarise(v) for name, v in per_seed.items()},
             "per_seed": per_seed}
    if units:
        block["physical"] = {key: {"unit": units[0][key]["unit"],
                                   **{e: float(np.median([u[key][e] for u in units])) for e in ("mae", "rmse")}}
                             for key in units[0]}
    return block


def margins(values: dict[str, float]) -> dict:
    """ours / paper per cell, and the worst (largest): a default is good when even the worst
    cell sits well under the paper's."""
    by_name = {s.name: s for s in SCORES}
    ratio = {name: float(v / by_name[name].paper) for name, v in values.items()}
    worst = max(ratio, key=ratio.get)
    return {"ratio": ratio, "worst": {"cell": worst, "ratio": ratio[worst]},
            "at_or_below_paper": int(sum(r <= 1.0 for r in ratio.values()))}


def validation_summary(folds: dict[str, dict], protocol: dict) -> dict:
    """Each fold's cells (median over its seeds), their mean and spread over folds, the margins."""
    names = [s.name for s in SCORES]
    med = {f: {n: b["summary"][n]["median"] for n in names} for f, b in folds.items()}
    mean = {n: float(np.mean([med[f][n] for f in folds])) for n in names}
    return {"protocol": protocol,
            "folds": [{"fold": f, "rows": b["rows"], "seeds": b["seeds"], "summary": b["summary"]} for f, b in folds.items()],
            "mean": mean,
            "spread": {n: float(np.std([med[f][n] for f in folds])) for n in names},
            "worst_fold": {n: float(max(med[f][n] for f in folds)) for n in names},
            "margins": margins(mean)}


def split_result(args, prm, norm) -> dict:
    """--splits: every split's checkpoints on that split's test table."""
    root = Path(args.splits)
    names = sorted(p.name for p in root.iterdir() if (p / "test.parquet").exists()) if root.is_dir() else []
    if not names:
        raise DataError(root, "no <split>/test.parquet found (run prepare first)")
    if names == ["test"]:
        return single_result(args, prm, norm, root / "test" / "test.parquet", Path(args.models) / "test")
    folds, pooled, units_all, seeds_all, ckpts = {}, {s.name: [] for s in SCORES}, [], [], []
    prediction = []
    for name in names:
        test_path = root / name / "test.parquet"
        rows, row_numbers, meta = tables.read_complete(test_path)
        where = Path(args.models) / name
        paths = S.checked(checkpoints(where), where, S.of_split(prm, name), prm.source)
        ckpts += [str(p) for p in paths]
        sets = {"all": np.arange(len(rows))}
        seeds, per_seed, units = score_checkpoints(paths, rows, sets, prm.case_masks, norm)
        folds[name] = {**score_block(sets["all"], per_seed["all"], units["all"]), "seeds": seeds}
        for n, v in per_seed["all"].items():
            pooled[n] += v
        units_all += units["all"]
        seeds_all += [f"{name}/seed_{s}" for s in seeds]
        if meta.get("fragments"):
            prediction.append(self_prediction.of_checkpoints(prm, paths, rows, row_numbers))
    total = sum(b["rows"] for b in folds.values())
    protocol = {"by": meta.get("fragments") and "fragments" or "samples", "folds": len(names),
                "seeds_per_fold": len(folds[names[0]]["seeds"])}
    result = {"test": {"path": str(root), "splits": names}, "seeds": seeds_all, "checkpoints": ckpts,
              "paper": {s.name: s.paper for s in SCORES}, "scored": "validation",
              "scores": {"validation": score_block(range(total), pooled, units_all)},
              "validation": validation_summary(folds, protocol)}
    if prediction:
        result["prediction"] = self_prediction.pool(prediction)
    return result


def single_result(args, prm, norm, test_path, models) -> dict:
    rows, row_numbers, meta = tables.read_complete(test_path)
    sets = row_sets(rows, meta, prm.evaluate.window)
    paths = S.checked(checkpoints(models), models, S.of_split(prm), prm.source)
    seeds, per_seed, units = score_checkpoints(paths, rows, sets, prm.case_masks, norm)
    described = {k: v for k, v in meta.items() if k != "features"}  # the table's schema is the table's, not a score's
    result = {"test": {"path": str(test_path), **described}, "seeds": seeds, "checkpoints": [str(p) for p in paths],
              "paper": {s.name: s.paper for s in SCORES}, "scored": scored_set(sets, args.rows),
              "scores": {k: score_block(idx, per_seed[k], units[k]) for k, idx in sets.items()}}
    for k in result["scores"]:
        result["scores"][k]["margins"] = margins({n: v["median"] for n, v in result["scores"][k]["summary"].items()})
    if meta.get("sequential"):
        result["prediction"] = self_prediction.of_checkpoints(prm, paths, rows, row_numbers)
    return result


def headline(result: dict) -> dict:
    """The 13 cells (the validation's fold means, or the medians on the scored row set: the
    test file's window with the study's --rows window),
    the worst cell's margin to the paper, and the one-step prediction of self beside hold and
    constant velocity: a few tens of numbers for `dvc exp show`."""
    if "validation" in result:
        val = result["validation"]
        out = {"protocol": f"{val['protocol']['folds']} folds by {val['protocol']['by']}",
               "cells": {k: round(v, 4) for k, v in val["mean"].items()}, "margins": val["margins"]}
    else:
        name = result.get("scored", "all")  # --rows: the row set every reader scores
        block = result["scores"][name]
        out = {"protocol": f"test file, {name}",
               "cells": {k: round(v["median"], 4) for k, v in block["summary"].items()}, "margins": block["margins"]}
    out["margins"] = {"worst_cell": out["margins"]["worst"]["cell"], "worst_ratio": round(out["margins"]["worst"]["ratio"], 3),
                      "at_or_below_paper": out["margins"]["at_or_below_paper"]}
    pred = result.get("prediction")
    if pred:
        out["prediction_one_step"] = {"model": round(pred["one_step"]["median"], 4),
                                      **{k: round(v, 4) for k, v in pred["baselines"]["one_step"].items()}}
    return out


def run(args) -> int:
    prm = P.load(args.params, check_model_params)
    norm = Normalisation.load(args.normalisation) if args.normalisation else None
    if args.splits:
        result = split_result(args, prm, norm)
    else:
        result = single_result(args, prm, norm, args.test, args.models)
    write_json(args.metrics, result)
    if args.headline:
        write_json(args.headline, headline(result))
    source = args.splits or args.test
    table = "\n".join([f"# {Path(args.models).name}: scores on {source}", "", markdown(result)])
    write_text(args.table, table)
    print(table)
    return 0
