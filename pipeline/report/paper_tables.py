"""The page's versions of the paper's Tables 2, 3 and 4, built from the metrics JSON files (not
from the stages' markdown, whose verdicts do not check the scale):

- simulated data: ours beside the paper's, in MSE% and, where the paper gives them, physical
  units; a verdict only where ``verdicts`` says the scale is the robot's;
- the real-data study (``studies/icub2019``): median [Q1; Q3] over its seeds beside the paper's
  median [Q1; Q3], a verdict per cell (the same robot's data), the validation it was chosen
  with, and its comparison table.

Quartiles are printed only from at least ``MIN_SEEDS_FOR_QUARTILES`` seeds.
"""

from __future__ import annotations

from pathlib import Path

from pipeline.metrics import SCORES
from pipeline.paper import TABLE3 as T3, TABLE4_NAMES as PAPER_NAMES
from pipeline.report import inputs as I, verdicts as VD
from pipeline.report.page import f2

MIN_SEEDS_FOR_QUARTILES = 5
BY_NAME = {s.name: s for s in SCORES}
TABLE2 = [s for s in SCORES if s.name.startswith("reconstruction_")]
TABLE4 = [s for s in SCORES if not s.name.startswith("reconstruction_")]
CASE_WORDS = {"reconstruction_complete": "complete", "reconstruction_partial": "vision only"}
TABLE4_WORDS = {"forward_model": "forward model (prediction of the sensory state)",
                "inverse_model": "inverse model (motor command)", "imitation": "imitation case (full state)"}


def stat(s: dict | None, nd: int = 2) -> str:
    """median [Q1; Q3] (n seeds), quartiles only from enough seeds."""
    if not s or s.get("median") is None:
        return "-"
    n = s.get("n")
    if n is not None and n >= MIN_SEEDS_FOR_QUARTILES and s.get("q1") is not None:
        return f"{s['median']:.{nd}f} [{s['q1']:.{nd}f}; {s['q3']:.{nd}f}]"
    return f"{s['median']:.{nd}f}" + (f" ({n} seed{'s' if n != 1 else ''})" if n is not None else "")


def paper_stat(score) -> str:
    if score.paper_q:
        return f"{score.paper:.2f} [{score.paper_q[0]:.2f}; {score.paper_q[1]:.2f}]"
    return f"{score.paper:.2f}"


def _paper_units(name: str) -> str:
    tag, _, m = name.partition(".")
    return T3.get(tag, {}).get(m, (None, ""))[1] or "-"


def simulated_scores(rec: dict, path, babbling: dict | None) -> list[str]:
    """Table 2 and Table 4's cases of the main pipeline's model, with the paper's beside: MSE%,
    and the error in units as the paper gives it (an RMS error: its text's degrees, pixels per
    image axis, deg/s; ours the RMSE over the same channels), on the scored row set."""
    from pipeline.evaluation.scored import scored_rows

    scored = scored_rows(rec, path)
    block = I.get(rec, path, f"scores/{scored}")
    summ, ph = block["summary"], block.get("physical", {})
    lines = ["| input | modality / case | scored on | ours, MSE% | paper, MSE% median [Q1; Q3] (real iCub) | "
             "ours, RMSE | paper, RMS error | against the paper |", "|---|---|---|---|---|---|---|---|"]
    for s in [*TABLE2, *TABLE4]:
        if s.name not in summ:
            continue
        tag, _, m = s.name.partition(".")
        if m:
            what, where = CASE_WORDS.get(tag, tag), m
            p = ph.get(f"{tag.split('_')[1]}.{m}")
            ours_units = (f"{p['rmse']:.2f} {p['unit']}" + (" per image axis" if m == "v" else "")) if p else "-"
        else:
            what, where, ours_units = s.case, TABLE4_WORDS.get(s.name, s.name), "-"
        checks = VD.checks(babbling, VD.cell_modalities(s.name))
        lines.append(f"| {what} | {where} | {', '.join(s.on)} | {stat(summ[s.name])} | {paper_stat(s)} | {ours_units} | "
                     f"{_paper_units(s.name)} | {VD.versus_paper(summ[s.name]['median'], s.paper, checks, 'Table 2' if m else 'Table 4')} |")
    imitation = BY_NAME.get("imitation")
    lines += ["", "The paper's errors in units are from its text on Table 2 and are RMS values (the page derives the "
                  "paper's ranges from them as e / sqrt(MSE% / 100)); ours beside them are RMSEs over the same "
                  "channels (t and t-1; v in px per image axis). Touch and sound have no unit figure in the paper."
              + (f" The imitation case is scored on {', '.join(imitation.on)} only, not on u, while the paper's "
                 "Table 4 names it the prediction of the full sensorimotor state." if imitation else "")]
    return lines


MEASURE_MODALITY = {"Joint pos.": "q", "Vision": "v", "Touch": "p", "Sound": "s", "Motor c.": "u"}


def row_modalities(r: dict) -> tuple[str, ...]:
    task = str(r.get("task", ""))
    if task.startswith("Reconstruction"):
        m = MEASURE_MODALITY.get(str(r.get("measure")))
        return (m,) if m else ()
    if task.startswith("Prediction") or task.startswith("Imitation"):
        return ("v",)  # scored on the 4 image coordinates
    return ()


def summary_table(summary: dict, path, babbling: dict | None) -> list[str]:
    """The paper's Table 3 from summary.json's rows: ours as the median [min-max] over seeds,
    beside the baselines and the paper, with the verdicts summarise gave (only where every seed
    agrees, never on a scale the simulator was tuned to), and the same code's cell on the
    authors' real data with the sim / real ratio."""
    from pipeline.evaluation import summary as SU

    rows = I.get(summary, path, "rows")
    lines = ["| task | measure | ours, MSE% (median [min-max] over seeds) | ours, in units | against the baselines | "
             "paper, MSE% (real iCub) | against the paper | the same code on the robot's data (sim / real) |",
             "|---|---|---|---|---|---|---|---|"]
    last = None
    for r in rows:
        task = r.get("task") if r.get("task") != last else ""
        last = r.get("task")
        paper = "-" if r.get("paper") is None else f"{r['paper']:.2f}" + (f" ({r['paper_units']})" if r.get("paper_units") else "")
        if r.get("ours") is None:
            lines.append(f"| {task} | {r.get('measure', '')} | not run | | | {paper} | - | |")
            continue
        r = {"ours_seeds": [r["ours"]], "loses_to": [], **r}
        real = "" if r.get("real") is None else f"{r['real']:.2f} % ({r['sim_to_real']:.2f})"
        lines.append(f"| {task} | {r.get('measure', '')} | {SU._ours(r)} | {r.get('ours_units') or '-'} | "
                     f"{SU._versus_baselines(r) or '-'} | {paper} | {SU._versus_paper(r)} | {real} |")
    return lines + SU.protocol_lines(rows)


def _epochs(label: str, params_dir, main_params: dict) -> str:
    import yaml

    f = Path(params_dir) / f"{label}.yaml" if params_dir else None
    try:
        if f is not None and f.exists():
            return str(yaml.safe_load(f.read_text())["train"]["epochs"])
    except (KeyError, TypeError, yaml.YAMLError):
        return "?"
    if label == "mvae":
        return str(main_params.get("train", {}).get("epochs", "?"))
    return "?"


def comparison_table(cmp_: dict, path, params_dir=None, main_params: dict | None = None, real: bool = False,
                     scored: str | None = None) -> list[str]:
    """Table 4's comparison from compare's JSON: every row with its seeds and budget, no winner
    marked, quartiles from five seeds or more; the paper's median [Q1; Q3] beside. On the real
    data (``real``), each cell's verdict against the paper's same row. ``scored``: the page's row
    set (reconstruction.json's); a comparison scored on another says so."""
    from pipeline.evaluation.compare import CASE_LABELS, CASES

    main_params = main_params or {}
    cols = " | ".join(f"{CASE_LABELS[c]}: ours | {CASE_LABELS[c]}: paper" for c in CASES)
    lines = [f"| model | seeds | epochs | train s / seed | {cols} |", "|---|---|---|---|" + "---|---|" * len(CASES)]
    verdicts = []
    for m in I.get(cmp_, path, "models"):
        cells = []
        for c in CASES:
            p = (m.get("paper") or {}).get(c)
            ptxt = "-" if not p else f"{p['median']:.2f} [{p['q1']:.2f}; {p['q3']:.2f}]"
            if m.get("paper_row") == "ffnets" and c == "inverse_model" and p:
                ptxt += " (most likely on complete input: docs/comparison.md)"
            cells += [stat(m["scores"][c]), ptxt]
            if real and p:
                verdicts.append(f"{m['label']} {CASE_LABELS[c]}: " + VD.real_data(m["scores"][c]["median"], p["median"],
                                                                                  "Table 4"))
        secs = f"{m['train_seconds']['median']:.0f}" if m.get("train_seconds") else "-"
        name = m["label"] + (f" ({PAPER_NAMES[m['paper_row']]})" if m.get("paper_row") in PAPER_NAMES else "")
        lines.append(f"| {name} | {len(m.get('seeds', []))} | {_epochs(m['label'], params_dir, main_params)} | {secs} | "
                     + " | ".join(cells) + " |")
    differs = scored is not None and cmp_.get("rows") != scored
    lines += ["", f"MSE%, median over seeds [Q1; Q3] (quartiles only from "
                  f"{MIN_SEEDS_FOR_QUARTILES} seeds or more)"
              + (f"; **scored on the row set `{cmp_.get('rows', '?')}`, not the page's `{scored}`**: its cells are not "
                 "the other tables' (rerun the comparison)" if differs else "")
              + ". The paper: 10 trainings each, on the real iCub. No winner is marked: the rows differ in seeds and "
                "budget."]
    if verdicts:
        lines += ["", "Against the paper's same row: " + "; ".join(verdicts) + "."]
    return lines


# --- the real-data study -------------------------------------------------------------------

def study_scores(metrics: dict, path, set_name: str) -> list[str]:
    """Table 2 and Table 4 of one row set of the study's metrics.json, with verdicts."""
    block = I.get(metrics, path, f"scores/{set_name}")
    summ = I.get(block, path, "summary")
    lines = ["| table | input | modality / case | ours, median [Q1; Q3] | paper, median [Q1; Q3] | against the paper |",
             "|---|---|---|---|---|---|"]
    met = 0
    for s in [*TABLE2, *TABLE4]:
        if s.name not in summ:
            continue
        tag, _, m = s.name.partition(".")
        table = "2" if m else "4"
        what, where = (CASE_WORDS.get(tag, tag), m) if m else (s.case, TABLE4_WORDS.get(s.name, s.name))
        med = summ[s.name].get("median")
        met += med is not None and med <= s.paper
        lines.append(f"| {table} | {what} | {where} | {stat(summ[s.name])} | {paper_stat(s)} | "
                     f"{VD.real_data(med, s.paper, f'Table {table}')} |")
    n = min((v.get("n") or 0 for v in summ.values() if isinstance(v, dict)), default=0)
    lines += ["", f"Row set `{set_name}`: {block.get('rows', '?')} rows, {n} seeds; medians at or below the paper's "
                  f"(Tables 2 and 4, the authors' data: like for like): {met} of {sum(s.name in summ for s in SCORES)}."]
    return lines


def study_validation(metrics: dict, path) -> list[str]:
    """The validation the study's defaults were chosen with: per fold, the mean and spread over
    folds, and the worst cell's margin to the paper."""
    val = metrics.get("validation")
    if not isinstance(val, dict):
        return []
    lines = [f"Validation protocol: {val.get('protocol', 'not stated')}.", ""]
    folds = val.get("folds") or []
    cells = [s.name for s in SCORES if s.name in (val.get("mean") or {})
             or any(s.name in (f.get("summary") or {}) for f in folds)]
    if folds and cells:
        short = {s.name: s.name.replace("reconstruction_complete.", "c.").replace("reconstruction_partial.", "vo.")
                 for s in SCORES}
        lines += ["| fold | rows | seeds | " + " | ".join(short[c] for c in cells) + " |",
                  "|---|---|---|" + "---|" * len(cells)]
        for f in folds:
            sm = f.get("summary") or {}
            lines.append(f"| {f.get('fold', '?')} | {f.get('rows', '?')} | {len(f.get('seeds', []))} | "
                         + " | ".join(f2((sm.get(c) or {}).get("median")) for c in cells) + " |")
        mean, spread = val.get("mean") or {}, val.get("spread") or {}
        lines.append("| mean over folds | | | " + " | ".join(f2(mean.get(c)) for c in cells) + " |")
        lines.append("| spread over folds | | | " + " | ".join(f2(spread.get(c)) for c in cells) + " |")
        lines.append("| paper | | | " + " | ".join(f2(BY_NAME[c].paper) for c in cells) + " |")
        lines.append("")
    worst = val.get("worst_margin")
    if isinstance(worst, dict):
        lines += [f"Worst cell's margin to the paper (ours / paper, the largest over the 13 cells): "
                  f"{worst.get('cell', '?')} at {f2(worst.get('ratio'))}.", ""]
    return lines


def study_prediction(metrics: dict, path) -> list[str]:
    """The study's prediction of self (same shape as prediction.json), with its baselines."""
    from pipeline.report.page import prediction_table

    pred = metrics.get("prediction")
    if not isinstance(pred, dict) or "self" not in pred:
        return []
    return prediction_table(pred, path, real=True)
