"""How fast a stage and its workers stop on SIGINT / SIGTERM: babble (its render worker),
track and train (two pool workers each), on the inputs of tests/test_signals.py.

    .venv/bin/python benchmarks/signal_stop.py [--repeats 3]

Per stage and signal: the exit code, the seconds from the signal to the stage's exit and to
the last worker gone, and whether anything was left at the outputs.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.test_reliability import _alive, _children  # noqa: E402
from tests.test_signals import WORKERS, _argv, inputs  # noqa: E402


def once(stage: str, sig: int, d: Path, out: Path, delay: float) -> tuple[int, float, float, int]:
    parent = subprocess.Popen([sys.executable, "-m", "pipeline", *_argv(stage, d, "long", out)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seen: set[int] = set()
    while len(seen) < WORKERS[stage] and parent.poll() is None:
        seen |= _children(parent.pid)
        time.sleep(0.02)
    time.sleep(delay)
    seen |= _children(parent.pid)
    t0 = time.perf_counter()
    parent.send_signal(sig)
    parent.wait()
    t_exit = time.perf_counter() - t0
    while any(_alive(p) for p in seen):
        time.sleep(0.01)
    t_workers = time.perf_counter() - t0
    left = len([p for p in out.rglob("*") if p.is_file()]) if out.exists() else 0
    return parent.returncode, t_exit, t_workers, left


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    class _Factory:  # the fixture's tmp_path_factory
        def mktemp(self, name):
            return Path(tempfile.mkdtemp(prefix=f"{name}-"))

    d = inputs.__wrapped__(_Factory())
    print(f"{'stage':7s} {'signal':8s} {'exit':>4s} {'to exit s':>9s} {'workers gone s':>14s} {'files left':>10s}")
    for stage in ("babble", "track", "train"):
        for sig in (signal.SIGINT, signal.SIGTERM):
            for k in range(args.repeats):
                out = Path(tempfile.mkdtemp(prefix="out-")) / "out"
                rc, t_exit, t_workers, left = once(stage, sig, d, out, 0.3 + 0.3 * k)
                print(f"{stage:7s} {signal.Signals(sig).name:8s} {rc:4d} {t_exit:9.2f} {t_workers:14.2f} {left:10d}")


if __name__ == "__main__":
    main()
