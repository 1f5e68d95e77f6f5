"""The piano loop's error decomposition as a figure (from studies/piano/diagnose.py's output).

    python studies/piano/figure.py /tmp/piano/diag_model.npy docs/img/piano_decomposition.png [title] [frames.parquet]
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from pipeline.simulation import piano as PZ  # noqa: E402

PARTS = [("tracker", "v - v_true", "tab:gray"), ("plant (dynamics, contact)", "v_true - v_kin(clipped)", "tab:brown"),
         ("saturation", "clip", "tab:orange"), ("inverse (model vs oracle)", "model u vs oracle u", "tab:red"),
         ("unreachable in the box", "oracle - target", "tab:blue")]


def main(src: str, dst: str, title: str = "", frames: str = "data/processed/frames.parquet") -> None:
    d = np.load(src, allow_pickle=True)[0]
    rep, ctx, summ = d["reps"][0], d["ctx"], d["summary"][0]
    st = rep["steps"]
    t = np.array([s["time"] for s in st])
    g = lambda k: np.array([s[k] for s in st])  # noqa: E731
    half = ctx["half"]
    fig, ax = plt.subplots(4, 1, figsize=(11, 11), sharex=True)
    # 1: y of the left eye: target, executed, oracle, the babbled range
    a = ax[0]
    a.axhspan(ctx["vmin"][1], ctx["vmax"][1], color="0.92", label="babbled y_L range")
    a.plot(t, g("target")[:, 1], "k-", lw=1.2, label="target (pianist, tracked)")
    a.plot(t, g("v")[:, 1], "r-", lw=1, label="robot, tracked")
    a.plot(t, g("v_px")[:, 1], "b:", lw=1, label="nearest the box allows (image-space IK)")
    for n in d["demo"]:
        a.axvline(n["time"] - d["target_time"][0], color="g", lw=0.6, alpha=0.6)
    a.set_ylabel("y_L (px, down)")
    a.invert_yaxis()
    a.legend(loc="lower right", fontsize=7, ncol=2)
    a.set_title(title or "piano_human, model in the loop (gain 1.0)")
    # 2: per-step squared error by part (normalised, the MSE% unit)
    a = ax[1]
    names = [
        ("tracker", g("v") - g("v_true")), ("plant (dynamics, contact)", g("v_true") - g("v_clip")),
        ("saturation", g("v_clip") - g("v_raw")), ("inverse (model vs oracle)", g("v_raw") - g("v_px")),
        ("unreachable in the box", g("v_px") - g("target"))]
    total = g("v") - g("target")
    for (name, part), (_, _, col) in zip(names, PARTS):
        share = summ["shares"][name]
        a.plot(t, np.mean((part / half) ** 2, 1) / 4 * 100, color=col, lw=0.9,
               label=f"{name}: {100 * share:.0f} % of the squared sum")
    a.plot(t, np.mean((total / half) ** 2, 1) / 4 * 100, "k-", lw=1.2, label=f"total: MSE {summ['mse_percent']:.2f} %")
    a.set_ylabel("MSE% per step")
    a.set_yscale("log")
    a.set_ylim(1e-4, None)
    a.legend(loc="upper right", fontsize=7, ncol=2)
    # 3: keys
    a = ax[2]
    kt, kd = rep["key_t"], rep["key_depth"]
    for k, col in ((0, "tab:purple"), (1, "tab:green")):
        a.plot(kt, kd[:, k] / PZ.TRAVEL, color=col, lw=0.8, label=f"key {PZ.notes()[k]} depth")
    a.axhline(PZ.ON_FRACTION, color="k", ls="--", lw=0.8, label="note-on (0.9 of travel)")
    for n in d["demo"]:
        a.axvline(n["time"] - d["target_time"][0], color="g" if n["note"] == 62 else "tab:purple", lw=0.6, alpha=0.6)
    a.set_ylabel("key depth / travel")
    nt = summ["notes"]
    a.set_title(f"notes: demonstrated {len(nt['demonstrated'])}, played {len(nt['played'])}, LCS {nt['matched']}"
                f" (vertical lines: the pianist's note-ons, colour = key)", fontsize=9)
    a.legend(loc="upper right", fontsize=7)
    # 4: the target's speed against the babbling's, the model's command against the babbled range
    a = ax[3]
    tv = d["target_v"]
    dy = np.abs(np.diff(tv[:, 1]))
    a.plot(np.arange(1, len(tv)) * ctx["T"], dy, "k-", lw=0.8, label="target |dy_L| per sample (px)")
    fy = pd.read_parquet(frames, columns=["v.y_L"])["v.y_L"].to_numpy(float)
    a.axhline(np.nanpercentile(np.abs(np.diff(fy)), 99), color="k", ls=":", lw=0.8, label="babbling's |dy_L| p99")
    a.bar(t, g("clipped_updates"), width=0.2, color="tab:orange", label="control updates clipped (of 10)")
    a2 = a.twinx()
    a2.plot(t, np.abs(g("u_model")).max(1), "r-", lw=0.8, label="model's |u| max over joints (deg/s)")
    a2.axhline(12.5, color="r", ls=":", lw=0.8, label="babbled |u| max (12.5 deg/s)")
    a2.set_ylabel("deg/s")
    a.set_ylabel("px / updates")
    a.set_xlabel("time (s)")
    h1, l1 = a.get_legend_handles_labels()
    h2, l2 = a2.get_legend_handles_labels()
    a.legend(h1 + h2, l1 + l2, loc="upper right", fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(dst, dpi=100)


if __name__ == "__main__":
    main(*sys.argv[1:])
