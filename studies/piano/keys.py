"""Per demonstrated note-on, how deep its key went in one piano run of a controller (the
diagnosis's key report, studies/piano/diagnose.py), with the controller as the params file
configures it (imitate.refine and the posture prior included, unlike diagnose.py's --feed).

    PYTHONPATH=. python studies/piano/keys.py --params params.yaml --model models/mvae/seed_2.pt --root data/processed
"""
import argparse, sys
import numpy as np
sys.path.insert(0, "studies/piano")
import diagnose as D
from pipeline.control import scoring

class Proxy:
    def __init__(self, ctl): self.ctl, self.name, self.gain = ctl, ctl.name, getattr(ctl, "gain", 1.0)
    def plan(self, *a): return self.ctl.plan(*a)

ap = argparse.ArgumentParser()
for k in ["params", "model", "root"]:
    ap.add_argument("--" + k)
ap.add_argument("--controller", default="model")
a = ap.parse_args()
a.normalisation, a.frames, a.test, a.others = (f"{a.root}/normalisation.json", f"{a.root}/frames.parquet",
                                               f"{a.root}/test.parquet", f"{a.root}/others/piano_human.parquet")
a.feed = "current"
reps, ctx = D.run(a, a.controller, plan_wrap=lambda ctl, r, inp, s: Proxy(ctl), repetitions=1)
from pipeline.control.targets import read_observed
_, meta = read_observed(a.others)
demo = sorted(meta["notes"], key=lambda n: n["time"])
t0 = float(ctx["target"].time[0])
for rep in reps:
    d = D.decompose(rep["steps"], ctx["half"])
    n = scoring.notes(ctx["demo_notes"], [x for _, x in rep["notes"]])
    print(f"{a.params} {a.controller}: MSE {d['mse_percent']:.3f} px {d['px_mean']:.2f} LCS {n['matched']} played {len(n['played'])} prec {n['precision']}")
    for k in D.key_report(rep, [x["time"] for x in demo], [x["note"] for x in demo], t0):
        print("   ", k["time"], k["note"], "depth", k.get("depth_frac"), "deepest", k.get("deepest_key"), k.get("deepest_frac"))
    # y at the press bottoms: target vs executed, left eye
    st = [x for x in rep["steps"] if x["status"] == "ok"]
    tgt = np.array([x["target"] for x in st]); v = np.array([x["v"] for x in st]); vt = np.array([x["v_true"] for x in st])
    low = tgt[:, 1] > np.percentile(tgt[:, 1], 90)
    print("   at the lowest 10% of target y_L: target - true y_L mean", np.round((tgt[low, 1] - vt[low, 1]).mean(), 2), "tracked", np.round((tgt[low, 1] - v[low, 1]).mean(), 2),
          "y_R", np.round((tgt[low, 3] - vt[low, 3]).mean(), 2))
