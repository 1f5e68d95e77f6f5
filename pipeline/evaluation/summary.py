"""`summarise`: the paper's Table 3 (accuracy summary) from the stages' metrics files.

Rows: reconstruction from complete and from vision-only input (per modality), prediction of
the robot's own motion (one step, 50 steps), of others' motion (piano-human, free motion: the
paper's row for it used the Imperial-PRL KSC dataset, not the same data), imitation (babbling
targets, playing keys) and the Cartesian baseline on the same targets. Every number is read from a metrics file; a file not given
leaves its rows marked "not run".

Beside every prediction row: holding still and constant velocity (prediction.json); beside
every imitation row: the Cartesian controller and the hand-centre oracle (imitation.json). A
row where the model loses to a baseline says so. The paper's number is a verdict only where
the scale matches: MSE% is relative to the dataset's ranges, so a row is compared with the
paper's only when babbling.json (`babbling-stats`) finds the statistics that set its scale
within tolerance of the real robot's (SCALE); elsewhere "different scale".
"""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline import seeds as S
from pipeline.errors import DataError
from pipeline.io import field, read_json, write_json, write_text
from pipeline.evaluation.scored import scored_rows
from pipeline.paper import TABLE3 as PAPER  # the paper's Table 3: (MSE%, the unit figure it gives)
from pipeline.paper import TABLE3_LABELS as MODALITY_NAMES  # its row labels
from pipeline.capture.agents import check_name

log = logging.getLogger(__name__)


# the paper's others' rows (Table 3), by observed agent (pipeline/capture/agents); any other agent
# scored gets a row of its own, with no paper number
OTHERS_LABELS = {"piano_human": "Piano playing", "free_motion": "Free motion"}
# How the paper ran its imitation (its Section 4.4): the piano demonstration 3 times ("Results of
# 3 repetitions of this task"), a person playing two keys; the Cartesian baseline's 1.07 % is the
# iCub's built-in Cartesian controller, from the text (not a row of its Table 3)
IMITATION_PROTOCOL: dict[str, object] = {"piano_runs": 3, "piano_keys": 2,
                                         "cartesian": "the iCub's built-in Cartesian controller (the paper's text, "
                                                      "Section 4.4; not in its Table 3)"}
OTHERS_PROTOCOL = ("the paper's others' data were Kinect 3D positions of a person with one coordinate dropped (free "
                   "motion: the Imperial-PRL KSC dataset); ours are simulated agents seen through the robot's eyes "
                   "and tracked, on paths built inside the babbled range")
PX = "px RMSE per image axis"  # the paper's pixel figures are RMS values (e = sqrt(MSE% / 100) x range)

NO_PAPER = (None, "")  # a row the paper has no number for

# the babbling.json statistics that must be in tolerance for a row's MSE% to be on the paper's scale
SCALE = {"q": ["range.q"], "v": ["range.v"], "p": ["share.touch"], "s": ["share.sound"], "u": ["range.u"],
         "prediction": ["range.v", "hold_mse_percent.v"], "imitation": ["range.v"]}
BASELINE_NAMES = {"hold": "hold still", "constant_velocity": "constant velocity",
                  "damped_cv": "damped constant velocity (no model)",
                  "cartesian_calibrated": "calibrated Cartesian controller",
                  "cartesian": "Cartesian controller", "cartesian_hand_centre": "hand-centre oracle",
                  "memory": "babbled-posture memory (no model)"}


def add_arguments(parser) -> None:
    parser.add_argument("--reconstruction", default="reports/metrics/reconstruction.json", help="('' to leave out) reconstruction.json of `evaluate`")
    parser.add_argument("--prediction", default="reports/metrics/prediction.json", help="('' to leave out) prediction.json of `predict`")
    parser.add_argument("--imitation", default="reports/metrics/imitation.json", help="('' to leave out) imitation.json of `imitate`")
    parser.add_argument("--babbling", default="reports/metrics/babbling.json", help="babbling.json of `babbling-stats`: which rows are on the paper's scale")
    parser.add_argument("--study", default="studies/icub2019/reports/metrics.json",
                        help="the real-data study's metrics (the same code on the authors' data), read when it "
                             "exists: its cell beside each simulated one, with the sim-to-real ratio ('' for none)")
    parser.add_argument("--table", default="reports/tables/summary.md", help="the table (markdown)")
    parser.add_argument("--json", default="reports/metrics/summary.json", help="the table's cells as JSON")


def _load(path):
    if not path:  # None or '': left out
        return None
    return read_json(path, dict, "metrics file")  # missing, a folder, not UTF-8, not JSON, not an object


def _baselines(block: dict | None, doc: dict | None = None, path: str = "") -> dict:
    """name -> {mse_percent, px_mean, seeds} of a prediction's baselines block at ``path`` of
    ``doc`` (``seeds``: each seed's value, from the document's per_seed)."""
    out = {}
    for k, v in (block or {}).items():
        if v and v.get("mse_percent") is not None:
            out[k] = {"mse_percent": v.get("mse_percent"), "px_mean": v.get("px_mean")}
            if doc is not None:
                out[k]["seeds"] = per_seed(doc, f"{path}/{k}/mse_percent")
    return out


per_seed = S.per_seed  # each seed's value at a path of a stage's metrics


TUNED = "tuned"  # the statistics that set the row's scale were tuned to the robot's: no evidence


def _scale(babbling: dict | None, kind: str):
    """(matches: True / False / None when babbling.json is not given / TUNED when every
    statistic that sets the scale was a target of the simulator's tuning, the statistics)."""
    keys = SCALE[kind]
    if babbling is None:
        return None, keys
    stats = babbling.get("statistics", {})
    ok = all(stats.get(k, {}).get("in_tolerance", False) for k in keys)
    if ok and all(stats.get(k, {}).get("tuned_by") for k in keys):
        return TUNED, keys
    return ok, keys


def real_cells(study: dict | None) -> tuple[dict, str]:
    """The real-data study's cells (name -> MSE%) and what they are: the validation folds' means,
    or the medians on the test file's window; ({}, why) without the study."""
    if not study:
        return {}, "the real-data study has not run"
    if "validation" in study:
        cells = dict(study["validation"].get("mean", {}))
        what = "the real-data study: mean over its validation folds"
    else:
        name = study.get("scored") or next((k for k in study.get("scores", {}) if k.startswith("rows_")), "all")
        cells = {k: v["median"] for k, v in study.get("scores", {}).get(name, {}).get("summary", {}).items()}
        what = f"the real-data study: median on the authors' test file ({name})"
    one = (study.get("prediction") or {}).get("one_step", {}).get("median")
    if one is not None:
        cells["prediction_self.one_step"] = one
    return cells, what


CELL_OF_ROW = {("Prediction of self motion", "Single step"): "prediction_self.one_step"}


def rows(reconstruction=None, prediction=None, imitation=None, sources=("", "", ""), babbling=None,
         study=None) -> list[dict]:
    """The table's rows: task, measure, paper (MSE%, units), ours (MSE%, units), the baselines
    beside ours and those ours loses to, whether the row is on the paper's scale, and the same
    code's cell on the authors' real data with the sim-to-real ratio (``study``)."""
    t = _Table(babbling)
    rec_src, pred_src, imi_src = sources
    _reconstruction_rows(t, reconstruction, rec_src)
    _self_rows(t, prediction, pred_src)
    _others_rows(t, prediction, pred_src)
    _imitation_rows(t, imitation)
    cells, what = real_cells(study)
    for r in t.rows:
        cell = r.get("cell") or CELL_OF_ROW.get((r["task"], r["measure"].split(" (")[0]))
        real = cells.get(cell) if cell else None
        r["real"] = real
        r["real_is"] = what if real is not None else None
        r["sim_to_real"] = (r["ours"] / real) if (real and r["ours"] is not None) else None
    return t.rows


class _Table:
    """The rows so far, and the verdicts of each row added (the babbling's statistics set the scale)."""

    def __init__(self, babbling):
        self.babbling = babbling
        self.rows: list[dict] = []

    def add(self, task, measure, paper, ours, units="", versus=None, baselines=None, scale="v", seeds=None) -> dict:
        """A row: ``ours`` is the median over seeds, ``seeds`` each seed's value (a baseline's
        ``seeds`` likewise). A verdict needs the whole range: the model loses to (beats) a
        baseline only if it does in every seed, paired by seed where the baseline has one value
        per seed; at or below the paper only if every seed is; else "inside the spread"."""
        baselines = baselines or {}
        seeds = [x for x in seeds or [] if x is not None] or [ours]
        loses, beats, inside = [], [], []
        for k, b in baselines.items():
            if ours is None:
                continue
            ref = [x for x in b.get("seeds") or [] if x is not None] or [b["mse_percent"]]
            ref = ref if len(ref) == len(seeds) and len(ref) > 1 else b["mse_percent"]
            v = S.verdict(seeds, ref)
            (loses if v == S.ABOVE else beats if v == S.BELOW else inside).append(k)
        matches, checked = _scale(self.babbling, scale)
        if ours is None:
            verdict = "not run"
        elif matches is False:
            verdict = "different scale"
        elif matches == TUNED:
            verdict = "not judged (tuned scale)"
        elif paper[0] is None:
            verdict = "not in the paper"
        elif matches is None:
            verdict = "scale not checked"
        else:
            verdict = S.at_or_below(seeds, paper[0])
        spread = S.spread(seeds) if ours is not None else None
        self.rows.append({"task": task, "measure": measure, "paper": paper[0], "paper_units": paper[1],
                          "ours": ours, "ours_units": units, "ours_seeds": seeds if ours is not None else [],
                          "ours_spread": spread, "versus": versus, "baselines": baselines,
                          "loses_to": loses, "beats": beats, "inside_spread_of": inside, "scale_matches": matches,
                          "scale_statistics": checked, "paper_verdict": verdict})
        return self.rows[-1]


def _calibration(row: dict, scored: dict) -> None:
    if scored.get("within_1std"):
        row["within_1std"] = scored["within_1std"]
        row["within_1std_uncalibrated"] = scored.get("within_1std_uncalibrated")


def _reconstruction_rows(t: _Table, reconstruction, src) -> None:
    for tag, task in (("reconstruction_complete", "Reconstruction"),
                      ("reconstruction_partial", "Reconstruction from partial data (vision only)")):
        for m, name in MODALITY_NAMES.items():
            if reconstruction is None:
                t.add(task, name, PAPER[tag][m], None, scale=m)
                continue
            scored = scored_rows(reconstruction, src)
            block = field(reconstruction, src, f"scores/{scored}")
            score = field(block, src, "summary").get(f"{tag}.{m}")
            if score is None:
                raise DataError(src, f"no score '{tag}.{m}' in scores.{scored}.summary", column=f"{tag}.{m}")
            units = ""
            phys = block.get("physical", {}).get(f"{tag.split('_')[1]}.{m}")
            if phys:
                units = f"{phys['rmse']:.2f} {phys['unit']} RMSE" + (" per image axis" if m == "v" else "")
            row = t.add(task, name, PAPER[tag][m], score["median"], units, scale=m,
                        seeds=(block.get("per_seed") or {}).get(f"{tag}.{m}"))
            row["cell"] = f"{tag}.{m}"


def _px(entry: dict, per_eye: bool = False) -> str:
    """The px RMSE per image axis of a scored entry ('2.1 px RMSE per image axis'). ``per_eye``:
    the entry's ``px_rmse`` is the RMS of the per-eye Euclidean distance (imitate's), whose square
    is the sum of the two axes', so per axis it is divided by sqrt(2)."""
    x = entry.get("px_rmse")
    if x is None:
        return "-"
    return f"{x / (2 ** 0.5 if per_eye else 1):.1f} {PX}"


def _self_rows(t: _Table, prediction, src) -> None:
    task, paper = "Prediction of self motion", PAPER["prediction_self"]
    if prediction is None:
        t.add(task, "Single step", paper["one_step"], None, scale="prediction")
        t.add(task, "Multi-step (50 steps)", paper["multi_step_50"], None, scale="prediction")
        return
    one = field(prediction, src, "self/one_step")
    row = t.add(task, "Single step", paper["one_step"], one["mse_percent"], _px(one),
                baselines=_baselines(one.get("baselines"), prediction, "self/one_step/baselines"), scale="prediction",
                seeds=per_seed(prediction, "self/one_step/mse_percent"))
    _calibration(row, one)
    steps = field(prediction, src, "self/multi_step")
    scored = [k for k, v in steps.items() if v.get("mse_percent") is not None]
    if not scored:
        raise DataError(src, "self.multi_step has no horizon with scored rows", column="self.multi_step")
    h = max(scored, key=int)  # the longest horizon that the test runs were long enough for
    m = steps[h]
    row = t.add(task, f"Multi-step ({h} steps: mean over steps 1-{h}; at step {h})", paper["multi_step_50"],
                m["mean_to"]["mse_percent"],
                f"{_px(m['mean_to'])}; at step {h}: {m['mse_percent']:.2f} % ({_px(m)})",
                baselines=_baselines(m.get("baselines"), prediction, f"self/multi_step/{h}/baselines"), scale="prediction",
                seeds=per_seed(prediction, f"self/multi_step/{h}/mean_to/mse_percent"))
    row["protocol"] = (f"ours: a rollout from every start of the test split "
                       f"({field(prediction, src, 'self').get('starts', '?')} starts; {m.get('rows', '?')} reach step "
                       f"{h}), the mean over steps 1-{h} (and at step {h}); the paper: one rollout started 2 samples "
                       "into one swing (its Fig. 6)")
    if row["baselines"]:  # the baselines are scored at step h: compare them with ours at step h
        at_h = [x for x in per_seed(prediction, f"self/multi_step/{h}/mse_percent") if x is not None] or [m["mse_percent"]]
        verdicts = {k: S.verdict(at_h, b["seeds"] if len(b["seeds"]) == len(at_h) > 1 and None not in b["seeds"]
                                 else b["mse_percent"])
                    for k, b in row["baselines"].items()}
        row["loses_to"] = [k for k, v in verdicts.items() if v == S.ABOVE]
        row["beats"] = [k for k, v in verdicts.items() if v == S.BELOW]
        row["inside_spread_of"] = [k for k, v in verdicts.items() if v == S.INSIDE]


def _others_rows(t: _Table, prediction, src) -> None:
    task = "Prediction of others' motion"
    scored = {} if prediction is None else prediction.get("others", {})
    for name in scored:  # an agent the registry does not know: named, never dropped
        check_name(name, src, "observe.agents")
    for name in [*OTHERS_LABELS, *sorted(set(scored) - set(OTHERS_LABELS))]:  # the paper's rows, then the rest
        label, other = OTHERS_LABELS.get(name, name.replace("_", " ")), scored.get(name)
        paper = PAPER["prediction_others"].get(name, NO_PAPER)
        if other is None:
            t.add(task, label, paper, None, scale="prediction")
            continue
        units = _px(other["one_step"])
        outside = (other.get("outside_babbled_range") or {}).get("share")
        if outside is not None:
            units += f"; {100 * outside:.1f} % of samples outside the babbled range"
        row = t.add(task, label, paper, other["one_step"]["mse_percent"], units,
                    baselines=_baselines(other["one_step"].get("baselines"), prediction,
                                         f"others/{name}/one_step/baselines"), scale="prediction",
                    seeds=per_seed(prediction, f"others/{name}/one_step/mse_percent"))
        row["outside_babbled_range"] = outside
        row["protocol"] = OTHERS_PROTOCOL + (f" ({100 * outside:.1f} % of the samples outside it)" if outside is not None else "")
        _calibration(row, other["one_step"])
        blend = ((other.get("variants") or {}).get("blend_cv") or {}).get("one_step")
        if blend and blend.get("mse_percent") is not None:  # the measured variant that uses the model's uncertainty
            base = _baselines(other["one_step"].get("baselines"), prediction, f"others/{name}/one_step/baselines")
            damped = ((other.get("variants") or {}).get("damped_cv") or {}).get("one_step")
            if damped and damped.get("mse_percent") is not None:
                base["damped_cv"] = {"mse_percent": damped["mse_percent"], "px_mean": damped.get("px_mean"),
                                     "seeds": per_seed(prediction, f"others/{name}/variants/damped_cv/one_step/mse_percent")}
            t.add(task, f"{label}: the model blended with constant velocity (blend_cv)", paper, blend["mse_percent"],
                  _px(blend), baselines=base, scale="prediction",
                  seeds=per_seed(prediction, f"others/{name}/variants/blend_cv/one_step/mse_percent"))


IMITATION_ROWS = (("babbling", "model", "Motor babbling targets", "babbling"),
                  ("piano_human", "model", "Playing keys (piano-human demonstration)", "piano_human"),
                  ("babbling", "cartesian", "Motor babbling targets, Cartesian baseline", "babbling_cartesian"))


def _imitation_protocol(imitation: dict, target: str, controller: str) -> str | None:
    """How an imitation row was run against how the paper ran it, from imitation.json."""
    runs = imitation["targets"][target]
    res, model = runs[controller], runs.get("model") or {}
    if controller == "cartesian":
        out = f"ours, not the iCub's controller; the paper's {PAPER['imitation']['babbling_cartesian'][0]} % is " \
              f"{IMITATION_PROTOCOL['cartesian']}"
        if res.get("steps") is not None and model.get("steps") is not None and res["steps"] < model["steps"]:
            out += (f"; scored on {res['steps']} of {res.get('steps_run', '?')} steps (the model's loop: "
                    f"{model['steps']}): a step the IK cannot reach is skipped and not scored")
        return out
    demo = (res.get("notes") or {}).get("demonstrated")
    if demo:
        reps = len(imitation.get("seeds") or []) or 1
        return (f"the paper: {IMITATION_PROTOCOL['piano_runs']} runs on {IMITATION_PROTOCOL['piano_keys']} keys; "
                f"ours: one repetition per seed ({reps}) of a {len(demo)}-note melody on {len(set(demo))} keys")
    return None


def _imitation_rows(t: _Table, imitation) -> None:
    task = "Imitation"
    for target, controller, label, paper in IMITATION_ROWS:
        res = None if imitation is None else imitation.get("targets", {}).get(target, {}).get(controller)
        if res is None or res.get("mse_percent") is None:
            t.add(task, label, PAPER["imitation"][paper], None, scale="imitation")
            continue
        runs = imitation["targets"][target]
        units = _px(res, per_eye=True)
        notes = res.get("notes")
        if notes:
            f2 = lambda x: "n/a" if x is None else f"{x:.2f}"  # precision is undefined when nothing is played
            reps = [n for n in per_seed(imitation, f"targets/{target}/{controller}/notes") if isinstance(n, dict)]
            if len(reps) > 1:  # each repetition's own keys: matched of demonstrated, precision
                units += "; keys per repetition: " + ", ".join(
                    f"{n.get('matched', '?')}/{len(n.get('demonstrated', []))} (precision {f2(n.get('precision'))}, "
                    f"{len(n.get('played', []))} played)" for n in reps)
            else:
                units += (f"; keys: precision {f2(notes.get('precision'))}, recall {f2(notes.get('recall'))} "
                          f"({len(notes['played'])} played, {len(notes['demonstrated'])} demonstrated)")
        versus, beside = None, {}
        versus_seeds = None
        if controller == "cartesian":  # a baseline: what counts is that the model's loop beats it
            versus = (runs.get("model") or {}).get("mse_percent")
            versus_seeds = per_seed(imitation, f"targets/{target}/model/mse_percent")
        else:  # the model's row: every other controller on the same targets beside it
            beside = {k: {"mse_percent": v["mse_percent"], "px_mean": v.get("px_mean"),
                          "seeds": per_seed(imitation, f"targets/{target}/{k}/mse_percent")} for k, v in runs.items()
                      if k != controller and isinstance(v, dict) and v.get("mse_percent") is not None}
        row = t.add(task, label, PAPER["imitation"][paper], res["mse_percent"], units, versus, beside, scale="imitation",
                    seeds=per_seed(imitation, f"targets/{target}/{controller}/mse_percent"))
        row["versus_seeds"] = versus_seeds
        row["protocol"] = _imitation_protocol(imitation, target, controller)
        for k, v in runs.items():  # keys hit by the baselines too
            if k != controller and isinstance(v, dict) and (v.get("notes") or {}).get("recall") is not None \
                    and k in row["baselines"]:
                row["baselines"][k]["keys_recall"] = v["notes"]["recall"]
        if notes:  # the paper's robot hit the keys demonstrated: that is part of the cell
            row["keys_recall"] = notes.get("recall")
            row["keys_recall_seeds"] = per_seed(imitation, f"targets/{target}/{controller}/notes/recall")
            row["keys_precision_seeds"] = per_seed(imitation, f"targets/{target}/{controller}/notes/precision")


def _name(key: str) -> str:
    return BASELINE_NAMES.get(key, key.replace("_", " "))


def _beside(r: dict) -> str:
    parts = []
    for k, b in r.get("baselines", {}).items():
        cell = f"{_name(k)} {b['mse_percent']:.3f} %"
        if b.get("keys_recall") is not None:
            cell += f" (keys recall {b['keys_recall']:.2f})"
        parts.append(cell)
    return "; ".join(parts)


def _versus_baselines(r: dict) -> str:
    if r.get("versus") is not None:  # the Cartesian row: a baseline itself
        vs = [x for x in r.get("versus_seeds") or [] if x is not None]
        if len(vs) > 1 and len(vs) == len(r["ours_seeds"]):
            v = S.verdict(vs, r["ours_seeds"])
            word = {S.BELOW: "better in every repetition", S.ABOVE: "not better in any repetition"}.get(v, S.INSIDE)
            return f"baseline: the model's loop, {r['versus']:.2f} % (median), is {word}"
        return (f"baseline: the model's loop, {r['versus']:.2f} %, is "
                + ("better" if r["versus"] < r["ours"] else "not better"))
    if not r.get("baselines"):
        return ""
    parts = []
    if r["loses_to"]:
        parts.append("**loses to " + ", ".join(_name(k) for k in r["loses_to"]) + "** (every seed)")
    if r.get("inside_spread_of"):
        parts.append("inside the spread of " + ", ".join(_name(k) for k in r["inside_spread_of"]))
    if r.get("beats"):
        parts.append("beats " + ", ".join(_name(k) for k in r["beats"]) + (" (every seed)" if len(r["ours_seeds"]) > 1 else ""))
    return "; ".join(parts)


def _versus_paper(r: dict) -> str:
    verdict = r["paper_verdict"]
    recalls = [x for x in r.get("keys_recall_seeds") or [r.get("keys_recall")] if x is not None]
    if recalls and min(recalls) < 1:  # a miss is a miss on any scale
        if len(recalls) == 1:
            return f"no: not every key demonstrated was hit (recall {recalls[0]:.2f})"
        return (f"no: not every key demonstrated was hit (recall {min(recalls):.2f}-{max(recalls):.2f} over "
                f"{len(recalls)} repetitions)")
    if verdict == "different scale":
        return "different scale"
    if verdict == "not judged (tuned scale)":
        return "not judged: the scale statistics were tuned to the robot's"
    return verdict


def _ours(r: dict) -> str:
    """median [min-max] over seeds (%), or the one value."""
    sp = r.get("ours_spread")
    if sp and sp.get("n", 1) > 1:
        return f"{sp['median']:.2f} % [{sp['min']:.2f}-{sp['max']:.2f}]"
    return f"{r['ours']:.2f} %"


def protocol_lines(table: list[dict]) -> list[str]:
    """Where a row's protocol differs from the paper's, said under the table (``protocol``)."""
    rows = [r for r in table if r.get("protocol") and r.get("ours") is not None]
    if not rows:
        return []
    return ["", "Where a row's protocol is not the paper's:", "",
            *[f"- {r['task']}, {r['measure']}: {r['protocol']}." for r in rows]]


def markdown(table: list[dict]) -> str:
    lines = ["# Accuracy summary (the paper's Table 3)", "",
             "MSE% = mean squared error on the [-1, 1] scale / 4 x 100 (relative to the dataset's "
             "ranges); lower is better. Ours: the simulated iCub of this pipeline "
             "(`dvc repro`), the median over the seeds (repetitions for imitation) with [min-max]; the paper: "
             "the real iCub. Beside ours, the simple baselines on the same "
             "samples or targets (prediction: hold still, constant velocity; imitation: the Cartesian "
             "controller and the hand-centre oracle); a row that loses to one in every seed says so, one "
             "whose seeds fall on both sides says \"inside the spread\". \"at or below the "
             "paper's\" is a verdict only where the babbling's statistics that set the row's scale "
             "(`reports/metrics/babbling.json`) are within tolerance of the real robot's and were not "
             "themselves a target of the simulator's tuning (\"not judged\" otherwise: every one of them "
             "was, `tuned_by`), and only where every seed agrees. The last column is the same code on the "
             "authors' real data, the like-for-like comparison with the paper.", "",
             "| task | measure | paper | ours | ours, in units | baselines (MSE%) | against the baselines "
             "| at or below the paper's | the same code on the robot's data (sim / real) |",
             "|---|---|---|---|---|---|---|---|---|"]
    last = None
    for r in table:
        task = r["task"] if r["task"] != last else ""
        last = r["task"]
        paper = "-" if r["paper"] is None else f"{r['paper']:.2f} %" + (f" ({r['paper_units']})" if r["paper_units"] else "")
        if r["ours"] is None:
            lines.append(f"| {task} | {r['measure']} | {paper} | not run | | | | | |")
            continue
        real = "" if r.get("real") is None else f"{r['real']:.2f} % ({r['sim_to_real']:.2f})"
        lines.append(f"| {task} | {r['measure']} | {paper} | {_ours(r)} | {r['ours_units']} "
                     f"| {_beside(r)} | {_versus_baselines(r)} | {_versus_paper(r)} | {real} |")
    scored = [r for r in table if r["ours"] is not None and r.get("versus") is None]
    comparable = [r for r in scored if r["paper_verdict"] in ("yes", "no")]
    met = sum(r["paper_verdict"] == "yes" and (r.get("keys_recall") is None or r["keys_recall"] >= 1)
              for r in comparable)
    losing = [r for r in scored if r.get("loses_to")]
    not_run = sum(r["ours"] is None for r in table)
    tuned = sum(r["paper_verdict"] == "not judged (tuned scale)" for r in scored)
    inside = sum(r["paper_verdict"] == "inside the spread" for r in scored)
    lines += ["", f"At or below the paper's: {met} of {len(comparable)} cells of the model judged against it "
                  f"({tuned} not judged: their scale statistics were tuned to the robot's; {inside} inside the "
                  f"spread; {len(scored) - len(comparable) - tuned - inside} on a different or unchecked scale; "
                  f"{not_run} not run). "
                  f"Losing to a simple baseline: {len(losing)} of {len(scored)}"
                  + (" (" + "; ".join(f"{r['task']}, {r['measure']}" for r in losing) + ")" if losing else "") + "."]
    paired = [r for r in scored if r.get("sim_to_real") is not None]
    if paired:
        easier = [r for r in paired if r["sim_to_real"] < 1]
        ratios = sorted(r["sim_to_real"] for r in paired)
        lines += ["", f"The same code on the robot's data ({paired[0]['real_is']}): the twin's error is lower in "
                      f"{len(easier)} of {len(paired)} cells (sim / real {ratios[0]:.2f} to {ratios[-1]:.2f}, median "
                      f"{ratios[len(ratios) // 2]:.2f}): where the ratio is under 1 the simulated robot is easier "
                      "than the real one, and its figure says less about the robot than the real-data cell does."]
    lines += protocol_lines(table)
    calib = [r for r in scored if r.get("within_1std")]
    if calib:
        lines += ["", "Calibration of the one-step prediction: share of true values inside the predicted "
                      "+-1 std (a calibrated Gaussian: 68 %), per eye and axis; in brackets, with the model's "
                      "own std, before the scaling fitted on the training pairs (`predict.calibrate`):", ""]
        for r in calib:
            raw = r.get("within_1std_uncalibrated") or {}
            lines.append(f"- {r['task']}, {r['measure']}: "
                         + ", ".join(f"{c} {100 * x:.0f} %" + (f" ({100 * raw[c]:.0f} %)" if c in raw else "")
                                     for c, x in r["within_1std"].items()))
    lines.append("")
    return "\n".join(lines)


def run(args) -> int:
    if not any((args.reconstruction, args.prediction, args.imitation)):
        raise DataError(args.table, "no metrics file given: name at least one of --reconstruction (evaluate's "
                                    "reconstruction.json), --prediction (predict's) or --imitation (imitate's), "
                                    "as dvc.yaml's summarise stage does")
    docs = [_load(args.reconstruction), _load(args.prediction), _load(args.imitation)]
    study = _load(args.study) if args.study and Path(args.study).exists() else None  # another pipeline's output
    table = rows(*docs, sources=(args.reconstruction, args.prediction, args.imitation),
                 babbling=_load(args.babbling), study=study)
    inputs = {"reconstruction": args.reconstruction, "prediction": args.prediction, "imitation": args.imitation,
              "babbling": args.babbling, "study": args.study if study is not None else None}
    log.info("summary of %s", inputs)
    write_json(args.json, {"inputs": inputs, "rows": table})
    text = markdown(table)
    write_text(args.table, text)
    print(text)
    return 0
