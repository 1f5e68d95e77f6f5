"""Print a compact summary of studies/piano/diagnose.py's output (.npy)."""
import sys

import numpy as np

from pipeline import layout
from pipeline.simulation import piano as PZ


def summarise(path, frames_path="data/processed/frames.parquet"):
    import pandas as pd
    fr = pd.read_parquet(frames_path)[["v.x_L", "v.y_L", "v.x_R", "v.y_R"]].dropna().to_numpy()
    frames = fr
    d = np.load(path, allow_pickle=True)[0]
    ctx = d["ctx"]
    for i, (rep, s) in enumerate(zip(d["reps"], d["summary"])):
        st = [x for x in rep["steps"] if x["status"] == "ok"]
        g = lambda k: np.array([x[k] for x in st])  # noqa: E731
        tgt = g("target")
        print(f"rep {i}: MSE {s['mse_percent']:.3f} %, {s['px_mean']:.2f} px, steps {s['steps']}; notes played "
              f"{len(s['notes']['played'])}, LCS {s['notes']['matched']}/12, precision {s['notes']['precision']}")
        print("  shares of the squared sum:", {k: round(v, 3) for k, v in s["shares"].items()})
        print("  px rms per part:", {k: round(v, 2) for k, v in s["part_px_rms"].items()})
        below, above = tgt < ctx["vmin"], tgt > ctx["vmax"]
        print("  (a) target steps outside the babbled range per channel (below, above):",
              list(zip(below.sum(0).tolist(), above.sum(0).tolist())), "max excess px",
              np.round(np.maximum(ctx["vmin"] - tgt, tgt - ctx["vmax"]).max(0), 2))
        need = np.abs(g("q_goal") - g("q_before")) / ctx["T"]
        free = g("q_free")
        outside = ((free < ctx["box"][:, 0] - 0.05) | (free > ctx["box"][:, 1] + 0.05)).any(1)
        print(f"  (b) updates clipped {g('clipped_updates').sum()} of {10 * len(st)} (speed {g('speed_updates').sum()}); "
              f"oracle speed needed > limit in {(need.max(1) > ctx['speed_limit']).sum()} steps, p95 {np.percentile(need.max(1), 95):.1f} deg/s,"
              f" max {need.max():.1f}; model |u| p95 {np.percentile(np.abs(g('u_model')).max(1), 95):.1f}; "
              f"IK goal outside the box (unbounded IK) in {outside.sum()} steps; box IK residual > 5 mm in {(g('ik_res') > 0.005).sum()}")
        u_px = (g("q_px") - g("q_before")) / ctx["T"]
        umax = np.array([12.45, 6.26, 6.29, 12.55])  # the babbled command range (normalisation.json u channels)
        print("  (b') speed to the image-space goal in one sample: p50/p95/max of max|u| over joints",
              np.round(np.percentile(np.abs(u_px).max(1), [50, 95, 100]), 1), "; steps asking more than the babbled u range in a joint:",
              int((np.abs(u_px) > umax).any(1).sum()), "of", len(st), "; more than 60 deg/s:", int((np.abs(u_px) > 60).any(1).sum()))
        print("  (b') model |u| beyond the babbled range in", int((np.abs(g("u_model")) > umax * 1.02).any(1).sum()), "steps")
        du = g("u_model") - u_px
        print("  (c) model u - oracle u, RMSE per joint deg/s", np.round(np.sqrt((du ** 2).mean(0)), 2),
              "corr", np.round([np.corrcoef(g('u_model')[:, j], u_px[:, j])[0, 1] for j in range(4)], 2))
        e_or = layout.eye_px(g("v_oracle") - tgt).mean(); e_raw = layout.eye_px(g("v_raw") - tgt).mean()
        print(f"  (c) next-step v vs target, px mean: model's command (kinematic) {e_raw:.2f}, oracle's {e_or:.2f}")
        print(f"  reachability, px mean from the target: 3D IK oracle {s['oracle_3d_px_mean']:.2f}, image-space IK in the box "
              f"{s['oracle_px_px_mean']:.2f}, triangulate+reproject (epipolar) {s['epipolar_px_mean']:.2f}")
        if frames is not None:
            from scipy.spatial import cKDTree
            dist, _ = cKDTree(frames).query(tgt)
            print(f"  (a) 4D distance of the target to the nearest babbled tracked v: median {np.median(dist):.2f}, p95 "
                  f"{np.percentile(dist, 95):.2f}, max {dist.max():.2f} px; > 5 px in {(dist > 5).sum()} steps")
        print(f"  (d) tracker in the loop: px mean {layout.eye_px(g('v') - g('v_true')).mean():.2f}")
        print("  (e) per note: t, note, depth of its key/travel, deepest key, touched, sounded")
        for k in s["keys"]:
            print("     ", k.get("time"), k["note"], k.get("depth_frac"), k.get("deepest_key"), k.get("deepest_frac"),
                  k.get("touched"), k.get("sounded"))


if __name__ == "__main__":
    summarise(sys.argv[1])
