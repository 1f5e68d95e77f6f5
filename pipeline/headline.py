"""`headline`: the few numbers an experiment is judged by, in one small JSON kept in git.

`dvc exp show` / `dvc exp diff` / `dvc metrics diff` read this file (dvc.yaml: `metrics:`,
`cache: false`, not git-ignored, as DVC's example projects keep theirs), so every experiment
records them. Every value is copied from a stage's own metrics file; nothing is computed here
but the choice of cells. One cell has one name here and in the real-data study's headline
(`studies/icub2019/metrics.json`, whose names its owners' scorer reads):

- ``cells``: the paper's Table 2 (``reconstruction_complete.<m>``, ``reconstruction_partial.<m>``:
  vision-only input) and Table 4 (``forward_model``, ``inverse_model``, ``imitation``: the
  reconstruction case of that name, one-shot, not the closed loop), scored on the row set that
  reconstruction.json names under ``scored`` (``evaluate --rows``; ``protocol`` says which, as the
  study's ``protocol`` says its folds);
- ``prediction_one_step``: the robot's own hand one step ahead, the model beside holding still
  and constant velocity; ``prediction_multi_step``: the mean over steps 1..H of the longest
  horizon scored; ``prediction_others.<agent>``: the other agents' hands one step ahead;
- ``closed_loop.<target>``: the imitation loop in the simulator (the model's, the Cartesian
  baseline's and the model-free memory's: the babbled posture recalled for the target), not a
  reconstruction case; the piano's key shares are the model's;
- ``tracking``: the hand tracker's error (against the hand mesh's centroid when the file has it).

Every value is an MSE% (lower is better) unless its key names its unit and direction
(``_px_lower_better``, ``_share_lower_better``, ``_share_higher_better``). The medians over
seeds; the min and max over seeds (repetitions for imitation) under ``range`` at the same path.
An input not given leaves its group out; an input given but missing a field is an error that
names the file and the key. The package versions of the run go to ``--environment``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from pipeline import seeds as S
from pipeline.errors import DataError
from pipeline.io import field, write_json
from pipeline.layout import MODALITIES
from pipeline.evaluation.scored import scored_rows
from pipeline.provenance import versions

log = logging.getLogger(__name__)

CELLS = [f"reconstruction_{tag}.{m}" for tag in ("complete", "partial") for m in MODALITIES] + [
    "forward_model", "inverse_model", "imitation"]  # the study's names (studies/icub2019/metrics.json)
CLOSED_LOOP = (("babbling", "model", "babbling", "model"), ("babbling", "cartesian", "babbling", "cartesian"),
               ("babbling", "memory", "babbling", "memory"), ("piano_human", "model", "piano", "model"),
               ("piano_human", "memory", "piano", "memory"))  # imitation.json's (target, controller) -> key
RECALL = "keys_recall_share_higher_better"
PRECISION = "keys_precision_share_higher_better"  # of the notes played, the share demonstrated (null: none played)
DIGITS = 4


def add_arguments(parser) -> None:
    parser.add_argument("--reconstruction", default="reports/metrics/reconstruction.json",
                        help="metrics JSON of `evaluate` (Tables 2 and 4); '' to leave out")
    parser.add_argument("--rows", default="scored",
                        help="which row set of the reconstruction metrics (evaluate's key); 'scored': the one the "
                             "file names under 'scored' (evaluate --rows), as the report and summarise read")
    parser.add_argument("--prediction", default="reports/metrics/prediction.json",
                        help="metrics JSON of `predict` (Table 3: prediction); '' to leave out")
    parser.add_argument("--imitation", default="reports/metrics/imitation.json",
                        help="metrics JSON of `imitate` (Table 3: imitation); '' to leave out")
    parser.add_argument("--tracking", default="reports/metrics/tracking.json",
                        help="metrics JSON of `track` on the babbling; '' to leave out")
    parser.add_argument("--out", default="metrics/headline.json", help="the headline metrics (small, kept in git)")
    parser.add_argument("--environment", default="metrics/environment.json",
                        help="Python and package versions of this run ('' for none)")


def _load(path) -> dict | None:
    if not path:
        return None
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise DataError(path, "no such file") from None
    except json.JSONDecodeError as exc:
        raise DataError(path, f"not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise DataError(path, "expected a JSON object")
    return data


def _r(x):
    return None if x is None else round(float(x), DIGITS)


def _range(values) -> dict | None:
    s = S.spread(values)
    return None if s["n"] < 2 else {"min": _r(s["min"]), "max": _r(s["max"])}


def _spread_at(doc: dict, path: str) -> dict | None:
    """min and max over seeds of the number at ``path`` (a/b/c) of a stage's metrics, from its
    ``spread`` block; None for one seed."""
    node = S.at(doc.get("spread"), path)
    if not isinstance(node, dict) or node.get("n", 0) < 2:
        return None
    return {"min": _r(node["min"]), "max": _r(node["max"])}


def reconstruction(doc: dict, src, rows: str = "scored") -> tuple[dict, dict]:
    rows = scored_rows(doc, src) if rows == "scored" else rows
    block = field(doc, src, f"scores/{rows}")
    summary = field(block, src, "summary")
    per_seed = block.get("per_seed") or {}
    out = {"protocol": f"simulated test split, rows scored: {rows} ({block.get('rows', '?')} rows)",
           "cells": {name: _r(field(summary, src, f"{name}/median")) for name in CELLS}}
    ranges = {"cells": {name: _range(per_seed.get(name, [])) for name in CELLS}}
    return out, ranges


def prediction(doc: dict, src) -> tuple[dict, dict]:
    one = field(doc, src, "self/one_step")
    steps = field(doc, src, "self/multi_step")
    scored = [h for h, v in steps.items() if v.get("mse_percent") is not None]
    if not scored:
        raise DataError(src, "self.multi_step has no horizon with scored rows", column="self.multi_step")
    h = max(scored, key=int)  # the longest horizon the test runs were long enough for
    mean_key = f"model_mean_over_steps_1_to_{h}"
    out = {"prediction_one_step": {"model": _r(one["mse_percent"]),
                                   **{name: _r(base["mse_percent"]) for name, base in field(one, src, "baselines").items()},
                                   "model_rmse_per_image_axis_px_lower_better": _r(one.get("px_rmse"))},
           "prediction_multi_step": {mean_key: _r(field(steps, src, f"{h}/mean_to/mse_percent"))}}
    ranges = {"prediction_one_step": {"model": _spread_at(doc, "self/one_step/mse_percent"),
                                      "model_rmse_per_image_axis_px_lower_better": _spread_at(doc, "self/one_step/px_rmse")},
              "prediction_multi_step": {mean_key: _spread_at(doc, f"self/multi_step/{h}/mean_to/mse_percent")}}
    others, r_others = {}, {}
    for name, other in doc.get("others", {}).items():
        cell = {"model": _r(field(other, src, "one_step/mse_percent"))}
        r = {"model": _spread_at(doc, f"others/{name}/one_step/mse_percent")}
        for base, b in (other["one_step"].get("baselines") or {}).items():
            cell[base] = _r(b.get("mse_percent"))
        blend = ((other.get("variants") or {}).get("blend_cv") or {}).get("one_step")
        if blend:  # the model blended with constant velocity by their variances (docs/prediction.md)
            cell["blend_cv"] = _r(blend.get("mse_percent"))
            r["blend_cv"] = _spread_at(doc, f"others/{name}/variants/blend_cv/one_step/mse_percent")
        others[name], r_others[name] = cell, r
    if others:
        out["prediction_others"], ranges["prediction_others"] = others, r_others
    return out, ranges


def imitation(doc: dict, src) -> tuple[dict, dict]:
    targets = field(doc, src, "targets")
    out, ranges = {}, {}
    for target, controller, key, name in CLOSED_LOOP:
        res = targets.get(target, {}).get(controller)
        out.setdefault(key, {})[name] = None if res is None else _r(res.get("mse_percent"))
        ranges.setdefault(key, {})[name] = _spread_at(doc, f"targets/{target}/{controller}/mse_percent")
        notes = (res or {}).get("notes")
        if notes is not None and name == "model":  # the keys' shares are the model's
            out[key][RECALL] = _r(notes.get("recall"))
            ranges[key][RECALL] = _spread_at(doc, f"targets/{target}/{controller}/notes/recall")
            out[key][PRECISION] = _r(notes.get("precision"))
            ranges[key][PRECISION] = _spread_at(doc, f"targets/{target}/{controller}/notes/precision")
    return {"closed_loop": out}, {"closed_loop": ranges}


def tracking(doc: dict, src) -> dict:
    """The tracker's headline error: against the fixed point of the hand (the mesh centroid's
    projection) when the file has one, else against the visible-pixel centroid."""
    o = field(doc, src, "overall")
    h = doc.get("headline") if isinstance(doc.get("headline"), dict) else None
    if h is not None and "median_px" in h:
        median, p95 = h["median_px"], h["p95_px"]
    else:
        median, p95 = field(o, src, "visible/median_px"), field(o, src, "visible/p95_px")
    return {"median_px_lower_better": _r(median), "p95_px_lower_better": _r(p95),
            "lost_in_view_share_lower_better": _r(field(o, src, "lost_in_view"))}


def _leaves(d) -> int:
    return sum(_leaves(v) if isinstance(v, dict) else 1 for v in d.values())


def _pruned(d: dict) -> dict:
    """Without the None leaves (one seed: no range) and the groups they leave empty."""
    out = {}
    for k, v in d.items():
        v = _pruned(v) if isinstance(v, dict) and not ({"min", "max"} >= set(v)) else v
        if v is not None and v != {}:
            out[k] = v
    return out


def headline(rec=None, pred=None, imi=None, trk=None, sources=("", "", "", ""), rows: str = "scored") -> dict:
    """The headline values (medians over seeds) and, under ``range``, the min and max over
    seeds (repetitions for imitation) of every value that has more than one."""
    out: dict = {}
    ranges: dict = {}
    for doc, fn, src in ((rec, lambda d, s: reconstruction(d, s, rows), sources[0]), (pred, prediction, sources[1]),
                         (imi, imitation, sources[2])):
        if doc is not None:
            values, r = fn(doc, src)
            out.update(values)
            ranges.update(r)
    if trk is not None:
        out["tracking"] = tracking(trk, sources[3])
    ranges = _pruned(ranges)
    if ranges:
        out["range"] = ranges
    return out


def run(args) -> int:
    sources = (args.reconstruction, args.prediction, args.imitation, args.tracking)
    docs = [_load(s) for s in sources]
    result = headline(*docs, sources=sources, rows=args.rows)
    if not result:
        raise DataError(args.out, "no input given: nothing to write")
    write_json(args.out, result)
    if args.environment:
        write_json(args.environment, versions())
    log.info("wrote %s (%d values) from %s", args.out, _leaves(result), [s for s in sources if s])
    print(json.dumps(result, indent=2))
    return 0
