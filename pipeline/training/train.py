"""`train`: fit the model of params.yaml on a training table, once per seed.

Trainings run in parallel processes (``train.jobs``), one torch thread each: a model this
small gains nothing from intra-op threads, so the cores are better spent on seeds. With
``train.batch_seeds`` (the default) the trainings (the seeds, or with ``--splits`` every
split's seeds) go in ``train.jobs`` groups, and each group trains in one process as one
batched graph (``pipeline/training/batched.py``: each seed as it would train alone, to float
rounding); a model that cannot be batched exactly trains one seed per task, and the log says
why. Each seed writes ``<out-dir>/seed_<n>.pt`` and a dvclive log under ``<live-dir>/seed_<n>``.
"""

from __future__ import annotations

import contextlib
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
from pipeline.training.batched import fit_batched, why_not_batchable
from pipeline.training.loop import fit

log = logging.getLogger(__name__)
_progress = None  # shared epoch counter, set in each worker


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file (model:, train:, cases:)")
    parser.add_argument("--train", default="data/processed/train.parquet", help="augmented training table")
    parser.add_argument("--validation", default="data/processed/validation.parquet",
                        help="complete validation table (the dataset stage's), scored every eval_every epochs: the "
                             "training curves; the test split is never read here, it is scored once, at the end")
    parser.add_argument("--out-dir", default="models/mvae", help="checkpoints go to <out-dir>/seed_<n>.pt")
    parser.add_argument("--out", help="with a single seed: write the checkpoint here instead of <out-dir>/seed_<n>.pt")
    parser.add_argument("--live-dir", default="dvclive", help="dvclive logs (training curves), one folder per seed")
    parser.add_argument("--seed", type=int, action="append", help="train only these seeds (default: train.seeds)")
    parser.add_argument("--splits", help="a folder of <split>/{train,test}.parquet (the study's prepare): every "
                                         "split's seeds in one pool, to <out-dir>/<split>/seed_<n>.pt; replaces --train/--validation")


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


def _training_data(prm, train_path: str, heldout_path: str):
    """(inputs, targets, case names) of the training cases' rows, and the held-out rows the
    curves are scored on: the validation split (with --splits, the study's held-out fold)."""
    inputs, targets, names, _ = tables.read_augmented(train_path)
    keep = np.isin(names, prm.train_cases)  # a table of more cases serves a model trained on fewer
    if not keep.any():
        raise DataError(train_path, f"no row of the training cases {prm.train_cases}")
    heldout, _, _ = tables.read_complete(heldout_path)
    return inputs[keep], targets[keep], names[keep], heldout


def _open_live(stack: contextlib.ExitStack, prm, seed: int, live_dir: str):
    from dvclive import Live

    live = stack.enter_context(Live(dir=str(Path(live_dir) / f"seed_{seed}"), dvcyaml=None, save_dvc_exp=False,
                                    report=None))
    live.log_params({"seed": seed, "model": prm.model, "train": prm.raw.get("train", {})})
    return live


def _log_epoch(live, prm, epoch: int, logs: dict, model, heldout, masks) -> None:
    """The epoch's losses (and every ``eval_every`` epochs the held-out scores) as dvclive's
    step ``epoch``. The step is set, not advanced with ``next_step``: that call re-reads every
    TSV the run has written to build a DVC Studio payload, even with Studio off, so it grew
    with the epochs (8.7 ms an epoch at 300 epochs, about a tenth of a training's time); the
    summary is written once, when the Live closes."""
    live.step = epoch
    for k in ("loss", "recon", "kl", "kl_weight", "lr"):
        live.log_metric(f"train/{k}", logs[k])
    if (epoch + 1) % prm.train.eval_every == 0 or epoch + 1 == prm.train.epochs:
        for name, value in score_all(NumpyModel(model).mean, heldout, masks).items():
            live.log_metric(f"heldout/{name}", value)


def _count_epochs(n: int) -> None:
    if _progress is not None:
        with _progress.get_lock():
            _progress.value += n


def train_one(seed: int, params_path: str, train_path: str, heldout_path: str, out: str, live_dir: str) -> dict:
    prm = P.load(params_path, check_model_params)
    inputs, targets, names, heldout = _training_data(prm, train_path, heldout_path)
    masks = prm.case_masks
    model = build_model(prm.model, prm.source, seed=seed)
    t0 = time.perf_counter()
    with contextlib.ExitStack() as stack:
        live = _open_live(stack, prm, seed, live_dir)

        def on_epoch(epoch: int, logs: dict):
            _log_epoch(live, prm, epoch, logs, model, heldout, masks)
            _count_epochs(1)

        logs = fit(model, inputs, targets, prm.train, seed, on_epoch, source=prm.source, cases=names)
    seconds = time.perf_counter() - t0
    scores = score_all(NumpyModel(model).mean, heldout, masks)
    save_checkpoint(out, model, {
        "seed": seed, "params": prm.raw, "train_cases": prm.train_cases,
        "final_loss": logs["loss"], "train_seconds": seconds, "heldout": scores})
    return {"seed": seed, "seconds": seconds, "loss": logs["loss"]}


def train_group(group: list[tuple]) -> list[dict]:
    """The trainings ``group`` (train_one's arguments, one params file) as one batched graph:
    the same checkpoints and dvclive logs as train_one's, one per seed. Each checkpoint's
    ``train_seconds`` is the group's wall time over its size (the cost of one training), and
    ``train_batch`` says how many trained together in how long."""
    prm = P.load(group[0][1], check_model_params)
    tables_of: dict = {}  # several seeds of one split share its tables
    for j in group:
        if (j[2], j[3]) not in tables_of:
            tables_of[(j[2], j[3])] = _training_data(prm, j[2], j[3])
    data = [tables_of[(j[2], j[3])] for j in group]
    seeds = [j[0] for j in group]
    masks = prm.case_masks
    models = [build_model(prm.model, prm.source, seed=s) for s in seeds]
    t0 = time.perf_counter()
    with contextlib.ExitStack() as stack:
        lives = [_open_live(stack, prm, j[0], j[5]) for j in group]

        def on_epoch(epoch: int, logs: list[dict]):
            for live, member, model, d in zip(lives, logs, models, data):
                _log_epoch(live, prm, epoch, member, model, d[3], masks)
            _count_epochs(len(group))

        logs = fit_batched(models, [d[0] for d in data], [d[1] for d in data], prm.train, seeds, on_epoch,
                           source=prm.source, cases=[d[2] for d in data])
    wall = time.perf_counter() - t0
    results = []
    for j, model, member, d in zip(group, models, logs, data):
        scores = score_all(NumpyModel(model).mean, d[3], masks)
        save_checkpoint(j[4], model, {
            "seed": j[0], "params": prm.raw, "train_cases": prm.train_cases, "final_loss": member["loss"],
            "train_seconds": wall / len(group), "train_batch": {"size": len(group), "wall_seconds": wall},
            "heldout": scores})
        results.append({"seed": j[0], "seconds": wall / len(group), "loss": member["loss"]})
    return results


def plan_groups(todo: list[tuple], rows: dict, prm) -> tuple[list[list[tuple]], str | None]:
    """The batched groups of the trainings ``todo`` (train_one's arguments), about
    ``train.jobs`` of them, or ([], why) when the model cannot be batched or there is nothing
    to gain (``train.batch_seeds`` off, a single training). ``rows``: the training rows of each
    (train, test) pair of tables. Trainings whose batch (min(batch_size, rows)) differs cannot
    share a group; the rest are cut into consecutive groups of (nearly) equal size."""
    cfg = prm.train
    if not cfg.batch_seeds:
        return [], "train.batch_seeds is false"
    jobs = max(1, min(cfg.jobs, len(todo)))
    if len(todo) <= jobs:
        return [], f"{len(todo)} training(s) on {jobs} process(es): nothing to batch"
    inputs, targets, _, _ = rows[(todo[0][2], todo[0][3])]
    why = why_not_batchable(build_model(prm.model, prm.source, seed=todo[0][0]), inputs, targets, cfg)
    if why is not None:
        return [], f"model {prm.model.get('name')} cannot train batched: {why}"
    classes: dict[int, list[tuple]] = {}
    for job in todo:
        classes.setdefault(min(cfg.batch_size, len(rows[(job[2], job[3])][0])), []).append(job)
    groups = []
    for members in classes.values():
        k = max(1, round(jobs * len(members) / len(todo)))
        bounds = [round(i * len(members) / k) for i in range(k + 1)]  # k consecutive groups, sizes within 1
        groups += [members[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    return groups, None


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
        todo = [(s, prm.source, args.train, args.validation, o, args.live_dir) for s, o in zip(seeds, outs)]
    # fail early, in the parent, on a bad table
    data = {}
    for job in sorted({(j[2], j[3]) for j in todo}):
        data[job] = _training_data(prm, *job)
    groups, why = plan_groups(todo, data, prm)
    del data
    if groups:
        tasks, fn = [(g,) for g in groups], train_group
        labels = [", ".join(f"seed {j[0]}" + (f" ({Path(j[4]).parent.name})" if args.splits else "") for j in g)
                  for g in groups]
        log.info("%d training(s) in %d batched group(s) of %s", len(todo), len(groups),
                 "/".join(str(len(g)) for g in groups))
    else:
        tasks, fn = todo, train_one
        labels = [f"seed {j[0]}" + (f" ({Path(j[4]).parent.name})" if args.splits else "") for j in todo]
        if why and len(todo) > 1:
            log.info("one training per task: %s", why)
    jobs = min(prm.train.jobs, len(tasks))
    log.info("%d training(s) on %d %s", len(todo), jobs,
             "Ray CPU(s) at most" if prm.train.executor == "ray" else "process(es)")
    ctx = mp.get_context("spawn")
    counter = ctx.Value("l", 0)
    total = prm.train.epochs * len(todo)
    t0 = time.perf_counter()
    results = []
    with tqdm(total=total, desc="train (epochs, all seeds)", unit="ep") as bar:
        if prm.train.executor == "ray":
            from pipeline.training import remote

            results = remote.run(fn, tasks, prm, labels, on_done=bar.update)
        elif jobs == 1:
            _init_worker(counter)
            for task in tasks:
                results.append(fn(*task))
                bar.update(counter.value - bar.n)
        else:
            # one task per seed (or per batched group); workers die with this process
            results = workers.run(fn, tasks, jobs, initializer=_init_worker, initargs=(counter,),
                                  poll=lambda: bar.update(counter.value - bar.n), labels=labels)
            bar.update(counter.value - bar.n)
    if groups:
        results = [r for group in results for r in group]
    for r in sorted(results, key=lambda r: r["seed"]):
        log.info("seed %d: %.1f s, final loss %.4f", r["seed"], r["seconds"], r["loss"])
    log.info("trained %d seed(s) in %.1f s wall", len(results), time.perf_counter() - t0)
    return 0
