"""Tracker speed, and its accuracy against the hand's *visible* pixels.

    .venv/bin/python benchmarks/track_speed.py [--input data/raw/babbling.mcap] [--every 8]

1. Times the tracker over both eyes of a recording (one process, after decoding).
2. Replays every ``every``-th sample's arm and keys in the render model and takes the centroid
   of the hand link's pixels in the segmentation mask: the point the tracker means to report.
   The capture's ground truth is the hand *mesh's* centroid projected, which the image does not
   show when the forearm or the border hides part of the hand; this separates the tracker's own
   error from that difference of definition. The wrist is replayed at 0 (its held position).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipeline.capture.config import from_dict
from pipeline.capture.record import scene_config
from pipeline.perception import recording as R
from pipeline.perception.config import TrackConfig
from pipeline.perception.hand import HandTracker
from pipeline.simulation import cameras
from pipeline.simulation.scene import View


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--input", default="data/raw/babbling.mcap")
    ap.add_argument("--every", type=int, default=8, help="replay every n-th sample for the visible centroid")
    args = ap.parse_args()
    cfg = TrackConfig()
    sig = R.read_signals(args.input)
    keys = {t: m["depression_m"] for _, t, m in R._iter(args.input, ["/piano/keys"])}

    tracked, decode_s, track_s = {}, 0.0, 0.0
    for eye in R.EYES:
        tr = HandTracker(cfg)
        t0 = time.perf_counter()
        images = list(R.iter_images(args.input, eye))
        decode_s += time.perf_counter() - t0
        t0 = time.perf_counter()
        tracked[eye] = {t: tr.update(img) for t, img in images}
        track_s += time.perf_counter() - t0
    n = 2 * len(sig.time_ns)
    print(f"{n} frames: decode {1e3 * decode_s / n:.2f} ms/frame, track {1e3 * track_s / n:.2f} ms/frame "
          f"({n / track_s:.0f} frames/s on one core)")

    view = View(scene_config(from_dict({})))
    err_vis, err_gt, edge = ({e: [] for e in R.EYES} for _ in range(3))
    for i in range(0, len(sig.time_ns), args.every):
        t = int(sig.time_ns[i])
        view.set_state([*np.radians(sig.q_deg[i]), 0.0, 0.0, 0.0], [-d for d in keys[t]])
        for eye in R.EYES:
            o = tracked[eye][t]
            _, seg = cameras.render(view.eyes[eye], view.client)
            mask = cameras.link_mask(seg, view.robot.id, view.robot.hand)
            if o.lost or mask.sum() < cfg.min_pixels:
                continue
            edge[eye].append(o.edge)
            ys, xs = np.nonzero(mask)
            err_vis[eye].append(np.hypot(o.x - (xs.mean() + 0.5), o.y - (ys.mean() + 0.5)))
            err_gt[eye].append(np.hypot(o.x - sig.truth[eye]["u"][i], o.y - sig.truth[eye]["v"][i]))
    view.close()
    pool = lambda d, eye: np.concatenate([d[e] for e in R.EYES]) if eye == "overall" else np.array(d[eye])
    for eye in (*R.EYES, "overall"):
        ev, eg, ed = pool(err_vis, eye), pool(err_gt, eye), pool(edge, eye).astype(bool)
        for name, sel in (("all", np.ones(len(ev), bool)), ("inside", ~ed)):
            print(f"{eye:8s} {name:6s} {sel.sum():4d} frames: vs visible centroid median {np.median(ev[sel]):.2f} px, "
                  f"p95 {np.percentile(ev[sel], 95):.2f}; vs mesh centroid (ground truth) median "
                  f"{np.median(eg[sel]):.2f}, p95 {np.percentile(eg[sel], 95):.2f}")


if __name__ == "__main__":
    main()
