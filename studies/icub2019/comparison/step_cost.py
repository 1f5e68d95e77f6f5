"""The cost of each comparison model's training, measured so that it holds on a busy machine.

For each model's params file (this folder's ``<model>.yaml``, ``../params.yaml`` for the MVAE)
and each batch size: a few epochs of the real training loop on the model's prepared training
table (``runs/<model>/data``, from ``dvc repro``), one thread, and the *fastest* epoch of them
in CPU seconds of the process, which other processes inflate far less than the wall time);
and the fastest of three held-out scorings
(``score_all``, which training runs at every ``eval_every`` and at the end). Printed: per
model and batch size the fastest epoch, the seconds of one seed's training projected from it
(epochs x fastest epoch + scorings), the score's seconds.

    cd studies/icub2019/comparison && python step_cost.py [--models vae poe] [--batch 256 512] [--epochs 12]

The projection is one process alone on a quiet core; two seeds at once on the two cores run at
about 1/1.37 of that speed each (measured: the MVAE's 62 s alone against 85 s two at a time).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import torch

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[2]))

from pipeline import params as P  # noqa: E402
from pipeline.dataset import tables  # noqa: E402
from pipeline.metrics import score_all  # noqa: E402
from pipeline.models import build_model, check_model_params  # noqa: E402
from pipeline.models.inference import NumpyModel  # noqa: E402
from pipeline.training.loop import fit  # noqa: E402

MODELS = ("mvae", "vae", "vae_aug", "droniou", "droniou_aug", "ffnets", "ffnets_mean", "poe", "mopoe")


def paths(model: str) -> tuple[Path, Path]:
    if model == "mvae":
        return HERE.parent / "params.yaml", HERE.parent / "data"
    return HERE / f"{model}.yaml", HERE / "runs" / model / "data"


def fastest_epoch(prm: P.Params, inputs, targets, batch: int, epochs: int) -> float:
    model = build_model(prm.model, prm.source, seed=0)
    # the recipe's schedule, over `epochs`: the same steps per epoch as the real run
    cfg = dataclasses.replace(prm.train, epochs=epochs, batch_size=batch, threads=1)
    # CPU seconds of this process (one thread): the time the scheduler gave to other processes
    # does not count, so that a busy machine inflates it far less than the wall time
    stamps = [time.process_time()]
    fit(model, inputs, targets, cfg, 0, lambda epoch, logs: stamps.append(time.process_time()))
    return min(b - a for a, b in zip(stamps[1:], stamps[2:]))  # the first epoch warms up


def fastest_score(prm: P.Params, test) -> float:
    model = build_model(prm.model, prm.source, seed=0)
    best = float("inf")
    for _ in range(3):
        t0 = time.process_time()
        score_all(NumpyModel(model).mean, test, prm.case_masks)
        best = min(best, time.process_time() - t0)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=list(MODELS), choices=MODELS)
    ap.add_argument("--batch", nargs="+", type=int, default=[256])
    ap.add_argument("--epochs", type=int, default=12, help="epochs timed per model and batch size")
    args = ap.parse_args()
    torch.set_num_threads(1)
    print("| model | batch | steps / epoch | fastest epoch ms | ms / step | epochs | scorings | score s "
          "| projected train s (alone) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in args.models:
        params_path, data = paths(name)
        prm = P.load(params_path, check_model_params)
        inputs, targets, _, _ = tables.read_augmented(data / "train.parquet")
        test, _, _ = tables.read_complete(data / "test.parquet")
        score = fastest_score(prm, test)
        # train.py scores every eval_every epochs, at the last epoch and once more at the end
        scorings = len(range(prm.train.eval_every - 1, prm.train.epochs, prm.train.eval_every)) + 1
        scorings += (prm.train.epochs % prm.train.eval_every != 0)
        for batch in args.batch:
            ep = fastest_epoch(prm, inputs, targets, batch, args.epochs)
            steps = max(len(inputs) // min(batch, len(inputs)), 1)
            total = prm.train.epochs * ep + scorings * score
            print(f"| {name} | {batch} | {steps} | {1e3 * ep:.1f} | {1e3 * ep / steps:.2f} | {prm.train.epochs} "
                  f"| {scorings} | {score:.2f} | {total:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
