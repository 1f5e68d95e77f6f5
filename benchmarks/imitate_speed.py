"""Where a control step of the imitate stage spends its time.

    .venv/bin/python benchmarks/imitate_speed.py [--params params.yaml] [--model models/mvae/seed_0.pt] [--steps 50]

The stage's own rig (``pipeline/control/imitate.py``: configure, load, rig: the same plant,
trackers, posture memory and controllers, from the same files as ``dvc.yaml``'s imitate stage),
and each of its controllers run with the stage's ``run_target`` on the first babbling window
and on the first ``--steps`` steps of the pianist's demonstration. One step = the controller
plans (the model's inverse and refinement, the memory's recall, or the Cartesian triangulation
+ IK), the physics runs one sample (the control updates x the physics steps), and the eyes
render and the trackers measure. Prints ms per step of each part ("of which render": the two
eyes' images alone, part of "observe"), and the steps the stage runs in all, so the stage's
time on one core follows.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from types import SimpleNamespace

import torch

from pipeline.control import imitate as I
from pipeline.control.loop import run_target


class Clock:
    """Wraps a callable, adding its wall time to ``totals[key]``."""

    def __init__(self, totals: dict, key: str, f):
        self.totals, self.key, self.f = totals, key, f

    def __call__(self, *a, **k):
        t = time.perf_counter()
        try:
            return self.f(*a, **k)
        finally:
            self.totals[self.key] += time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--model", default="models/mvae/seed_0.pt", help="one checkpoint of the train stage")
    ap.add_argument("--root", default="data/processed", help="normalisation.json, frames.parquet, test.parquet, others/")
    ap.add_argument("--steps", type=int, default=50, help="steps of the piano target timed (the babbling window: all)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    stage = SimpleNamespace(params=args.params, model=args.model, normalisation=f"{args.root}/normalisation.json",
                            frames=f"{args.root}/frames.parquet", test=f"{args.root}/test.parquet",
                            others=f"{args.root}/others/piano_human.parquet", metrics=None, out_dir=None)
    s = I.configure(stage)
    inp = I.load(stage, s)
    r = I.rig(stage, s, inp)
    targets = [inp.babbling[0]]
    if inp.piano is not None:
        targets.append(dataclasses.replace(inp.piano, **{f: getattr(inp.piano, f)[:args.steps + 1]
                                                          for f in ("sample", "time", "v", "heard")
                                                          if getattr(inp.piano, f) is not None}))
    plant = r.plant
    try:
        for tgt in targets:
            for name, make in r.controllers:
                t = {"plan": 0.0, "physics": 0.0, "observe": 0.0, "of which render": 0.0}
                ctrl = make()
                plan, act, observe, look = ctrl.plan, plant.act, plant.observe, plant.view.look
                ctrl.plan = Clock(t, "plan", plan)
                plant.act, plant.observe = Clock(t, "physics", act), Clock(t, "observe", observe)
                plant.view.look = Clock(t, "of which render", look)
                try:
                    t0 = time.perf_counter()
                    run = run_target(plant, ctrl, tgt, s.cfg, None, r.cart.reach, f"benchmark/{tgt.name}/{name}")
                    wall = time.perf_counter() - t0
                finally:
                    plant.act, plant.observe, plant.view.look = act, observe, look
                steps = max(len(run.rows), 1)
                print(f"{tgt.name[:16]:16s} {name:22s} ms/step: "
                      + ", ".join(f"{k} {1000 * v / steps:.2f}" for k, v in t.items())
                      + f"; wall {1000 * wall / steps:.1f} ({steps / wall:.1f} steps/s)", flush=True)
    finally:
        r.close()
    n = len(r.controllers)
    babbling = sum(len(x.v) - 1 for x in inp.babbling) * n
    piano = (len(inp.piano.v) - 1) * n if inp.piano is not None else 0
    print(f"the stage runs {babbling} babbling steps and {piano} piano steps per repetition ({n} controllers), "
          f"one repetition per seed of train.seeds, on imitate.jobs = {s.cfg.jobs} processes")


if __name__ == "__main__":
    main()
