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


class Page:
    def __init__(self, path):
        self.path = Path(path)
        self.sections: list[Section] = []

    def rel(self, target) -> str:
        return os.path.relpath(Path(target), self.path.parent).replace(os.sep, "/")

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


def _pair(s: dict | None, nd: int = 3) -> str:
    """MSE% and px of a scored entry: '0.047 % (6.10 px)'."""
    if not s or s.get("mse_percent") is None:
        return "-"
    return f"{f2(s['mse_percent'], nd)} % ({f2(s.get('px_mean'))} px)"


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


def prediction_table(m: dict, path, babbling: dict | None = None, real: bool = False) -> list[str]:
    """Every prediction row with its hold-still and constant-velocity baselines; against the
    paper, a verdict only where the scale is checked (or ``real``: the authors' own data)."""
    from pipeline.report import verdicts as VD

    vision = VD.checks(babbling, ("v",))
    lines = ["| source | steps ahead | model, MSE% (px per eye) | hold still | constant velocity | model against the "
             "baselines | predicted std (px) | model, mean over steps 1..n | paper (real iCub) | against the paper |",
             "|---|---|---|---|---|---|---|---|---|---|"]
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
                  "of the 4 image coordinates; px: mean Euclidean distance per eye."]
    return lines


def swing_table(multi, cycles) -> list[str]:
    """Within the swing in progress (the predicted sample in the start's babbling cycle, as
    the paper's Fig. 6 follows one swing): per step ahead, the model beside holding still and
    constant velocity, px per eye, computed from the rollouts table and the frames' cycles."""
    import numpy as np

    from pipeline.report.figures import baseline_curves

    d = multi[multi["source"].astype(str) == "self"].reset_index(drop=True)
    c = cycles.set_index("sample")["cycle"]
    same = c.reindex(d["start"]).to_numpy() == c.reindex(d["sample"]).to_numpy()
    cur = baseline_curves(d, same)
    lines = ["| steps ahead | rollouts | model (px per eye) | hold still | constant velocity | model against the "
             "baselines |", "|---|---|---|---|---|---|"]
    for i, n in enumerate(cur["step"]):
        b = {k: {"mse_percent": cur[k][i]} for k in PREDICTION_BASELINES}
        lines.append(f"| {n} | {cur['rows'][i]} | {f2(cur['model'][i])} | {f2(cur['hold'][i])} | "
                     f"{f2(cur['constant_velocity'][i])} | "
                     f"{against_baselines({'mse_percent': cur['model'][i]}, b)} |")
    return lines if len(cur["step"]) else []


def imitation_table(m: dict, path, babbling: dict | None = None) -> list[str]:
    """Every controller present in imitation.json, each scored against the tracked hand (what
    the robot sees) and against ground truth (the hand mesh centre projected)."""
    from pipeline.report import verdicts as VD

    vision = VD.checks(babbling, ("v",))
    paper = m.get("paper", {})
    lines = ["| target | controller | vs the tracked hand: MSE% (px per eye) | vs ground truth: MSE% (px per eye) | "
             "steps | keys (matched of demonstrated; played) | the model against it (tracked / ground truth) | "
             "paper MSE% (real iCub) | against the paper |", "|---|---|---|---|---|---|---|---|---|"]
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
                                           else f"{p}{f' ({unit})' if unit else ''}, the iCub's own Cartesian controller")
            verdict = "-" if p is None else VD.versus_paper(s.get("mse_percent"), p, vision, "Table 3")
            lines.append(f"| {target} | {I.controller_label(ctrl)} | {_pair(s)} | {_pair(gt)} | {s.get('steps', '-')} | "
                         f"{notes} | {vs} | {p_txt} | {verdict} |")
    return lines


def recordings_table(page: Page, recs: dict[str, tuple[Path, str]]) -> list[str]:
    lines = ["| recording | size | what it shows |", "|---|---|---|"]
    for name, (path, what) in recs.items():
        if path.exists():
            lines.append(f"| [`{page.rel(path)}`]({page.rel(path)}) | {path.stat().st_size / 1e6:.1f} MB | {what} |")
        else:
            lines.append(f"| `{page.rel(path)}` | not available: not written yet | {what} |")
    return lines
