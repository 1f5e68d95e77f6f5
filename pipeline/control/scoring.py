"""Scores of an executed visual trajectory against its target, and of the keys played.

- MSE% (the paper's unit): mean over the four v_t dims and the steps of d^2 / 4 * 100, d the error
  on the [-1, 1] scale of the normalisation's v channels (d = error px / half range).
- Pixels: the Euclidean distance per eye (x, y) per step: its mean (per eye, and over both
  eyes) and its root mean square (over both eyes).
- Keys: the MIDI note-ons in order, demonstrated against played, matched by their longest
  common subsequence (LCS): precision = LCS / played, recall = LCS / demonstrated.
"""

from __future__ import annotations

import numpy as np

from pipeline.layout import eye_px


def vision(target_px: np.ndarray, got_px: np.ndarray, half_range: np.ndarray) -> dict:
    """Scores over the rows where both are finite (N x 4 px each)."""
    target_px, got_px = np.asarray(target_px, float).reshape(-1, 4), np.asarray(got_px, float).reshape(-1, 4)
    ok = np.isfinite(target_px).all(1) & np.isfinite(got_px).all(1)
    n = int(ok.sum())
    if n == 0:
        return {"mse_percent": None, "px_mean": None, "px_mean_L": None, "px_mean_R": None,
                "px_rmse": None, "steps": 0}
    d = got_px[ok] - target_px[ok]
    dn = d / np.asarray(half_range, float)
    dist = eye_px(d)
    return {"mse_percent": float(np.mean(dn ** 2) / 4 * 100), "px_mean": float(dist.mean()),
            "px_mean_L": float(dist[:, 0].mean()), "px_mean_R": float(dist[:, 1].mean()),
            "px_rmse": float(np.sqrt(np.mean(dist ** 2))), "steps": n}


def lcs(a, b) -> int:
    """Length of the longest common subsequence of two sequences."""
    a, b = list(a), list(b)
    prev = [0] * (len(b) + 1)
    for x in a:
        cur = [0]
        for j, y in enumerate(b):
            cur.append(prev[j] + 1 if x == y else max(prev[j + 1], cur[j]))
        prev = cur
    return prev[-1]


def notes(demonstrated, played) -> dict:
    m = lcs(demonstrated, played)
    return {"demonstrated": [int(n) for n in demonstrated], "played": [int(n) for n in played],
            "matched": m, "matching": "longest common subsequence of the note-ons in order",
            "precision": m / len(played) if played else None,
            "recall": m / len(demonstrated) if demonstrated else None}
