"""How much do seeds trained as one batched graph save? (pipeline/training/batched.py)

On the real iCub training file (the study's own prepare: its validation folds), N seeds of
the study's MVAE train for a few epochs on one fold's training table, four ways:

  sequential    N x loop.fit, one after the other, one process, one thread
  batched       one fit_batched of the N seeds, one process, one thread
  2 processes   N x loop.fit in 2 worker processes (the `train` stage with batch_seeds: false)
  2 x batched   2 worker processes, each one fit_batched of N/2 seeds (the stage's default)

at each batch size of ``--batch`` (default 256 and 1024), and prints seconds per epoch (all N
seeds) and the speed-up over sequential. The worker figures are the slowest worker's training
time (process start and imports excluded), and the pool's wall time beside. With ``--study``
it also times the study's own layout: every fold x the first ``seeds_per_fold`` seeds, on 2
processes, one seed per task against 2 batched groups (folds mixed in a group). The load
average is printed before and after each measurement: the machine is shared.

    python benchmarks/batched_train.py [--params studies/icub2019/params.yaml] [--seeds 10] [--epochs 3]
        [--batch 256 1024] [--study]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline import params as P, workers  # noqa: E402
from pipeline.dataset import tables  # noqa: E402
from pipeline.dataset.prepare import run as prepare  # noqa: E402


def load() -> str:
    return "load %.2f %.2f %.2f" % os.getloadavg()


def train_alone(model_params: dict, cfg, members: list[tuple]) -> float:
    """Seconds to train ``members`` ((seed, inputs, targets, cases)) one after the other."""
    import torch

    from pipeline.models import build_model
    from pipeline.training.loop import fit

    torch.set_num_threads(1)
    t = time.perf_counter()
    for seed, x, y, c in members:
        fit(build_model(model_params, seed=seed), x, y, cfg, seed, cases=c)
    return time.perf_counter() - t


def train_batched(model_params: dict, cfg, members: list[tuple]) -> float:
    """Seconds to train ``members`` as one batched graph."""
    import torch

    from pipeline.models import build_model
    from pipeline.training.batched import fit_batched

    torch.set_num_threads(1)
    seeds = [m[0] for m in members]
    models = [build_model(model_params, seed=s) for s in seeds]
    t = time.perf_counter()
    fit_batched(models, [m[1] for m in members], [m[2] for m in members], cfg, seeds, cases=[m[3] for m in members])
    return time.perf_counter() - t


def on_two(fn, model_params, cfg, tasks: list[list[tuple]]) -> tuple[float, float]:
    """(slowest worker's training seconds, pool wall seconds) of ``fn`` over ``tasks`` on 2 processes."""
    t = time.perf_counter()
    seconds = workers.run(fn, [(model_params, cfg, members) for members in tasks], 2)
    wall = time.perf_counter() - t
    per_worker = [sum(seconds[i::2]) for i in range(2)]  # tasks alternate over 2 workers (about)
    return max(per_worker), wall


def measure(label: str, model_params: dict, cfg, members: list[tuple], epochs: int) -> None:
    n = len(members)
    half = [members[: (n + 1) // 2], members[(n + 1) // 2:]]
    print(f"-- {label}: {n} trainings, batch {cfg.batch_size}, {epochs} epochs; {load()}", flush=True)
    base = train_alone(model_params, cfg, members)
    rows = [("sequential (1 process)", base, None)]
    rows.append(("batched (1 process)", train_batched(model_params, cfg, members), None))
    rows.append(("2 processes, one seed per task", *on_two(train_alone, model_params, cfg, [[m] for m in members])))
    rows.append(("2 processes x batched", *on_two(train_batched, model_params, cfg, half)))
    for name, seconds, wall in rows:
        extra = f"   (pool wall {wall:.1f} s)" if wall is not None else ""
        print(f"   {name:32s} {seconds / epochs:7.3f} s/epoch for all {n}  {base / seconds:5.2f}x{extra}", flush=True)
    print(f"   {load()}", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=str(ROOT / "studies/icub2019/params.yaml"))
    ap.add_argument("--seeds", type=int, default=10, help="N seeds (0..N-1) on one fold")
    ap.add_argument("--epochs", type=int, default=3, help="epochs timed (the figures are per epoch)")
    ap.add_argument("--batch", type=int, nargs="+", default=[256, 1024])
    ap.add_argument("--fold", default="fold_0", help="the split whose training table the N seeds train on")
    ap.add_argument("--study", action="store_true", help="also the study's layout: every fold x seeds_per_fold")
    args = ap.parse_args()

    prm = P.load(args.params)
    with tempfile.TemporaryDirectory() as tmp:
        prepare(argparse.Namespace(params=args.params, out_dir=tmp))
        splits = {}
        for d in sorted((Path(tmp) / "splits").iterdir()):
            inputs, targets, cases, _ = tables.read_augmented(d / "train.parquet")
            keep = np.isin(cases, prm.train_cases)
            splits[d.name] = (inputs[keep], targets[keep], cases[keep])
    if args.fold not in splits:
        raise SystemExit(f"--fold {args.fold}: the splits are {sorted(splits)}")
    x, y, c = splits[args.fold]
    print(f"params {args.params}; model {prm.model}; {args.fold}: {len(x)} training rows; "
          f"{os.cpu_count()} cores; {load()}", flush=True)
    for bs in args.batch:
        cfg = dataclasses.replace(prm.train, epochs=args.epochs, batch_size=bs, threads=1)
        measure(f"{args.seeds} seeds on {args.fold}", prm.model, cfg, [(s, x, y, c) for s in range(args.seeds)],
                args.epochs)
        if args.study:
            per_fold = prm.data.validation.seeds_per_fold if prm.data is not None else 1
            members = [(s, *splits[name]) for name in splits for s in prm.train.seeds[:per_fold]]
            measure(f"the study's layout ({len(splits)} splits x {per_fold} seeds)", prm.model, cfg, members,
                    args.epochs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
