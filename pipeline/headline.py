"""`headline`: the few numbers an experiment is judged by, in one small JSON kept in git.

`dvc exp show` / `dvc exp diff` / `dvc metrics diff` read this file (dvc.yaml: `metrics:`,
`cache: false`, not git-ignored, as DVC's example projects keep theirs), so every experiment
records them. Every value is copied from a stage's own metrics file (MSE% unless the key says
px or a share); nothing is computed here but the choice of cells:

- ``table2``: reconstruction MSE% per modality from complete and from vision-only input
  (median over seeds; the paper's Table 2, also the first rows of its Table 3).
- ``table4``: the forward model, inverse model and imitation cases (the paper's Table 4).
- ``table3``: prediction of the robot's own motion (one step; mean over steps 1..H for the
  longest horizon scored, and the hold-still / constant-velocity baselines at one step), of
  others' motion (one step), closed-loop imitation of babbling targets (the model and the
  Cartesian baseline) and of the piano demonstration (MSE% and the keys' recall).
- ``tracking``: the hand tracker's headline error (against the hand mesh's centroid when the file has it), both eyes.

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
from pipeline.provenance import versions

log = logging.getLogger(__name__)

TABLE4 = {"forward": "forward_model", "inverse": "inverse_model", "imitation": "imitation"}
DIGITS = 4


def add_arguments(parser) -> None:
    parser.add_argument("--reconstruction", default="reports/metrics/reconstruction.json",
                        help="metrics JSON of `evaluate` (Tables 2 and 4); '' to leave out")
    parser.add_argument("--rows", default="all", help="which row set of the reconstruction metrics (evaluate's key)")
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


def reconstruction(doc: dict, src, rows: str = "all") -> dict:
    summary = field(doc, src, f"scores/{rows}/summary")
    per_seed = doc["scores"][rows].get("per_seed") or {}
    cell = lambda name: _r(field(summary, src, f"{name}/median"))
    out = {"table2": {case: {m: cell(f"reconstruction_{tag}.{m}") for m in MODALITIES}
                      for case, tag in (("complete", "complete"), ("vision_only", "partial"))},
           "table4": {short: cell(name) for short, name in TABLE4.items()}}
    ranges = {"table2": {case: {m: _range(per_seed.get(f"reconstruction_{tag}.{m}", [])) for m in MODALITIES}
                         for case, tag in (("complete", "complete"), ("vision_only", "partial"))},
              "table4": {short: _range(per_seed.get(name, [])) for short, name in TABLE4.items()}}
    return out, ranges


def prediction(doc: dict, src) -> tuple[dict, dict]:
    one = field(doc, src, "self/one_step")
    steps = field(doc, src, "self/multi_step")
    scored = [h for h, v in steps.items() if v.get("mse_percent") is not None]
    if not scored:
        raise DataError(src, "self.multi_step has no horizon with scored rows", column="self.multi_step")
    h = max(scored, key=int)  # the longest horizon the test runs were long enough for
    out = {"predict_self_1step": _r(one["mse_percent"]),
           "predict_self_1step_px": _r(one["px_mean"]),
           f"predict_self_{h}steps": _r(field(steps, src, f"{h}/mean_to/mse_percent"))}
    ranges = {"predict_self_1step": _spread_at(doc, "self/one_step/mse_percent"),
              "predict_self_1step_px": _spread_at(doc, "self/one_step/px_mean"),
              f"predict_self_{h}steps": _spread_at(doc, f"self/multi_step/{h}/mean_to/mse_percent")}
    for name, base in field(one, src, "baselines").items():
        out[f"predict_self_1step_{name}"] = _r(base["mse_percent"])
    for name, other in doc.get("others", {}).items():
        out[f"predict_{name}_1step"] = _r(field(other, src, "one_step/mse_percent"))
        ranges[f"predict_{name}_1step"] = _spread_at(doc, f"others/{name}/one_step/mse_percent")
        for base, b in (other["one_step"].get("baselines") or {}).items():
            out[f"predict_{name}_1step_{base}"] = _r(b.get("mse_percent"))
        blend = ((other.get("variants") or {}).get("blend_cv") or {}).get("one_step")
        if blend:  # the model blended with constant velocity by their variances (docs/prediction.md)
            out[f"predict_{name}_1step_blend_cv"] = _r(blend.get("mse_percent"))
            ranges[f"predict_{name}_1step_blend_cv"] = _spread_at(doc, f"others/{name}/variants/blend_cv/one_step/mse_percent")
    return out, ranges


def imitation(doc: dict, src) -> tuple[dict, dict]:
    targets = field(doc, src, "targets")
    out, ranges = {}, {}
    for target, controller, key in (("babbling", "model", "imitate_babbling"),
                                    ("babbling", "cartesian", "imitate_babbling_cartesian"),
                                    ("piano_human", "model", "imitate_piano")):
        res = targets.get(target, {}).get(controller)
        out[key] = None if res is None else _r(res.get("mse_percent"))
        ranges[key] = _spread_at(doc, f"targets/{target}/{controller}/mse_percent")
        notes = (res or {}).get("notes")
        if notes is not None:
            out[f"{key}_keys_recall"] = _r(notes.get("recall"))
            ranges[f"{key}_keys_recall"] = _spread_at(doc, f"targets/{target}/{controller}/notes/recall")
    return out, ranges


def tracking(doc: dict, src) -> dict:
    """The tracker's headline error: against the fixed point of the hand (the mesh centroid's
    projection) when the file has one, else against the visible-pixel centroid."""
    o = field(doc, src, "overall")
    h = doc.get("headline") if isinstance(doc.get("headline"), dict) else None
    if h is not None and "median_px" in h:
        return {"median_px": _r(h["median_px"]), "p95_px": _r(h["p95_px"]),
                "lost_in_view": _r(field(o, src, "lost_in_view"))}
    return {"median_px": _r(field(o, src, "visible/median_px")), "p95_px": _r(field(o, src, "visible/p95_px")),
            "lost_in_view": _r(field(o, src, "lost_in_view"))}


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


def headline(rec=None, pred=None, imi=None, trk=None, sources=("", "", "", ""), rows: str = "all") -> dict:
    """The headline values (medians over seeds) and, under ``range``, the min and max over
    seeds (repetitions for imitation) of every value that has more than one."""
    out: dict = {}
    ranges: dict = {}
    if rec is not None:
        values, r = reconstruction(rec, sources[0], rows)
        out.update(values)
        ranges.update(r)
    table3, r3 = {}, {}
    if pred is not None:
        values, r = prediction(pred, sources[1])
        table3.update(values)
        r3.update(r)
    if imi is not None:
        values, r = imitation(imi, sources[2])
        table3.update(values)
        r3.update(r)
    if table3:
        out["table3"] = table3
        ranges["table3"] = r3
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
