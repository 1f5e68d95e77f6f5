"""How fast does training reach the paper's accuracy on the real iCub data?

With the study's default params (studies/icub2019/params.yaml: no test file), it trains one
seed on each validation fold of the authors' training file (the study's own prepare: whole
fragments re-chained in time held out), one after the other on one core, scores each fold's
held-out part every few seconds of training, and prints the 13 cells (Table 2's ten and the
comparison table's three) averaged over the folds, at the same training time of each fold's
model. It then prints the training time (per model) at which all 13 fold means were at or
below the paper's medians, or "not reached".

With ``--params P`` where P sets ``data.test_mat``, it trains one seed on the whole training
file and scores the test file instead (on a sequential file the authors' window, rows
100-1099, as the study does). Scoring time is not counted as training time. Then the latency
of reconstructing one sample (median of 1000 calls) and of 1000 samples at once.

    python benchmarks/train_speed.py [--params studies/icub2019/params.yaml] [--seeds 0 1 ...] [--every 5] [--epochs N]

With several ``--seeds``, each seed's table, then one line per seed: when all 13 were reached
and the worst cell's margin at the end.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline import params as P  # noqa: E402
from pipeline.dataset import tables  # noqa: E402
from pipeline.dataset.prepare import run as prepare  # noqa: E402
from pipeline.evaluation.evaluate import row_sets  # noqa: E402
from pipeline.metrics import SCORES, score_all  # noqa: E402
from pipeline.models import build_model  # noqa: E402
from pipeline.models.inference import NumpyModel  # noqa: E402
from pipeline.training.loop import fit  # noqa: E402


def median_seconds(f, x, calls: int) -> float:
    with torch.inference_mode():
        for _ in range(50):
            f(x)
        times = []
        for _ in range(calls):
            t = time.perf_counter()
            f(x)
            times.append(time.perf_counter() - t)
    return statistics.median(times)


def train_seed(seed: int, splits: dict, prm, masks, paper: np.ndarray, every: float):
    """Train ``seed`` on every split, scoring on a grid of training times; print the fold means
    on that grid and each split's margin per cell (ours / the paper's) at the end. Returns
    (time all 13 means were at or below the paper's or None, (worst cell, its ratio) at the end,
    cells at or below at the end, (the last split's model, its scored rows))."""
    grids: dict[str, list[tuple[float, int, np.ndarray]]] = {}
    last = None
    for name, (inputs, targets, cases, test) in splits.items():
        model = build_model(prm.model, prm.source, seed=seed)
        clock = {"train": 0.0, "mark": time.perf_counter(), "next": every}
        grid = grids[name] = []

        def on_epoch(epoch: int, logs: dict) -> None:
            now = time.perf_counter()
            clock["train"] += now - clock["mark"]
            if clock["train"] >= clock["next"] or epoch + 1 == prm.train.epochs:
                grid.append((clock["train"], epoch + 1,
                             np.array(list(score_all(NumpyModel(model).mean, test, masks).values()))))
                clock["next"] += every
            clock["mark"] = time.perf_counter()  # scoring is not training time

        fit(model, inputs, targets, prm.train, seed, on_epoch, cases=cases)
        print(f"seed {seed}, {name}: {clock['train']:.1f} s of training for {prm.train.epochs} epochs", flush=True)
        last = (model, test)

    names = [s.name.replace("reconstruction_", "")[:14] for s in SCORES]
    print(f"seed {seed}: the mean over {len(splits)} split(s), on a grid of training time (one core)")
    print("train_s  " + " ".join(f"{n:>14}" for n in names))
    print("paper    " + " ".join(f"{p:14.2f}" for p in paper))
    reached = None
    for k in range(min(len(g) for g in grids.values())):
        t = max(g[k][0] for g in grids.values())
        mean = np.mean([g[k][2] for g in grids.values()], axis=0)
        ok = int((mean <= paper).sum())
        if ok == len(paper) and reached is None:
            reached = t
        print(f"{t:7.1f}  " + " ".join(f"{v:14.3f}" for v in mean) + f"   {ok}/13", flush=True)
    what = "the fold means" if len(splits) > 1 else "the test file's cells"
    print(f"seed {seed}: all 13 of {what} at or below the paper's medians: "
          + (f"at {reached:.1f} s of training per model (one core)" if reached is not None else "not reached"))
    # the margin per cell at the end: each split's, and the mean's (below 1: at or below the paper)
    end = {name: g[-1][2] / paper for name, g in grids.items()}
    mean_end = np.mean([g[-1][2] for g in grids.values()], axis=0) / paper
    print(f"seed {seed}: at the end, ours / the paper's per cell (<= 1 meets it)")
    print("split    " + " ".join(f"{n:>14}" for n in names))
    for name, ratio in {**end, "mean": mean_end}.items():
        print(f"{name[:8]:8s} " + " ".join(f"{v:14.3f}" for v in ratio) + f"   {int((ratio <= 1).sum())}/13")
    w = int(np.argmax(mean_end))
    return reached, (SCORES[w].name, float(mean_end[w])), int((mean_end <= 1).sum()), last


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=str(ROOT / "studies/icub2019/params.yaml"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="train each of these seeds on every split")
    ap.add_argument("--epochs", type=int, help="instead of the params' train.epochs (a quick look)")
    ap.add_argument("--every", type=float, default=5.0, help="seconds of training between scores")
    args = ap.parse_args()

    prm = P.load(args.params)
    if args.epochs:
        prm = dataclasses.replace(prm, train=dataclasses.replace(prm.train, epochs=args.epochs))
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        # the study's own prepare stage, into a scratch folder
        prepare(argparse.Namespace(params=args.params, out_dir=tmp))
        splits = {}
        for d in sorted((Path(tmp) / "splits").iterdir()):
            inputs, targets, cases, _ = tables.read_augmented(d / "train.parquet")
            rows, _, meta = tables.read_complete(d / "test.parquet")
            scored = row_sets(rows, meta, prm.evaluate.window)
            idx = next((v for k, v in scored.items() if k.startswith("rows_")), scored["all"])
            keep = np.isin(cases, prm.train_cases)
            splits[d.name] = (inputs[keep], targets[keep], cases[keep], rows[idx])
    masks = prm.case_masks
    paper = np.array([s.paper for s in SCORES])
    first = next(iter(splits.values()))
    print(f"params {args.params}; seeds {args.seeds}; splits {list(splits)}; {len(first[0])} training rows, "
          f"{len(first[3])} scored, per split; {prm.train.epochs} epochs, batch {prm.train.batch_size}, lr {prm.train.lr}")

    results = {seed: train_seed(seed, splits, prm, masks, paper, args.every) for seed in args.seeds}
    if len(args.seeds) > 1:
        print("per seed: the time all 13 fold means were at or below the paper's, and the worst cell at the end")
        for seed, (reached, worst, ok, _) in results.items():
            print(f"  seed {seed}: " + (f"reached at {reached:.1f} s" if reached is not None else "not reached")
                  + f"; at the end {ok}/13, worst {worst[0]} at {worst[1]:.3f} x the paper")
    last = results[args.seeds[-1]][3]

    model, test = last
    # latency: one sample per call (a control loop), and 1000 at once; eager and frozen
    model.eval()
    torch.set_num_threads(1)
    one = torch.as_tensor(test[:1])
    batch = torch.as_tensor(np.resize(test, (1000, test.shape[1])))
    # the frozen graph as NumpyModel(frozen=True) runs it (tensors in, without its numpy ends)
    for label, f in (("eager", model), ("frozen TorchScript", NumpyModel(model, frozen=True).graph)):
        print(f"latency ({label}), 1 sample: median {median_seconds(f, one, 1000) * 1e6:.1f} us over 1000 calls "
              "(target <= 100 us)")
        print(f"latency ({label}), 1000 samples at once: median {median_seconds(f, batch, 20) * 1e3:.2f} ms over 20 calls")
    return 0


if __name__ == "__main__":
    sys.exit(main())
