"""The report page (reports/README.md): every table and figure on one page, for a newcomer.

Every number of ours on the page is read from a metrics file at build time; the paper's
numbers come from the same files (their ``paper`` entries) or the stages' own tables.
A section whose inputs are missing says so and why, instead of failing.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.evaluation.summary import IMITATION_PROTOCOL as PROTOCOL
from pipeline.paper import TABLE3 as T3
from pipeline.report import inputs as I


@dataclass
class Section:
    title: str
    body: list[str] = field(default_factory=list)
    links: list[Path] = field(default_factory=list)  # files the section links: checked to exist


def f2(x, nd: int = 2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{nd}f}"


def demote(md: str, levels: int = 2) -> str:
    """Markdown headings pushed down ``levels`` levels, so an embedded table fits the page."""
    return re.sub(r"^(#+) ", lambda m: "#" * min(len(m.group(1)) + levels, 6) + " ", md, flags=re.M)


DEPARTURES = Path(__file__).resolve().parents[2] / "docs" / "departures.md"  # where we depart from the paper
DEPARTURES_TEXT = "`docs/departures.md`"


class Page:
    def __init__(self, path):
        self.path = Path(path)
        self.sections: list[Section] = []

    def rel(self, target) -> str:
        return os.path.relpath(Path(target), self.path.parent).replace(os.sep, "/")

    def departures(self, anchor: str = "") -> str:
        """A link to docs/departures.md (at ``anchor``) from the page."""
        return f"[docs/departures.md{anchor}]({self.rel(DEPARTURES)}{anchor})"

    def section(self, title: str) -> Section:
        s = Section(title)
        self.sections.append(s)
        return s

    def figure(self, s: Section, path, alt: str, caption: str) -> None:
        s.links.append(Path(path))
        s.body += [f"![{alt}]({self.rel(path)})", "", caption, ""]

    def table(self, s: Section, path, text: str) -> None:
        s.links.append(Path(path))
        s.body += [f"From [`{self.rel(path)}`]({self.rel(path)}):", "", demote(text.strip(), 2), ""]

    def missing(self, s: Section, what: str, reason: str) -> None:
        s.body += [f"*{what}: not available: {reason}.*", ""]

    def render(self, intro: list[str]) -> str:
        out = [*intro, "", "## Contents", ""]
        out += [f"{i}. [{s.title}](#{anchor(s.title)})" for i, s in enumerate(self.sections, 1)]
        for s in self.sections:
            out += ["", f"## {s.title}", "", *s.body]
        return "\n".join(out).rstrip() + "\n"

    @property
    def links(self) -> list[Path]:
        return [p for s in self.sections for p in s.links]


def anchor(title: str) -> str:
    a = re.sub(r"[^\w\- ]", "", title.lower()).strip().replace(" ", "-")
    return a


# --- tables built from metrics files ------------------------------------------------------

REFERENCE_NAMES = {"visible": "the centroid of the hand's visible pixels (the tracker's own definition of the hand)",
                   "mesh_centroid": "the projected centre of the hand mesh (a fixed point of the hand)"}


def headline_reference(m: dict, path) -> str:
    """The reference the tracking file calls its headline (``headline``: a reference name, or
    an object with one under ``reference``), else its targets' reference."""
    h = m.get("headline")
    if isinstance(h, str):
        return h
    if isinstance(h, dict) and isinstance(h.get("reference"), str):
        return h["reference"]
    return I.get(m, path, "targets/reference")


def tracking_table(m: dict, path) -> list[str]:
    ref = headline_reference(m, path)
    refs = [ref, *[r for r in ("visible", "mesh_centroid") if r != ref and r in m.get("overall", {})]]
    head = " | ".join(f"{'headline: ' if r == ref else ''}median vs {r} (px) | p95 vs {r} (px)" for r in refs)
    lines = [f"| eye | frames in view | lost in view | {head} | max vs {ref} (px) | redetections |",
             "|---|---|---|" + "---|---|" * len(refs) + "---|---|"]
    for eye in ("left", "right", "overall"):
        e = I.get(m, path, eye)
        cells = " | ".join(f"{f2(e.get(r, {}).get('median_px'))} | {f2(e.get(r, {}).get('p95_px'))}" for r in refs)
        red = m.get("redetections", {}).get(eye, sum(m.get("redetections", {}).values()) if eye == "overall" else "-")
        lines.append(f"| {eye} | {e['frames_in_view']} | {100 * e['lost_in_view']:.1f} % | {cells} | "
                     f"{f2(e.get(ref, {}).get('max_px'))} | {red} |")
    t = I.get(m, path, "targets")
    t_ref = t.get("reference", ref)
    o = m.get("overall", {})

    def meets(r):
        e = o.get(r) or {}
        if e.get("median_px") is None or e.get("p95_px") is None:
            return "-"
        ok = (e["median_px"] <= t["median_px"] and e["p95_px"] <= t["p95_px"]
              and (o.get("lost_in_view") or 0) <= t["lost_in_view"])
        return (f"{'met' if ok else '**not met**'} against `{r}` (median {f2(e['median_px'])} px, "
                f"p95 {f2(e['p95_px'])} px)")

    checked = [meets(r) for r in refs]
    lines += ["", f"Headline reference: `{ref}`, {REFERENCE_NAMES.get(ref, 'as named in the file')}. "
                  f"The project's targets (median <= {t['median_px']} px, p95 <= {t['p95_px']} px, lost in view <= "
                  f"{100 * t['lost_in_view']:.0f} %; the paper reports no tracking error; the file's own check is "
                  f"against `{t_ref}`): {'; '.join(checked)}."
              + (" The visible-pixel centroid is built from nearly the same pixels as the tracker's: agreement with "
                 "it says little about where the hand is." if "visible" in refs else "")
              + f" {m.get('frames', '?')} frames; this run's `track` stage read and tracked them at "
                f"{f2(m.get('frames_per_second'), 0)} eye-frames/s (`frames_per_second`, wall time of the stage on "
                "the machine of the run)."]
    return lines


def tracking_caveats(m: dict, path, info: dict | None) -> list[str]:
    """What the tracking headline is and is not: the hand-centre model's reference (the
    simulator's ground truth), the noise injected after it, the paper's tracked point scored
    against the same reference. Read from tracking.json and the frames table's info."""
    ref = headline_reference(m, path)
    cm = m.get("centre_model") if isinstance(m.get("centre_model"), dict) else {}
    noise = ((info or {}).get("tracker_noise") or {}).get("px")
    feature = ((m.get("overall") or {}).get(ref) or {}).get("feature_mean") or {}
    parts = []
    if cm.get("applied"):
        fits = [f"{eye} {f2((cm.get(eye) or {}).get('fit_residual_median_px'))}" for eye in ("left", "right")
                if (cm.get(eye) or {}).get("fit_residual_median_px") is not None]
        parts.append("The reported point is the tracker's blob corrected by a hand-centre model (`centre_model`) "
                     f"fitted to {cm.get('label', 'the simulator ground truth')}: a reference no robot has. Its fit "
                     "alone is within " + (", ".join(fits) + " px (median residual)" if fits else "a fraction of a px"))
    if noise:
        parts.append(f"then white noise of {f2(noise)} px per image axis is added to the reported position "
                     "(`track.noise_px`, tuned so that the one-step hold-still and constant-velocity errors match the real "
                     f"tracker's), so the headline's {f2(((m.get('overall') or {}).get(ref) or {}).get('median_px'))} px "
                     "is mostly that noise")
    if feature.get("median_px") is not None:
        parts.append(f"the paper's own tracked point, the mean of the OpenCV features (`feature_mean`), is "
                     f"{f2(feature['median_px'])} px (median) from the same reference")
    if not parts:
        return []
    return ["**What the tracking figure is:** " + "; ".join(parts) + "."]


def _pair(s: dict | None, nd: int = 3) -> str:
    """MSE% and the px RMSE per image axis of a scored entry: '0.047 % (1.93 px)' (the
    paper's pixel figures are RMS values: e = sqrt(MSE% / 100) x range)."""
    if not s or s.get("mse_percent") is None:
        return "-"
    return f"{f2(s['mse_percent'], nd)} % ({f2(s.get('px_rmse'))} px)"


def per_axis(s: dict | None) -> dict | None:
    """An imitation entry with ``px_rmse`` per image axis: imitate's ``px_rmse`` is the RMS of
    the per-eye Euclidean distance, whose square is the sum of the two axes' squares, so the
    RMS per axis is it divided by sqrt(2)."""
    if not s:
        return s
    return {**s, "px_rmse": None if s.get("px_rmse") is None else s["px_rmse"] / math.sqrt(2)}


PX = "px RMSE per image axis"


def against_baselines(model: dict, baselines: dict) -> str:
    """'beats hold, constant velocity' / 'loses to hold; beats constant velocity' (MSE%)."""
    if not baselines:
        return "no baselines in the metrics file"
    mine = model.get("mse_percent")
    if mine is None:
        return "-"
    wins = [BASELINE_NAMES.get(n, n) for n, b in baselines.items() if b.get("mse_percent") is not None
            and mine < b["mse_percent"]]
    losses = [BASELINE_NAMES.get(n, n) for n, b in baselines.items() if b.get("mse_percent") is not None
              and mine >= b["mse_percent"]]
    parts = ([f"**loses to {', '.join(losses)}**"] if losses else []) + ([f"beats {', '.join(wins)}"] if wins else [])
    return "; ".join(parts) or "-"


BASELINE_NAMES = {"hold": "hold still", "constant_velocity": "constant velocity"}
PREDICTION_BASELINES = ("hold", "constant_velocity")


def prediction_rows(m: dict, path) -> list[dict]:
    """Every scored prediction row of prediction.json: source, horizon, the model's entry, the
    baselines' entries, and the paper's number where the paper gives one."""
    paper = m.get("paper", {})
    own = I.get(m, path, "self")
    multi = own.get("multi_step", {})
    rows = []
    if "1" not in multi:
        o1 = I.get(own, path, "one_step")
        rows.append({"source": "self", "horizon": "1", "model": o1, "baselines": o1.get("baselines", {}),
                     "paper": paper.get("self", {}).get("one_step"), "paper_units": T3["prediction_self"]["one_step"][1]})
    far = max((int(h) for h in multi), default=None)
    for h, s in sorted(multi.items(), key=lambda kv: int(kv[0])):
        row = {"source": "self", "horizon": h, "model": s, "baselines": s.get("baselines", {}), "paper": None,
               "paper_units": "", "mean_to": s.get("mean_to")}
        if h == "1":
            row["paper"], row["paper_units"] = paper.get("self", {}).get("one_step"), T3["prediction_self"]["one_step"][1]
        elif int(h) == far and paper.get("self", {}).get(f"multi_step_{h}") is not None:
            # the paper's multi-step figure reads as the mean over steps 1..n (docs/prediction.md)
            row["paper"], row["paper_units"] = paper["self"][f"multi_step_{h}"], T3["prediction_self"]["multi_step_50"][1]
            row["paper_on"] = "mean_to"
        rows.append(row)
    for name, s in m.get("others", {}).items():
        o = s.get("one_step", {})
        rows.append({"source": name, "horizon": "1", "model": o, "baselines": o.get("baselines", {}),
                     "paper": paper.get("others", {}).get(name),
                     "paper_units": T3["prediction_others"].get(name, (None, ""))[1]})
    return rows


def prediction_table(m: dict, path, babbling: dict | None = None, real: bool = False,
                     departures: str = DEPARTURES_TEXT) -> list[str]:
    """Every prediction row with its hold-still and constant-velocity baselines; against the
    paper, a verdict only where the scale is checked (or ``real``: the authors' own data)."""
    from pipeline.report import verdicts as VD

    vision = VD.checks(babbling, ("v",))
    lines = [f"| source | steps ahead | model, MSE% ({PX}) | hold still | constant velocity | model against the "
             "baselines | predicted std (px, calibrated) | model, mean over steps 1..n | paper (real iCub) | "
             "against the paper |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in prediction_rows(m, path):
        b = r["baselines"]
        cells = [_pair(b.get(n)) if b.get(n) else "not in the metrics file" for n in PREDICTION_BASELINES]
        on = r["mean_to"] if r.get("paper_on") == "mean_to" else r["model"]
        paper = "-" if r["paper"] is None else f"{r['paper']} %" + (f" ({r['paper_units']})" if r["paper_units"] else "")
        if r["paper"] is None:
            verdict = "-"
        elif real:
            verdict = VD.real_data(on.get("mse_percent"), r["paper"], "Table 3")
        else:
            verdict = VD.versus_paper(on.get("mse_percent"), r["paper"], vision, "Table 3")
        if r.get("paper_on") == "mean_to" and r["paper"] is not None:
            verdict = "mean over 1..n: " + verdict
        lines.append(f"| {r['source']} | {r['horizon']} | {_pair(r['model'])} | {' | '.join(cells)} | "
                     f"{against_baselines(r['model'], b)} | {f2(r['model'].get('std_px_mean'))} | "
                     f"{_pair(r.get('mean_to'))} | {paper} | {verdict} |")
    lines += ["", "Hold still: the hand stays where it is now (v_k); constant velocity: it keeps its last step's "
                  "velocity (v_k + n (v_k - v_{k-1})); neither uses a model. MSE% on the robot's own [-1, 1] scale "
                  f"of the 4 image coordinates; px: the RMSE per image axis, the paper's pixel unit. "
                  + protocol_notes(m, path, real, departures)]
    return lines


def protocol_notes(m: dict, path, real: bool = False, departures: str = DEPARTURES_TEXT) -> str:
    """How the prediction rows beside the paper's were scored, against how the paper scored
    its own, read from prediction.json (docs/prediction.md)."""
    multi = (m.get("self") or {}).get("multi_step") or {}
    far = max((int(h) for h, v in multi.items() if (v or {}).get("rows")), default=None)
    starts = (m.get("self") or {}).get("starts")
    notes = []
    if far is not None:
        notes.append(f"**{far} steps:** ours is a rollout from every start of the test split "
                     f"({starts if starts is not None else '?'} starts; {multi[str(far)].get('rows', '?')} of them "
                     f"reach step {far} before the test run ends), scored as the mean over steps 1-{far} (and at "
                     f"step {far} beside); the paper's {far}-step figure follows one rollout started 2 samples into "
                     "one swing (its Fig. 6).")
    cal = m.get("calibration") if isinstance(m.get("calibration"), dict) else None
    scales = [x for seed in (m.get("per_seed") or {}).values() for x in
              (((seed or {}).get("calibration") or {}).get("std_scale") or {}).values()]
    if (m.get("params") or {}).get("calibrate") or cal or scales:
        rng = f" by {min(scales):.2f}-{max(scales):.2f} per channel and seed" if scales else ""
        notes.append(f"**The predicted std** (its column, the figures' bands) is rescaled after training{rng} "
                     "(`predict.calibrate`: a factor per v channel fitted to 68 % coverage of the one-step errors on "
                     f"the training pairs), a departure from the paper ({departures}).")
    others = m.get("others") or {}
    if others and not real:
        shares = {n: (o.get("outside_babbled_range") or {}).get("share") for n, o in others.items()}
        out = ", ".join(f"{n} {100 * x:.1f} %" for n, x in shares.items() if x is not None)
        notes.append("**Others' data:** the paper's were Kinect 3D positions of a person with one coordinate dropped "
                     "(a coarse projection to the two eyes; free motion: the Imperial-PRL KSC dataset); ours are "
                     "simulated agents seen through the robot's eyes and tracked, on paths built inside the babbled "
                     "range" + (f" (samples outside it: {out})" if out else "") + ", so neither row is the paper's "
                     "dataset.")
        notes.append(others_note(others))
    return " ".join(n for n in notes if n)


def _mse(d) -> float | None:
    v = (d or {}).get("mse_percent")
    return v if isinstance(v, (int, float)) else None


def others_note(others: dict) -> str:
    """Where the self-model loses to a baseline on another agent, why (docs/prediction.md) and
    the measured variant beside it, read from prediction.json's ``others``."""
    parts, loses = [], False
    for name, o in others.items():
        one = o.get("one_step") or {}
        base = {k: _mse(v) for k, v in (one.get("baselines") or {}).items()}
        base = {k: v for k, v in base.items() if v is not None}
        model = _mse(one)
        if model is None or not base:
            continue
        best = min(base, key=base.get)
        loses = loses or model >= base[best]
        text = f"{name}: the model {model:.3f} against {best.replace('_', ' ')} {base[best]:.3f}"
        variants = o.get("variants") or {}
        blend, damped = _mse((variants.get("blend_cv") or {}).get("one_step")), \
            _mse((variants.get("damped_cv") or {}).get("one_step"))
        if blend is not None:
            text += f", the variant blend_cv {blend:.3f}"
        if damped is not None:
            text += f", the model-free damped constant velocity {damped:.3f}"
        far = [(h, _mse(e), {k: _mse(v) for k, v in (e.get("baselines") or {}).items()})
               for h, e in sorted((o.get("multi_step") or {}).items(), key=lambda kv: int(kv[0])) if h in ("5", "10")]
        wins = [h for h, v, b in far if v is not None and b and all(x is not None and v < x for x in b.values())]
        if wins:
            text += f"; at {' and '.join(wins)} steps the model beats both baselines"
        parts.append(text)
    if not parts:
        return ""
    if not loses:
        return "**Others, one step ahead** (MSE%): " + "; ".join(parts) + "."
    return ("**Others, one step ahead** (MSE%): " + "; ".join(parts) + ". Where the default model loses: it is the robot's "
            "self-model: it learnt v_k, v_(k-1) -> v_(k+1) from the robot's own motion only, so another agent's "
            "hand is predicted to move as the robot's arm would, and its predicted std does not flag the other "
            "agent; at one step, where holding still or constant velocity is already close, that costs it. "
            "blend_cv weighs the model against constant velocity by their variances, both fitted on the robot's "
            "own training pairs (nothing from the other agents); the model-free damped constant velocity is the "
            "reference it does not beat (`docs/prediction.md`, 'Why the default cannot').")


def swing_table(m: dict, path) -> list[str]:
    """Within the swing in progress (the predicted sample in the start's babbling cycle, as the
    paper's Fig. 6 follows one swing): per step ahead, the model beside holding still and
    constant velocity on the same rollouts, from prediction.json's ``self.within_swing`` (the
    median over seeds of each seed's scores), px RMSE per image axis."""
    ws = (m.get("self") or {}).get("within_swing")
    if not isinstance(ws, dict) or not ws:
        return []
    lines = [f"| steps ahead | rollouts | model, MSE% ({PX}) | hold still | constant velocity | model against the "
             "baselines |", "|---|---|---|---|---|---|"]
    for n, e in sorted(ws.items(), key=lambda kv: int(kv[0])):
        b = e.get("baselines") or {}
        cells = [_pair(b.get(k)) if b.get(k) else "not in the metrics file" for k in PREDICTION_BASELINES]
        lines.append(f"| {n} | {e.get('rows', '?')} | {_pair(e)} | {' | '.join(cells)} | {against_baselines(e, b)} |")
    return lines


def imitation_table(m: dict, path, babbling: dict | None = None) -> list[str]:
    """Every controller present in imitation.json, each scored against the tracked hand (what
    the robot sees) and against ground truth (the hand mesh centre projected)."""
    from pipeline.report import verdicts as VD

    vision = VD.checks(babbling, ("v",))
    paper = m.get("paper", {})
    lines = [f"| target | controller | vs the tracked hand: MSE% ({PX}) | vs ground truth: MSE% ({PX}) | "
             "steps scored (of run) | keys (matched of demonstrated; played) | the model against it (tracked / "
             "ground truth) | paper MSE% (real iCub) | against the paper |", "|---|---|---|---|---|---|---|---|---|"]
    for target, block in I.get(m, path, "targets").items():
        if block.get("status") == "not run":
            lines.append(f"| {target} | - | not run: {block.get('reason', '')} | | | | | | |")
            continue
        model = block.get("model") or {}
        for ctrl, s in block.items():
            if not isinstance(s, dict) or "mse_percent" not in s:
                continue
            n = s.get("notes")
            notes = (f"{n.get('matched', '-')} of {len(n.get('demonstrated', []))}; {len(n.get('played', []))}"
                     if n else "-")
            gt = s.get("vs_ground_truth")
            vs = "-"
            if ctrl != "model" and model.get("mse_percent") is not None and s.get("mse_percent") is not None:
                def word(a, b):
                    if a is None or b is None:
                        return "-"
                    return "better" if a < b else "**worse**"
                vs = f"{word(model['mse_percent'], s['mse_percent'])} / " \
                     f"{word((model.get('vs_ground_truth') or {}).get('mse_percent'), (gt or {}).get('mse_percent'))}"
            p = paper.get(target, {}).get(ctrl)
            unit = T3["imitation"].get(target if ctrl == "model" else f"{target}_{ctrl}", (None, ""))[1]
            p_txt = "-" if p is None else (f"{p}{f' ({unit})' if unit else ''}, the paper's model" if ctrl == "model"
                                           else f"{p}{f' ({unit})' if unit else ''}, {PROTOCOL['cartesian']}")
            verdict = "-" if p is None else VD.versus_paper(s.get("mse_percent"), p, vision, "Table 3")
            if p is not None and ctrl != "model":
                verdict = "not like for like: another controller than the paper's"
            run = s.get("steps_run")
            steps = f"{s.get('steps', '-')}" + (f" of {run}" if run is not None else "")
            lines.append(f"| {target} | {I.controller_label(ctrl)} | {_pair(per_axis(s))} | {_pair(per_axis(gt))} | "
                         f"{steps} | {notes} | {vs} | {p_txt} | {verdict} |")
    return lines + ["", *imitation_protocol(m, path)]


def _skips(s: dict) -> str:
    reasons: dict[str, int] = {}
    for k in s.get("skipped") or []:
        reasons[k.get("reason", "?")] = reasons.get(k.get("reason", "?"), 0) + 1
    return ", ".join(f"{n} {r}" for r, n in reasons.items())


def imitation_protocol(m: dict, path) -> list[str]:
    """How each imitation row was run and scored against how the paper ran its own, read from
    imitation.json: the steps each controller is scored on, the piano's repetitions and keys,
    and whose Cartesian controller the paper's 1.07 % is."""
    targets = I.get(m, path, "targets")
    notes = []
    for target, block in targets.items():
        if not isinstance(block, dict) or block.get("status") == "not run":
            continue
        model = block.get("model") or {}
        fewer = [f"{I.controller_label(c)} on {s.get('steps')} of {s.get('steps_run')} steps"
                 + (f" (the first repetition's skips: {_skips(s)})" if _skips(s) else "")
                 for c, s in block.items() if isinstance(s, dict) and s.get("steps") is not None
                 and model.get("steps") is not None and s["steps"] < model["steps"]]
        if fewer:
            notes.append(f"**Steps scored, {target}:** a skipped step (the target lost, out of the image, or out of "
                         "reach for the Cartesian controller's IK) holds the arm still and is not scored, so these rows are scored on fewer steps "
                         f"than the model's {model['steps']}: " + "; ".join(fewer) + ".")
    piano = (targets.get("piano_human") or {}).get("model") or {}
    demo = (piano.get("notes") or {}).get("demonstrated")
    if demo:
        reps = len(m.get("seeds") or []) or 1
        notes.append(f"**The piano:** the paper ran its demonstration {PROTOCOL['piano_runs']} times, a person playing "
                     f"{PROTOCOL['piano_keys']} keys; ours is one repetition per seed ({reps}, each with its own "
                     f"tracker-noise stream) of a melody of {len(demo)} notes on {len(set(demo))} keys "
                     f"({' '.join(str(x) for x in demo)}).")
    if any(isinstance(b, dict) and "cartesian" in b for b in targets.values()):
        notes.append("**The Cartesian controller** here is ours (triangulation of the tracked target and damped "
                     "least-squares IK in the simulator, docs/imitation.md), not the iCub's; the paper's 1.07 % is "
                     f"{PROTOCOL['cartesian']}, so that row is no like-for-like comparison of controllers.")
    return [" ".join(notes)] if notes else []


def recordings_table(page: Page, recs: dict[str, tuple[Path, str]]) -> list[str]:
    lines = ["| recording | size | what it shows |", "|---|---|---|"]
    for name, (path, what) in recs.items():
        if path.exists():
            lines.append(f"| [`{page.rel(path)}`]({page.rel(path)}) | {path.stat().st_size / 1e6:.1f} MB | {what} |")
        else:
            lines.append(f"| `{page.rel(path)}` | not available: not written yet | {what} |")
    return lines
