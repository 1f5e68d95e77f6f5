"""The real-data study's trainings on the local pool and on Ray: wall time, and the same weights?

Prepares the study's splits (studies/icub2019/params.yaml: the validation folds, or the test
file where data.test_mat is set) into a scratch folder, then runs the `train` command on them
twice with ``--epochs`` epochs (default 50; the study trains 1000): ``train.executor: local``
(train.jobs processes) and ``train.executor: ray`` (a local Ray of train.jobs CPUs started for
the run, or the cluster of ``--address``). It prints each run's wall time (Ray's start and stop
included), the load average before and after (the machine may be shared), and whether every
checkpoint's weights are bit for bit the same.

    python benchmarks/executors.py [--params studies/icub2019/params.yaml] [--epochs 50] [--address auto] [--train-mat F]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import torch
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.cli import main as cli  # noqa: E402
from pipeline.models import load_checkpoint  # noqa: E402


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=str(ROOT / "studies/icub2019/params.yaml"))
    ap.add_argument("--epochs", type=int, default=50)
    ap.add_argument("--address", help="a Ray cluster to join (default: a local Ray for the run)")
    ap.add_argument("--train-mat", help="the authors' training file, if not where the params say (the study's "
                                        "fetch stage puts it there: dvc repro studies/icub2019/dvc.yaml:fetch)")
    args = ap.parse_args()
    src = Path(args.params).resolve()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        raw = yaml.safe_load(src.read_text())
        for key in ("train_mat", "test_mat"):  # the params' paths are relative to its folder
            value = (raw.get("data") or {}).get(key)
            if isinstance(value, str) and not Path(value).is_absolute():
                raw["data"][key] = str(src.parent / value)
        if args.train_mat:
            raw["data"]["train_mat"] = str(Path(args.train_mat).resolve())
        raw["train"]["epochs"] = args.epochs
        walls, models = {}, {}
        for executor in ("local", "ray"):
            raw["train"]["executor"] = executor
            raw["train"]["ray"] = {"address": args.address}
            params = tmp / f"{executor}.yaml"
            params.write_text(yaml.safe_dump(raw, sort_keys=False))
            if not (tmp / "data").exists():
                if cli(["prepare", "--params", str(params), "--out-dir", str(tmp / "data")]) != 0:
                    return 2
            before = load()
            t = time.perf_counter()
            code = cli(["train", "--params", str(params), "--splits", str(tmp / "data" / "splits"),
                        "--out-dir", str(tmp / executor), "--live-dir", str(tmp / f"live_{executor}")])
            walls[executor] = time.perf_counter() - t
            if code != 0:
                return code
            models[executor] = sorted((tmp / executor).rglob("*.pt"))
            print(f"{executor:5s}: {len(models[executor])} trainings x {args.epochs} epochs in "
                  f"{walls[executor]:.1f} s wall (load {before} -> {load()})", flush=True)
        same = len(models["local"]) == len(models["ray"]) and all(
            all(torch.equal(x, y) for x, y in zip(load_checkpoint(a)[0].state_dict().values(),
                                                  load_checkpoint(b)[0].state_dict().values()))
            for a, b in zip(models["local"], models["ray"]))
        print(f"ray / local wall: {walls['ray'] / walls['local']:.2f}; weights bit for bit the same: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
