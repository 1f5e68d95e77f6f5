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

def tracking_table(m: dict, path) -> list[str]:
    ref = I.get(m, path, "targets/reference")
    lines = ["| eye | frames in view | lost in view | median error (px) | p95 (px) | max (px) | "
             "median vs mesh centroid (px) | redetections |", "|---|---|---|---|---|---|---|---|"]
    for eye in ("left", "right", "overall"):
        e = I.get(m, path, eye)
        vis, mesh = I.get(e, path, ref), e.get("mesh_centroid", {})
        red = m.get("redetections", {}).get(eye, sum(m.get("redetections", {}).values()) if eye == "overall" else "-")
        lines.append(f"| {eye} | {e['frames_in_view']} | {100 * e['lost_in_view']:.1f} % | {f2(vis['median_px'])} | "
                     f"{f2(vis['p95_px'])} | {f2(vis['max_px'])} | {f2(mesh.get('median_px'))} | {red} |")
    t = I.get(m, path, "targets")
    lines += ["", f"Targets: median <= {t['median_px']} px, p95 <= {t['p95_px']} px, lost in view <= "
                  f"{100 * t['lost_in_view']:.0f} %; met: **{'yes' if m.get('meets_targets') else 'no'}**. "
                  f"Errors against the `{ref}` reference; {m.get('frames', '?')} frames tracked at "
                  f"{f2(m.get('frames_per_second'), 0)} frames/s."]
    return lines


def prediction_table(m: dict, path) -> list[str]:
    paper = m.get("paper", {})
    lines = ["| source | horizon | MSE% at the step (ours) | px per eye (ours) | predicted std (px) | "
             "MSE% mean over 1..n | paper |", "|---|---|---|---|---|---|---|"]
    own = I.get(m, path, "self")
    o1 = I.get(own, path, "one_step")
    multi = own.get("multi_step", {})
    if "1" not in multi:
        lines.append(f"| self | 1 (one step) | {f2(o1['mse_percent'], 3)} | {f2(o1['px_mean'])} | "
                     f"{f2(o1.get('std_px_mean'))} | - | {paper.get('self', {}).get('one_step', '-')} |")
    for h, s in sorted(multi.items(), key=lambda kv: int(kv[0])):
        p = paper.get("self", {}).get("one_step" if h == "1" else f"multi_step_{h}", "-")
        lines.append(f"| self | {h} | {f2(s.get('mse_percent'), 3)} | {f2(s.get('px_mean'))} | "
                     f"{f2(s.get('std_px_mean'))} | {f2(s.get('mean_to', {}).get('mse_percent'), 3)} | {p} |")
    for name, s in m.get("others", {}).items():
        o = s.get("one_step", {})
        lines.append(f"| {name} | 1 (one step) | {f2(o.get('mse_percent'), 3)} | {f2(o.get('px_mean'))} | "
                     f"{f2(o.get('std_px_mean'))} | - | {paper.get('others', {}).get(name, '-')} |")
    swing = own.get("within_swing")
    if swing:
        lines += ["", "Within the swing in progress (rollouts whose predicted sample is still in the start's babbling "
                  "cycle, as the paper's Fig. 8 follows one swing):", "",
                  "| steps ahead | rollouts | MSE% | px per eye |", "|---|---|---|---|"]
        for h, w in sorted(swing.items(), key=lambda kv: int(kv[0])):
            lines.append(f"| {h} | {w.get('rows', '-')} | {f2(w.get('mse_percent'), 3)} | {f2(w.get('px_mean'))} |")
    return lines


def imitation_table(m: dict, path) -> list[str]:
    paper = m.get("paper", {})
    lines = ["| target | controller | MSE% (ours) | px per eye (ours) | steps | notes matched | paper MSE% |",
             "|---|---|---|---|---|---|---|"]
    for target, block in I.get(m, path, "targets").items():
        if block.get("status") == "not run":
            lines.append(f"| {target} | - | not run: {block.get('reason', '')} | | | | |")
            continue
        for ctrl, s in block.items():
            if not isinstance(s, dict) or "mse_percent" not in s:
                continue
            n = s.get("notes")
            notes = (f"{n.get('matched', '-')} of {len(n.get('demonstrated', []))} (played {len(n.get('played', []))})"
                     if n else "-")
            lines.append(f"| {target} | {I.controller_label(ctrl)} | {f2(s['mse_percent'], 3)} | {f2(s.get('px_mean'))} | "
                         f"{s.get('steps', '-')} | {notes} | {paper.get(target, {}).get(ctrl, '-')} |")
    return lines


def recordings_table(page: Page, recs: dict[str, tuple[Path, str]]) -> list[str]:
    lines = ["| recording | size | what it shows |", "|---|---|---|"]
    for name, (path, what) in recs.items():
        if path.exists():
            lines.append(f"| [`{page.rel(path)}`]({page.rel(path)}) | {path.stat().st_size / 1e6:.1f} MB | {what} |")
        else:
            lines.append(f"| `{page.rel(path)}` | not available: not written yet | {what} |")
    return lines
