"""Scoring the tracker against the capture's ground truth (the only reader of it).

Two references, both in the ground-truth topic:
- ``visible``: the centroid of the hand's visible pixels in the renderer's own segmentation,
  i.e. where the hand is *as seen*. This is what a tracker of the image can measure, and what
  the targets are checked against.
- ``mesh_centroid``: the exact projection of the hand mesh's centroid. It differs from what
  is seen wherever the forearm or the image border hides part of the hand, so its errors
  measure that difference as much as the tracker.
For each, errors are given over every frame in view and over the frames whose hand blob does
not touch the border (``inside``); the paper's own point, the mean of the tracked corners, is
scored too (``feature_mean``).
"""

from __future__ import annotations

import numpy as np

TARGETS = {"median_px": 1.5, "p95_px": 4.0, "lost_in_view": 0.02}
REFERENCES = {"visible": ("visible_u", "visible_v"), "mesh_centroid": ("u", "v")}


def _stats(err: np.ndarray) -> dict:
    if len(err) == 0:
        return {"frames": 0, "median_px": None, "p95_px": None, "mean_px": None, "max_px": None}
    return {"frames": int(len(err)), "median_px": float(np.median(err)), "p95_px": float(np.percentile(err, 95)),
            "mean_px": float(np.mean(err)), "max_px": float(np.max(err))}


def score_eye(x, y, lost, edge, fx, fy, truth: dict) -> tuple[dict, dict]:
    """(summary dict, raw arrays for pooling) for one eye."""
    in_view = np.asarray(truth["in_view"], bool)
    lost = np.asarray(lost, bool)
    edge = np.asarray(edge, bool)
    ok = in_view & ~lost
    raw = {"in_view": int(in_view.sum()), "lost_in_view": int((lost & in_view).sum()),
           "found_out_of_view": int((~lost & ~in_view).sum()), "out_of_view": int((~in_view).sum()),
           "edge": int((ok & edge).sum())}
    for ref, (ku, kv) in REFERENCES.items():
        u, v = np.asarray(truth[ku], float), np.asarray(truth[kv], float)
        err = np.hypot(np.asarray(x) - u, np.asarray(y) - v)
        ferr = np.hypot(np.asarray(fx) - u, np.asarray(fy) - v)
        has = ok & np.isfinite(u)
        raw[f"{ref}.err"] = err[has]
        raw[f"{ref}.err_inside"] = err[has & ~edge]
        raw[f"{ref}.ferr"] = ferr[has & np.isfinite(ferr)]
    return _summary(raw), raw


def _summary(raw: dict) -> dict:
    out = {
        "lost_in_view": raw["lost_in_view"] / raw["in_view"] if raw["in_view"] else None,
        "frames_in_view": raw["in_view"],
        "frames_lost_in_view": raw["lost_in_view"],
        "frames_out_of_view": raw["out_of_view"],
        "found_out_of_view": raw["found_out_of_view"],  # hand pixels still show past the centroid's view
        "edge_share": raw["edge"] / max(raw["in_view"] - raw["lost_in_view"], 1),
    }
    for ref in REFERENCES:
        out[ref] = {**_stats(raw[f"{ref}.err"]),
                    "inside": _stats(raw[f"{ref}.err_inside"]),  # blob not touching the image border
                    "feature_mean": _stats(raw[f"{ref}.ferr"])}  # the paper's point: mean of the corners
    return out


def score(per_eye: dict) -> dict:
    """per_eye: eye -> (x, y, lost, edge, fx, fy, truth). Per eye and pooled over the eyes."""
    out, raws = {}, []
    for eye, args in per_eye.items():
        out[eye], raw = score_eye(*args)
        raws.append(raw)
    pooled = {k: (np.concatenate([r[k] for r in raws]) if isinstance(raws[0][k], np.ndarray)
                  else sum(r[k] for r in raws)) for k in raws[0]}
    out["overall"] = _summary(pooled)
    o = out["overall"]
    vis = o["visible"]
    out["targets"] = {**TARGETS, "reference": "visible"}
    out["meets_targets"] = bool(vis["median_px"] is not None and vis["median_px"] <= TARGETS["median_px"]
                                and vis["p95_px"] <= TARGETS["p95_px"] and o["lost_in_view"] < TARGETS["lost_in_view"])
    return out
