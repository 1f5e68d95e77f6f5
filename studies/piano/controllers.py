"""The imitate stage's controllers on the piano target (and the babbling windows), one run each.

A research script (not a stage): builds the stage's rig (pipeline/control/imitate.py configure /
load / rig) from a params file and a checkpoint and prints each controller's MSE%, px and keys.

    PYTHONPATH=. python studies/piano/controllers.py --params params.yaml --model models/mvae/seed_0.pt \
        --controllers model,memory,cartesian_calibrated --babbling [--split validation] [--stream 1]

``--root`` holds normalisation.json, frames.parquet, test.parquet (validation.parquet) and
others/piano_human.parquet (default data/processed); ``--stream`` names the tracker-noise stream.
"""
import argparse, json, sys, time
from types import SimpleNamespace
import numpy as np
from pipeline import layout
from pipeline.control import imitate as I, scoring
from pipeline.control.loop import run_target

ap = argparse.ArgumentParser()
ap.add_argument("--params", default="params.yaml")
ap.add_argument("--model", default="models/mvae/seed_0.pt")
ap.add_argument("--root", default="data/processed")
ap.add_argument("--controllers", default="model,memory")
ap.add_argument("--babbling", action="store_true")
ap.add_argument("--stream", default="0")
ap.add_argument("--split", default="test")
ap.add_argument("--piano", type=int, default=1)
ap.add_argument("--memory-share", type=float, default=1.0, help="remember only this share of the pool's frames (every k-th)")
a = ap.parse_args()
args = SimpleNamespace(params=a.params, model=a.model, normalisation=f"{a.root}/normalisation.json",
                       frames=f"{a.root}/frames.parquet", test=f"{a.root}/test.parquet",
                       others=f"{a.root}/others/piano_human.parquet", metrics=None, out_dir=None)
s = I.configure(args); inp = I.load(args, s)
if a.split == "validation":
    # the validation windows, held out from the posture memory too (the stage's pool holds every
    # frame outside the test split, so the validation frames would be remembered)
    import dataclasses
    from pipeline.control import targets as TG
    from pipeline.dataset.tables import read_complete
    from pipeline.dataset import frames as FT
    frames, _ = FT.read(args.frames)
    _, vs, _ = read_complete(f"{a.root}/validation.parquet")
    vs = np.asarray(vs, np.int64)
    inp.babbling[:] = TG.babbling(frames, vs, s.cfg.segment_steps, s.cfg.segments, s.cfg.seed, "validation")
    smp = inp.pool["sample"].to_numpy(np.int64)
    inp = dataclasses.replace(inp, pool=inp.pool[~np.isin(smp, vs) & ~np.isin(smp, vs - 1)])
if a.memory_share < 1.0:
    import dataclasses
    keep = np.arange(len(inp.pool)) % int(round(1 / a.memory_share)) == 0
    inp = dataclasses.replace(inp, pool=inp.pool[keep])
r = I.rig(args, s, inp)
half = inp.norm.half_range[layout.BLOCKS["v_t"].slice]
ctrls = dict(r.controllers)
t = time.perf_counter()
try:
    for name in a.controllers.split(","):
        if a.piano:
            run = run_target(r.plant, ctrls[name](), inp.piano, s.cfg, None, r.cart.reach, f"{a.stream}/piano_human/{name}")
            sc = I.score([run], half)
            n = scoring.notes(inp.piano.notes, [x for _, x, _ in run.notes])
            print(f"{a.params} {a.model} piano {name}: MSE {sc['mse_percent']:.3f} px {sc['px_mean']:.2f} LCS {n['matched']}/12 "
                  f"played {len(n['played'])} prec {n['precision']} clipped {run.clipped}", flush=True)
        if a.babbling:
            runs = [run_target(r.plant, ctrls[name](), tg, s.cfg, None, r.cart.reach, f"{a.stream}/{tg.name}/{name}") for tg in inp.babbling]
            sc = I.score(runs, half)
            seg = [round(I.score([x], half)["mse_percent"], 3) for x in runs]
            print(f"   per segment MSE% {seg}", flush=True)
            print(f"   {a.params} {a.model} babbling ({a.split}, {len(runs)} segments) {name}: MSE {sc['mse_percent']:.3f} px {sc['px_mean']:.2f}", flush=True)
finally:
    r.close()
print(f"{time.perf_counter() - t:.0f} s", file=sys.stderr)
