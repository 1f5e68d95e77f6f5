"""The simulated quantities a reader finds on the report page, under the headline's names
(pipeline/headline.py): every table cell of ours that stands for a headline value, wherever it
stands (the reconstruction table, the comparison, the summary, the prediction and imitation
tables). ``quantities`` reads them off the rendered markdown, ``conflicts`` lists the names
that appear with two values (beyond the rounding of the coarser one), ``against`` those whose
value on the page is not the headline's.

The real-data study's tables (its own cells, on the authors' data) are another quantity and
are left out: only the sections after "The real iCub data" are read.
"""

from __future__ import annotations

import re

from pipeline.paper import TABLE3_LABELS

NUMBER = re.compile(r"^(-?\d+(?:\.(\d+))?)")
MODALITY = {label: m for m, label in TABLE3_LABELS.items()}
CASES = {"complete": "complete", "vision only": "partial"}
TABLE4 = {"forward model": "forward_model", "inverse model": "inverse_model", "imitation case": "imitation"}
CONTROLLERS = {("babbling", "model (MVAE loop)"): "closed_loop.babbling.model",
               ("babbling", "Cartesian (end-effector)"): "closed_loop.babbling.cartesian",
               ("piano_human", "model (MVAE loop)"): "closed_loop.piano.model"}
OTHERS = {"Piano playing": "piano_human", "Free motion": "free_motion"}
IMITATION_ROWS = {"Motor babbling targets": "closed_loop.babbling.model",
                  "Motor babbling targets, Cartesian baseline": "closed_loop.babbling.cartesian",
                  "Playing keys (piano-human demonstration)": "closed_loop.piano.model"}


def number(cell: str) -> tuple[float, int] | None:
    """(value, decimals) of the number a cell starts with ('0.41 [0.40; 0.43]' -> (0.41, 2))."""
    m = NUMBER.match(cell.strip())
    return None if m is None else (float(m.group(1)), len(m.group(2) or ""))


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _tables(text: str):
    """(section title, header cells, rows of cells) of every markdown table after the real data."""
    section, header, rows = "", None, []
    simulated = False
    for line in [*text.splitlines(), ""]:
        if line.startswith("## "):
            section = line[3:].strip()
            simulated = simulated or (bool(section) and not section.startswith(("The real iCub", "The model", "Contents")))
        if line.startswith("|"):
            if header is None:
                header = _cells(line)
            elif not line.startswith("|---"):
                rows.append(_cells(line))
            continue
        if header is not None and simulated:
            yield section, header, rows
        header, rows = None, []


def quantities(text: str) -> dict[str, list[tuple[float, int, str]]]:
    """headline name -> [(value, decimals, where on the page)] of every simulated cell found."""
    out: dict[str, list[tuple[float, int, str]]] = {}

    def add(name, cell, where):
        n = number(cell)
        if n is not None:
            out.setdefault(name, []).append((n[0], n[1], where))

    for section, head, rows in _tables(text):
        if head[:4] == ["input", "modality / case", "scored on", "ours, MSE%"]:  # Tables 2 and 4
            for c in rows:
                if c[0] in CASES:
                    add(f"cells.reconstruction_{CASES[c[0]]}.{c[1]}", c[3], section)
                else:
                    name = next((v for k, v in TABLE4.items() if c[1].startswith(k)), None)
                    if name:
                        add(f"cells.{name}", c[3], section)
        elif head[:2] == ["model", "seeds"] and "forward: ours" in head:  # the comparison
            for c in rows:
                if c[0].split(" ")[0] == "mvae":
                    for case, col in (("forward_model", "forward: ours"), ("inverse_model", "inverse: ours"),
                                      ("imitation", "imitation: ours")):
                        add(f"cells.{case}", c[head.index(col)], section)
        elif head[:2] == ["source", "steps ahead"]:  # prediction
            far = max((int(c[1]) for c in rows if c[0] == "self"), default=None)
            for c in rows:
                base = "prediction_one_step" if c[0] == "self" else f"prediction_others.{c[0]}"
                if c[1] == "1":
                    add(f"{base}.model", c[2], section)
                    add(f"{base}.hold", c[3], section)
                    add(f"{base}.constant_velocity", c[4], section)
                if c[0] == "self" and int(c[1]) == far and far > 1:
                    add(f"prediction_multi_step.model_mean_over_steps_1_to_{far}", c[7], section)
        elif head[:2] == ["target", "controller"]:  # imitation
            for c in rows:
                name = CONTROLLERS.get((c[0], c[1]))
                if name:
                    add(name, c[2], section)
        elif head[:3] == ["task", "measure", "ours, MSE% (median [min-max] over seeds)"]:  # the summary
            task = ""
            for c in rows:
                task = c[0] or task
                measure = c[1]
                if task.startswith("Reconstruction") and measure in MODALITY:
                    case = "partial" if "partial" in task else "complete"
                    add(f"cells.reconstruction_{case}.{MODALITY[measure]}", c[2], section)
                elif task == "Prediction of self motion" and measure == "Single step":
                    add("prediction_one_step.model", c[2], section)
                elif task == "Prediction of self motion" and measure.startswith("Multi-step ("):
                    h = re.match(r"Multi-step \((\d+) steps", measure)
                    add(f"prediction_multi_step.model_mean_over_steps_1_to_{h.group(1)}", c[2], section)
                elif task == "Prediction of others' motion":
                    agent, _, variant = measure.partition(": ")
                    if agent in OTHERS:
                        add(f"prediction_others.{OTHERS[agent]}.{'blend_cv' if variant else 'model'}", c[2], section)
                elif task == "Imitation" and measure in IMITATION_ROWS:
                    add(IMITATION_ROWS[measure], c[2], section)
    return out


def _same(a: tuple[float, int], b: tuple[float, int]) -> bool:
    return abs(a[0] - b[0]) <= 0.5 * 10 ** -min(a[1], b[1]) + 1e-9


def conflicts(found: dict[str, list[tuple[float, int, str]]]) -> dict[str, list]:
    """The names that stand on the page with two values (beyond the coarser rounding)."""
    return {k: v for k, v in found.items() if any(not _same(a[:2], b[:2]) for a in v for b in v)}


def leaves(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        out.update(leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def against(found: dict, headline: dict) -> dict[str, tuple]:
    """The names whose value on the page is not the headline's (4 decimals)."""
    flat = leaves(headline)
    return {k: (flat[k], v) for k, v in found.items() if isinstance(flat.get(k), float)
            and any(not _same((flat[k], 4), x[:2]) for x in v)}
