"""How much do seeds trained as one batched graph save? (pipeline/training/batched.py)

On the real iCub training file (the study's own prepare: its validation folds), N seeds of
the study's MVAE train for a few epochs on one fold's training table, four ways:

  sequential    N x loop.fit, one after the other, one process, one thread
  batched       one fit_batched of the N seeds, one process, one thread
  2 processes   N x loop.fit in 2 worker processes (the `train` stage with batch_seeds: false)
  2 x batched   2 worker processes, each one fit_batched of N/2 seeds (the stage's default)

at each batch size of ``--batch`` (default 256 and 1024), and prints seconds per epoch (all N
seeds) and the speed-up over sequential, in two clocks: the CPU time of the training (the
process's own, what the machine's other users do not change much) and the wall time. For the
two-process ways the CPU figure is the busier worker's CPU time (the wall time on two free
cores), the wall figure the slowest worker's training (process start and imports excluded). With ``--study``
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


def warm_up(model_params: dict, cfg, members: list[tuple], batched: bool) -> None:
    """An untimed epoch of two steps, so that no way pays the first call's costs (lazy
    initialisation, kernel selection) for the others."""
    from pipeline.models import build_model
    from pipeline.training.batched import fit_batched
    from pipeline.training.loop import fit

    small = dataclasses.replace(cfg, epochs=1)
    rows = 2 * cfg.batch_size
    if batched:
        fit_batched([build_model(model_params, seed=m[0]) for m in members], [m[1][:rows] for m in members],
                    [m[2][:rows] for m in members], small, [m[0] for m in members], cases=[m[3][:rows] for m in members])
    else:
        m = members[0]
        fit(build_model(model_params, seed=m[0]), m[1][:rows], m[2][:rows], small, m[0], cases=m[3][:rows])


def train_alone(model_params: dict, cfg, members: list[tuple]) -> tuple[float, float, int]:
    """(wall, CPU seconds, pid) to train ``members`` ((seed, inputs, targets, cases)) one after the other."""
    import torch

    from pipeline.models import build_model
    from pipeline.training.loop import fit

    torch.set_num_threads(1)
    warm_up(model_params, cfg, members, batched=False)
    t, cpu = time.perf_counter(), time.process_time()
    for seed, x, y, c in members:
        fit(build_model(model_params, seed=seed), x, y, cfg, seed, cases=c)
    return time.perf_counter() - t, time.process_time() - cpu, os.getpid()


def train_batched(model_params: dict, cfg, members: list[tuple]) -> tuple[float, float, int]:
    """(wall, CPU seconds, pid) to train ``members`` as one batched graph."""
    import torch

    from pipeline.models import build_model
    from pipeline.training.batched import fit_batched

    torch.set_num_threads(1)
    seeds = [m[0] for m in members]
    warm_up(model_params, cfg, members, batched=True)
    models = [build_model(model_params, seed=s) for s in seeds]
    t, cpu = time.perf_counter(), time.process_time()
    fit_batched(models, [m[1] for m in members], [m[2] for m in members], cfg, seeds, cases=[m[3] for m in members])
    return time.perf_counter() - t, time.process_time() - cpu, os.getpid()


def on_two(fn, model_params, cfg, tasks: list[list[tuple]]) -> tuple[float, float, float]:
    """(slowest worker's training wall seconds, busier worker's CPU seconds, pool wall seconds)
    of ``fn`` over ``tasks`` on 2 processes."""
    t = time.perf_counter()
    results = workers.run(fn, [(model_params, cfg, members) for members in tasks], 2)
    pool = time.perf_counter() - t
    wall, cpu = {}, {}
    for w, c, pid in results:
        wall[pid] = wall.get(pid, 0.0) + w
        cpu[pid] = cpu.get(pid, 0.0) + c
    return max(wall.values()), max(cpu.values()), pool


def measure(label: str, model_params: dict, cfg, members: list[tuple], epochs: int) -> None:
    n = len(members)
    half = [members[: (n + 1) // 2], members[(n + 1) // 2:]]
    print(f"-- {label}: {n} trainings, batch {cfg.batch_size}, {epochs} epochs; {load()}", flush=True)
    rows = [("sequential (1 process)", *train_alone(model_params, cfg, members)[:2], None),
            ("batched (1 process)", *train_batched(model_params, cfg, members)[:2], None),
            ("2 processes, one seed per task", *on_two(train_alone, model_params, cfg, [[m] for m in members])),
            ("2 processes x batched", *on_two(train_batched, model_params, cfg, half))]
    wall0, cpu0 = rows[0][1], rows[0][2]
    print(f"   {'':32s} {'CPU s/epoch':>12s} {'speed-up':>8s} {'wall s/epoch':>13s} {'speed-up':>8s}")
    for name, wall, cpu, pool in rows:
        extra = f"   (pool wall {pool:.1f} s with start-up)" if pool is not None else ""
        print(f"   {name:32s} {cpu / epochs:12.3f} {cpu0 / cpu:7.2f}x {wall / epochs:13.3f} {wall0 / wall:7.2f}x{extra}",
              flush=True)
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
