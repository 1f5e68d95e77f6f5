"""`train`: fit the model of params.yaml on a training table, once per seed.

Seeds run in parallel processes (``train.jobs``), one torch thread each: a model this small
gains nothing from intra-op threads, so the cores are better spent on seeds. Each seed writes
``<out-dir>/seed_<n>.pt`` and a dvclive log under ``<live-dir>/seed_<n>``.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import time
from pathlib import Path


import numpy as np

from pipeline import params as P, workers
from pipeline.dataset import tables
from pipeline.errors import DataError
from pipeline.metrics import score_all
from pipeline.models import build_model, check_model_params, save_checkpoint
from pipeline.models.inference import NumpyModel
from pipeline.training.loop import fit

log = logging.getLogger(__name__)
_progress = None  # shared epoch counter, set in each worker


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file (model:, train:, cases:)")
    parser.add_argument("--train", default="data/processed/train.parquet", help="augmented training table")
    parser.add_argument("--test", default="data/processed/test.parquet", help="complete held-out table, scored every eval_every epochs")
    parser.add_argument("--out-dir", default="models/mvae", help="checkpoints go to <out-dir>/seed_<n>.pt")
    parser.add_argument("--out", help="with a single seed: write the checkpoint here instead of <out-dir>/seed_<n>.pt")
    parser.add_argument("--live-dir", default="dvclive", help="dvclive logs (training curves), one folder per seed")
    parser.add_argument("--seed", type=int, action="append", help="train only these seeds (default: train.seeds)")
    parser.add_argument("--splits", help="a folder of <split>/{train,test}.parquet (the study's prepare): every "
                                         "split's seeds in one pool, to <out-dir>/<split>/seed_<n>.pt; replaces --train/--test")


def split_jobs(prm, splits_dir) -> list[tuple[str, list[int]]]:
    """(split name, seeds) per split folder: with a test file every seed, on validation folds
    the first ``data.validation.seeds_per_fold`` of train.seeds."""
    root = Path(splits_dir)
    names = sorted(p.name for p in root.iterdir() if (p / "train.parquet").exists()) if root.is_dir() else []
    if not names:
        raise DataError(root, "no <split>/train.parquet found (run prepare first)")
    per_fold = prm.data.validation.seeds_per_fold if prm.data is not None else len(prm.train.seeds)
    return [(n, list(prm.train.seeds) if n == "test" else list(prm.train.seeds[:per_fold])) for n in names]


def _init_worker(counter) -> None:
    global _progress
    _progress = counter


def train_one(seed: int, params_path: str, train_path: str, test_path: str, out: str, live_dir: str) -> dict:
    from dvclive import Live

    prm = P.load(params_path, check_model_params)
    inputs, targets, names, _ = tables.read_augmented(train_path)
    keep = np.isin(names, prm.train_cases)  # a table of more cases serves a model trained on fewer
    if not keep.any():
        raise DataError(train_path, f"no row of the training cases {prm.train_cases}")
    inputs, targets, names = inputs[keep], targets[keep], names[keep]
    test, _, _ = tables.read_complete(test_path)
    masks = prm.case_masks
    model = build_model(prm.model, prm.source, seed=seed)
    t0 = time.perf_counter()
    with Live(dir=str(Path(live_dir) / f"seed_{seed}"), dvcyaml=None, save_dvc_exp=False, report=None) as live:
        live.log_params({"seed": seed, "model": prm.model, "train": prm.raw.get("train", {})})

        def on_epoch(epoch: int, logs: dict):
            for k in ("loss", "recon", "kl", "kl_weight", "lr"):
                live.log_metric(f"train/{k}", logs[k])
            last = epoch + 1 == prm.train.epochs
            if (epoch + 1) % prm.train.eval_every == 0 or last:
                for name, value in score_all(NumpyModel(model).mean, test, masks).items():
                    live.log_metric(f"heldout/{name}", value)
            live.next_step()
            if _progress is not None:
                with _progress.get_lock():
                    _progress.value += 1

        logs = fit(model, inputs, targets, prm.train, seed, on_epoch, source=prm.source, cases=names)
    seconds = time.perf_counter() - t0
    scores = score_all(NumpyModel(model).mean, test, masks)
    save_checkpoint(out, model, {
        "seed": seed, "params": prm.raw, "train_cases": prm.train_cases,
        "final_loss": logs["loss"], "train_seconds": seconds, "heldout": scores})
    return {"seed": seed, "seconds": seconds, "loss": logs["loss"]}


def run(args) -> int:
    from tqdm import tqdm

    prm = P.load(args.params, check_model_params)
    log.info("params %s: model %s, train %s, cases %s", prm.source, prm.model, prm.raw.get("train"), prm.train_cases)
    if args.splits:
        todo = []
        for name, seeds in split_jobs(prm, args.splits):
            seeds = [s for s in seeds if not args.seed or s in args.seed]
            split = Path(args.splits) / name
            todo += [(s, prm.source, str(split / "train.parquet"), str(split / "test.parquet"),
                      str(Path(args.out_dir) / name / f"seed_{s}.pt"), str(Path(args.live_dir) / name)) for s in seeds]
    else:
        seeds = list(args.seed or prm.train.seeds)
        if args.out and len(seeds) != 1:
            raise P.ParamError("train.seeds", f"--out names one checkpoint, but {len(seeds)} seeds are listed", prm.source)
        outs = [args.out] if args.out else [str(Path(args.out_dir) / f"seed_{s}.pt") for s in seeds]
        todo = [(s, prm.source, args.train, args.test, o, args.live_dir) for s, o in zip(seeds, outs)]
    # fail early, in the parent, on a bad table
    for job in {(j[2], j[3]) for j in todo}:
        tables.read_augmented(job[0])
        tables.read_complete(job[1])
    jobs = min(prm.train.jobs, len(todo))
    log.info("%d training(s) on %d process(es)", len(todo), jobs)
    ctx = mp.get_context("spawn")
    counter = ctx.Value("l", 0)
    total = prm.train.epochs * len(todo)
    t0 = time.perf_counter()
    results = []
    with tqdm(total=total, desc="train (epochs, all seeds)", unit="ep") as bar:
        if jobs == 1:
            _init_worker(counter)
            for job in todo:
                results.append(train_one(*job))
                bar.update(counter.value - bar.n)
        else:
            # one seed per task: no worker idles at the end; workers die with this process
            results = workers.run(train_one, todo, jobs, initializer=_init_worker, initargs=(counter,),
                                  poll=lambda: bar.update(counter.value - bar.n), labels=[f"seed {j[0]}" + (f" ({Path(j[4]).parent.name})" if args.splits else "")
                                          for j in todo])
            bar.update(counter.value - bar.n)
    for r in sorted(results, key=lambda r: r["seed"]):
        log.info("seed %d: %.1f s, final loss %.4f", r["seed"], r["seconds"], r["loss"])
    log.info("trained %d seed(s) in %.1f s wall", len(results), time.perf_counter() - t0)
    return 0
