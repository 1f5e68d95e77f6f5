"""The paper's error unit and its 13 scores: what training logs and evaluation reports.

MSE% = mean((prediction - truth)^2) / 4 * 100 on the [-1, 1] scale (4 is the squared range).
Per modality it is taken over all of the modality's columns (t and t-1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline import layout, paper

PAPER_CASES = ("complete", "previous_only", "imitation", "vision_only")


@dataclass(frozen=True)
class Score:
    name: str  # key in metrics.json
    case: str  # which named mask builds the input
    on: tuple[str, ...]  # blocks or modalities scored
    paper: float  # the paper's median, MSE%
    label: str  # how the table names it
    paper_q: tuple[float, float] | None = None  # the paper's first and third quartiles, MSE%


def _table2(case: str, tag: str, table: dict[str, tuple[float, float, float]]) -> list[Score]:
    return [Score(f"{tag}.{m}", case, (m,), table[m][0], f"{m} ({tag})", table[m][1:]) for m in layout.MODALITIES]


# Table 2 (complete and vision-only input) and the three cases of Table 4 (the MVAE's row):
# median, Q1, Q3 over the paper's 10 trainings (pipeline.paper)
SCORES: tuple[Score, ...] = tuple(
    _table2("complete", "reconstruction_complete", paper.TABLE2["complete"])
    + _table2("vision_only", "reconstruction_partial", paper.TABLE2["vision_only"])
    + [
        Score(name, case, on, paper.TABLE4["mvae"][name][0], label, paper.TABLE4["mvae"][name][1:])
        for name, case, on, label in (
            ("forward_model", "previous_only", ("q_t", "v_t", "p_t", "s_t"), "forward model"),
            ("inverse_model", "vision_only", ("u_t",), "inverse model"),
            ("imitation", "imitation", ("q_t", "v_t", "p_t", "s_t"), "imitation"),
        )
    ]
)


def mse_percent(pred: np.ndarray, truth: np.ndarray, columns=None) -> float:
    """MSE% over the given columns (all if None)."""
    pred, truth = np.asarray(pred, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    if columns is not None:
        pred, truth = pred[:, columns], truth[:, columns]
    return float(np.mean((pred - truth) ** 2) / 4.0 * 100.0)


def predict_cases(predict, truth: np.ndarray, cases: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The prediction for each of the paper's input cases built from complete rows."""
    missing = [c for c in PAPER_CASES if c not in cases]
    if missing:
        raise KeyError(f"cases {missing} are needed to score the paper's tables")
    return {c: predict(layout.apply_mask(truth, cases[c])) for c in PAPER_CASES}


def score_all(predict, truth: np.ndarray, cases: dict[str, np.ndarray], preds=None) -> dict[str, float]:
    """The 13 scores. ``predict(masked_rows) -> mean rows``; ``cases`` maps the paper's case
    names to boolean masks over the 28 columns; ``truth`` holds complete rows. ``preds``:
    the output of predict_cases, if already computed."""
    preds = predict_cases(predict, truth, cases) if preds is None else preds
    return {s.name: mse_percent(preds[s.case], truth, layout.columns_of(s.on)) for s in SCORES}


def summarise(values) -> dict[str, float]:
    """Median and quartiles over seeds (numpy's linear interpolation)."""
    v = np.asarray(list(values), dtype=np.float64)
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "n": int(v.size)}
