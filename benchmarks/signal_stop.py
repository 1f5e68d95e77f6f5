"""How fast a stage and its workers stop on SIGINT / SIGTERM: babble (its render worker),
track and train (two pool workers each), on the inputs of tests/test_signals.py.

    .venv/bin/python benchmarks/signal_stop.py [--repeats 3] [--stages train ...]

Per stage and signal, the seconds from the signal to each step of the stop:
- ``stopped``: the stage's one line (``interrupted (SIGINT): ...`` / ``terminated (SIGTERM): ...``)
  on stderr; by then its pool or render workers are killed and joined, its temporary files
  removed and its outputs put back;
- ``exit``: the process gone (python -m pipeline skips the interpreter's teardown after a signal:
  pipeline.cli.exit_process);
- ``children gone``: the last of its child processes gone (the workers, and multiprocessing's
  resource tracker, which ends when the stage does);
and the exit code and whether anything was left at the outputs. The last lines: the median and
the largest of each column per stage.
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.test_reliability import _alive, _children  # noqa: E402
from tests.test_signals import WORKERS, _argv, inputs  # noqa: E402

STAGES = ("babble", "track", "train")


def once(stage: str, sig: int, d: Path, out: Path, delay: float) -> tuple[int, float, float, float, int]:
    parent = subprocess.Popen([sys.executable, "-m", "pipeline", *_argv(stage, d, "long", out)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    said: list[float] = []

    def read():  # the time the stage's stop line arrives
        for line in parent.stderr:
            if b"interrupted (SIGINT)" in line or b"terminated (SIGTERM)" in line:  # after a progress bar's \r
                said.append(time.perf_counter())

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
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
    t_children = time.perf_counter() - t0
    reader.join(timeout=5)
    t_said = said[0] - t0 if said else float("nan")
    left = len([p for p in out.rglob("*") if p.is_file()]) if out.exists() else 0
    return parent.returncode, t_said, t_exit, t_children, left


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--stages", nargs="+", choices=STAGES, default=list(STAGES))
    args = ap.parse_args()

    class _Factory:  # the fixture's tmp_path_factory
        def mktemp(self, name):
            return Path(tempfile.mkdtemp(prefix=f"{name}-"))

    d = inputs.__wrapped__(_Factory())
    print(f"{'stage':7s} {'signal':8s} {'code':>4s} {'stopped s':>9s} {'exit s':>7s} {'children gone s':>15s} "
          f"{'files left':>10s}")
    rows: dict[str, list[tuple[float, float, float]]] = {}
    for stage in args.stages:
        for sig in (signal.SIGINT, signal.SIGTERM):
            for k in range(args.repeats):
                out = Path(tempfile.mkdtemp(prefix="out-")) / "out"
                rc, t_said, t_exit, t_children, left = once(stage, sig, d, out, 0.3 + 0.3 * k)
                rows.setdefault(stage, []).append((t_said, t_exit, t_children))
                print(f"{stage:7s} {signal.Signals(sig).name:8s} {rc:4d} {t_said:9.2f} {t_exit:7.2f} "
                      f"{t_children:15.2f} {left:10d}", flush=True)
    for stage, r in rows.items():
        cols = list(zip(*r))
        print(f"{stage:7s} median   {'':4s} " + " ".join(f"{statistics.median(c):{w}.2f}" for c, w in zip(cols, (9, 7, 15))))
        print(f"{stage:7s} max      {'':4s} " + " ".join(f"{max(c):{w}.2f}" for c, w in zip(cols, (9, 7, 15))))


if __name__ == "__main__":
    main()
