"""Verdicts against the paper only where the comparison is like for like.

MSE% is relative to the data's range (1 / range squared): the same MSE% on a workspace twice as
wide is twice the error in degrees or pixels. So on the simulated data a cell is compared with
the paper's (at or below / above) only when the statistic that sets its scale matches the real
robot's: ``reports/metrics/babbling.json`` (the `babble` side's twin statistics, each with a
tolerance verdict) says so for the joint range (q), the image-axis range (v), and, where it
measures them, the touch and sound shares (p, s) and the command range (u). Elsewhere the page
shows ours and the paper's side by side, in physical units where the paper gives them, and says
"different scale". On the authors' own data (the real-data study) every cell is like for like.

babbling.json is read leniently, since it belongs to another stage: any nested object that
carries a verdict key (``within_tolerance``, ``in_tolerance``, ``verdict``, ``ok``, ``met``,
``pass``) is one statistic, named by its path; a statistic sets the scale of a modality when
its path names a range (or a share, for touch and sound) and the modality.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

VERDICT_KEYS = ("within_tolerance", "in_tolerance", "verdict", "ok", "met", "pass", "passed")
TRUE_WORDS = {"true", "yes", "ok", "pass", "passed", "met", "within", "within tolerance", "in tolerance"}
# modality -> (what sets its scale, words of which one must be in the statistic's path, and the
# kind of statistic: a range, or a share of samples)
SCALE = {
    "q": ("the joint range", ("q", "joint", "joints"), ("range",)),
    "v": ("the image-axis range", ("v", "image", "pixel", "px", "axis", "vision"), ("range",)),
    "u": ("the command range", ("u", "command", "commands", "motor"), ("range",)),
    "p": ("the share of samples with touch", ("p", "touch"), ("share", "fraction", "rate", "percent")),
    "s": ("the share of samples with a note sounding", ("s", "sound", "note", "notes"),
          ("share", "fraction", "rate", "percent")),
}
REAL_DATA = "like for like: the authors' own recordings"
DIFFERENT = "different scale"


@dataclass(frozen=True)
class Check:
    modality: str
    ok: bool
    why: str  # what was checked, or why there is no check
    short: str = ""  # e.g. "joint range: not checked"


def _truthy(x) -> bool:
    if isinstance(x, bool):
        return x
    if isinstance(x, str):
        return x.strip().lower() in TRUE_WORDS
    return False


def statistics(babbling: dict | None, tuned: dict | None = None) -> dict[str, bool]:
    """path -> within tolerance, for every statistic of babbling.json (see the module's note);
    ``tuned`` (given) collects path -> the parameter the simulator was tuned with to hit it."""
    out: dict[str, bool] = {}

    def walk(node, path):
        if not isinstance(node, dict):
            return
        keys = [k for k in VERDICT_KEYS if k in node]
        if keys and path:
            out["/".join(path)] = _truthy(node[keys[0]])
            if tuned is not None and node.get("tuned_by"):
                tuned["/".join(path)] = node["tuned_by"]
            return
        for k, v in node.items():
            walk(v, [*path, str(k)])

    walk(babbling or {}, [])
    return out


def _tokens(path: str) -> set[str]:
    return set(re.split(r"[^a-z0-9]+", path.lower())) - {""}


def check(babbling: dict | None, modality: str, source: str = "reports/metrics/babbling.json") -> Check:
    """Is the simulated data's scale of ``modality`` the robot's? From babbling.json's verdicts."""
    what, names, kinds = SCALE.get(modality, (None, (), ()))
    if what is None:
        return Check(modality, False, f"no scale statistic for {modality}", f"{modality}: no scale statistic")
    name = what.removeprefix("the ")
    if babbling is None:
        return Check(modality, False, f"{what} not checked: `{source}` not written", f"{name}: not checked")
    tuned: dict = {}
    found = {p: ok for p, ok in statistics(babbling, tuned).items()
             if (t := _tokens(p)) & set(names) and any(any(k in w for k in kinds) for w in t)}
    if not found:
        return Check(modality, False, f"{what} not among the statistics of `{source}`", f"{name}: not checked")
    if all(p in tuned for p in found):  # a target of the tuning is no evidence
        return Check(modality, False, f"{what} was tuned to the robot's ({'; '.join(sorted({tuned[p] for p in found}))}): "
                                      "in tolerance by construction, not a held-out check",
                     f"{name}: tuned, not held out")
    bad = [p for p, ok in found.items() if not ok]
    if bad:
        return Check(modality, False, f"{what} out of tolerance (`{source}`: {', '.join(sorted(bad))})",
                     f"{name}: out of tolerance")
    return Check(modality, True, f"{what} within tolerance (`{source}`: {', '.join(sorted(found))})",
                 f"{name}: within tolerance")


def checks(babbling: dict | None, modalities) -> list[Check]:
    return [check(babbling, m) for m in modalities]


def versus_paper(ours, paper, checks_: list[Check], reference: str) -> str:
    """The verdict of a simulated MSE% cell against the paper's ``reference`` (e.g. "Table 2"):
    at or below / above where every modality's scale check passes, else "different scale"."""
    if ours is None or paper is None:
        return "-"
    failed = [c for c in checks_ if not c.ok]
    if failed and all("tuned" in c.short for c in failed):
        return f"not judged: the twin was tuned to the robot's scale ({'; '.join(c.short for c in failed)})"
    if failed or not checks_:
        return f"{DIFFERENT} ({'; '.join(c.short for c in failed) or 'no scale check'})"
    word = "at or below" if ours <= paper else "above"
    return f"{word} the paper's ({reference}, real iCub); scale check: {'; '.join(c.short for c in checks_)}"


def real_data(ours, paper, reference: str) -> str:
    """The verdict of a cell of the real-data study: the same robot's data as the paper's."""
    if ours is None or paper is None:
        return "-"
    word = "at or below" if ours <= paper else "above"
    return f"{word} the paper's ({reference}; {REAL_DATA})"


# the modalities whose scale each scored quantity depends on (the blocks it is scored on)
CELL_MODALITIES = {"forward_model": ("q", "v", "p", "s"), "inverse_model": ("u",), "imitation": ("q", "v", "p", "s")}


def cell_modalities(cell: str) -> tuple[str, ...]:
    if cell in CELL_MODALITIES:
        return CELL_MODALITIES[cell]
    return (cell.rsplit(".", 1)[-1],)
