"""How fast does training reach the paper's accuracy on the real iCub data?

Trains one seed with the study's default params (studies/icub2019/params.yaml) on the
held-out split of the authors' training file, prints the 13 numbers (Table 2's ten and the
comparison table's three, MSE% on the held-out part) every few seconds of training, then
the training time at which all 13 were at or below the paper's medians, or "not reached".
Scoring time is not counted as training time. Then the latency of reconstructing one sample
(median of 1000 calls) and of 1000 samples at once.

    python benchmarks/train_speed.py [--params studies/icub2019/params.yaml] [--seed 0] [--every 5]
"""

from __future__ import annotations

import argparse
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
from pipeline.evaluation.metrics import SCORES, score_all  # noqa: E402
from pipeline.models import build_model  # noqa: E402
from pipeline.models.inference import frozen  # noqa: E402
from pipeline.training.loop import fit, predictor  # noqa: E402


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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=str(ROOT / "studies/icub2019/params.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--every", type=float, default=5.0, help="seconds of training between scores")
    args = ap.parse_args()

    prm = P.load(args.params)
    with tempfile.TemporaryDirectory() as tmp:
        # the study's own prepare stage, into a scratch folder
        prepare(argparse.Namespace(params=args.params, out_dir=tmp))
        inputs, targets, _, _ = tables.read_augmented(Path(tmp) / "train.parquet")
        test, _, _ = tables.read_complete(Path(tmp) / "test.parquet")
    masks = prm.case_masks
    model = build_model(prm.model, prm.source, seed=args.seed)
    paper = np.array([s.paper for s in SCORES])
    print(f"params {args.params}; seed {args.seed}; {len(inputs)} training rows, {len(test)} held out; "
          f"{prm.train.epochs} epochs, batch {prm.train.batch_size}, lr {prm.train.lr}")
    print("train_s  epoch  " + " ".join(f"{s.name.replace('reconstruction_', '')[:14]:>14}" for s in SCORES))
    print("paper           " + " ".join(f"{p:14.2f}" for p in paper))

    clock = {"train": 0.0, "mark": time.perf_counter(), "next": args.every, "reached": None}

    def report(epoch: int) -> None:
        scores = np.array(list(score_all(predictor(model), test, masks).values()))
        ok = bool((scores <= paper).all())
        if ok and clock["reached"] is None:
            clock["reached"] = clock["train"]
        print(f"{clock['train']:7.1f}  {epoch:5d}  " + " ".join(f"{v:14.3f}" for v in scores)
              + f"   {int((scores <= paper).sum())}/13", flush=True)

    def on_epoch(epoch: int, logs: dict) -> None:
        now = time.perf_counter()
        clock["train"] += now - clock["mark"]
        if clock["train"] >= clock["next"] or epoch + 1 == prm.train.epochs:
            report(epoch + 1)
            clock["next"] += args.every
        clock["mark"] = time.perf_counter()  # scoring is not training time

    fit(model, inputs, targets, prm.train, args.seed, on_epoch)
    reached = clock["reached"]
    print(f"training time: {clock['train']:.1f} s for {prm.train.epochs} epochs")
    print("all 13 at or below the paper's medians: " + (f"at {reached:.1f} s of training" if reached is not None else "not reached"))

    # latency: one sample per call (a control loop), and 1000 at once; eager and frozen
    model.eval()
    torch.set_num_threads(1)
    one = torch.as_tensor(test[:1])
    batch = torch.as_tensor(np.resize(test, (1000, test.shape[1])))
    for label, f in (("eager", model), ("frozen TorchScript", frozen(model))):
        print(f"latency ({label}), 1 sample: median {median_seconds(f, one, 1000) * 1e6:.1f} us over 1000 calls "
              "(target <= 100 us)")
        print(f"latency ({label}), 1000 samples at once: median {median_seconds(f, batch, 20) * 1e3:.2f} ms over 20 calls")
    return 0


if __name__ == "__main__":
    sys.exit(main())
