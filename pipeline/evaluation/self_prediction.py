"""Prediction of self on the real robot's data: the `predict` stage's procedure and scores.

On a sequential test file (the authors' test recording), or on the held-out fragments of a
validation fold (samples re-chained in time, runs of consecutive row numbers), every complete
row starts a rollout from vision only; the next rows are the truth. The same code as the
simulated pipeline's `predict` (`predict.own_sequence`, `predict.predict_source`), with the
model-free references beside: hold still and constant velocity. Errors are MSE% on the
file's own [-1, 1] scale (the authors' data carry no physical ranges, so no pixels).
"""

from __future__ import annotations

import numpy as np

from pipeline import layout
from pipeline.dataset.normalisation import Normalisation
from pipeline.evaluation import predict
from pipeline.metrics import summarise
from pipeline.models import load_checkpoint
from pipeline.models.inference import NumpyModel

# the [-1, 1] scale as it is: the pixel figures of `predict` become figures on that scale
UNIT_SCALE = Normalisation(np.full(layout.DIM, -1.0), np.full(layout.DIM, 1.0), layout.UNITS)
KEYS = ("mse_percent", "rows")


def _trim(scores: dict | None) -> dict:
    return {k: scores[k] for k in KEYS if scores and k in scores}


def of_model(prm, model, rows: np.ndarray, row_numbers: np.ndarray) -> dict:
    """One model's one-step and multi-step prediction of v with the hold and constant-velocity
    references, from the rows (complete, in time order along ``row_numbers``)."""
    cfg = predict.config_from(prm)
    masks = prm.case_masks
    seq = predict.own_sequence(rows, np.asarray(row_numbers, dtype=np.int64), masks[cfg.input_case])
    metrics, _, _ = predict.predict_source(NumpyModel(model), seq, cfg, masks[cfg.shift_case], UNIT_SCALE)
    out = {"starts": metrics["starts"], "one_step": _trim(metrics["one_step"]),
           "baselines": {"one_step": {k: _trim(v) for k, v in metrics["one_step"]["baselines"].items()}},
           "multi_step": {}}
    for h, m in metrics["multi_step"].items():
        out["multi_step"][h] = {**_trim(m), "mean_to": m["mean_to"]["mse_percent"],
                                "baselines": {k: v.get("mse_percent") for k, v in m["baselines"].items()}}
    return out


def of_checkpoints(prm, paths, rows, row_numbers) -> dict:
    """Per checkpoint, and the median [Q1; Q3] over them."""
    runs = []
    for path in paths:
        model, _ = load_checkpoint(path)
        runs.append(of_model(prm, model, rows, row_numbers))
    return pool([{"runs": runs}])


def pool(parts: list[dict]) -> dict:
    """Median [Q1; Q3] over every run of every part (folds), with the references beside."""
    runs = [r for p in parts for r in p["runs"]]
    one = [r["one_step"]["mse_percent"] for r in runs]
    horizons = sorted({h for r in runs for h in r["multi_step"]}, key=int)
    out = {"runs": runs, "paper": predict.PAPER["self"],
           "one_step": {**summarise(one), "rows": int(sum(r["one_step"]["rows"] for r in runs) / len(runs))},
           "baselines": {"one_step": {}}, "multi_step": {}}
    # the references use no model: the same in every run of a part; pooled over parts by rows
    for name in runs[0]["baselines"]["one_step"]:
        vals = [(r["baselines"]["one_step"][name]["mse_percent"], r["one_step"]["rows"])
                for p in parts for r in p["runs"][:1]]
        out["baselines"]["one_step"][name] = float(np.average([v for v, _ in vals], weights=[w for _, w in vals]))
    for h in horizons:
        got = [r["multi_step"][h] for r in runs if r["multi_step"].get(h, {}).get("rows")]
        if not got:
            out["multi_step"][h] = {"rows": 0}
            continue
        out["multi_step"][h] = {**summarise([g["mse_percent"] for g in got]), "rows": got[0]["rows"],
                                "mean_to": summarise([g["mean_to"] for g in got]),
                                "baselines": {k: float(np.median([g["baselines"][k] for g in got]))
                                              for k in got[0]["baselines"]}}
    return out
