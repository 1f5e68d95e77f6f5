"""Worker processes: one way to run tasks in a pool, for every stage that has one.

- A worker's PipelineError reaches the parent unchanged (the errors pickle), so the CLI prints
  the same ``error:`` line as with one process; the first error stops the other workers at
  once instead of after their work.
- A worker that dies without an answer (killed, out of memory, a crash in C code) is a
  WorkerError naming the task, not a BrokenProcessPool traceback.
- Workers die with their parent: on Linux the kernel sends them SIGKILL when the parent dies
  (``prctl(PR_SET_PDEATHSIG)``), and on every system a thread polls the parent's pid. The
  multiprocessing resource tracker then sees its last user gone and exits too.
- The files a task writes with ``pipeline.io.atomic_path`` join the parent's transaction: a
  stage whose later task fails leaves none of the earlier tasks' outputs.
"""

from __future__ import annotations

import concurrent.futures as cf
from concurrent.futures.process import BrokenProcessPool
import ctypes
import ctypes.util
import importlib
import multiprocessing
import os
import signal
import sys
import threading
import time
from typing import Any, Callable, Iterable, Sequence

from pipeline import io
from pipeline.errors import WorkerError

PR_SET_PDEATHSIG = 1
_POLL_SECONDS = 0.5


def die_with_parent(parent_pid: int) -> None:
    """Make this process exit when ``parent_pid`` (its parent) is gone."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the line above
        os._exit(1)

    def watch():
        while True:
            time.sleep(_POLL_SECONDS)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _init(parent_pid: int, initializer: str | None, initargs) -> None:
    """First thing in a worker: die with the parent; only then import the stage's modules
    (torch, OpenCV: seconds on a busy machine) and run its initializer."""
    die_with_parent(parent_pid)
    # Ctrl-C reaches the whole process group: the parent stops the workers (and reports once)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if initializer is not None:
        module, _, name = initializer.partition(":")
        fn = importlib.import_module(module)
        for part in name.split("."):
            fn = getattr(fn, part)
        fn(*initargs)


def _call(fn, args) -> tuple[Any, list]:
    """Run one task; its outputs stay in place, journaled for the parent's transaction."""
    with io.transaction(keep=True) as tx:
        result = fn(*args)
    return result, tx.journal


def run(fn: Callable, tasks: Sequence[tuple], processes: int, initializer: Callable | None = None,
        initargs: Iterable = (), poll: Callable[[], None] | None = None, labels: Sequence[str] | None = None) -> list:
    """``[fn(*t) for t in tasks]`` in up to ``processes`` fresh (spawned) processes, in order.

    ``poll`` runs in the parent about twice a second while the tasks run (a progress bar).
    ``labels`` name the tasks in a WorkerError (default: the task's index).
    """
    tasks = list(tasks)
    if not tasks:
        return []
    ctx = multiprocessing.get_context("spawn")  # no forked OpenCV / pyarrow / torch state
    # the initializer goes by name: a worker imports nothing heavy before it can die with us
    init_name = None if initializer is None else f"{initializer.__module__}:{initializer.__qualname__}"
    pool = cf.ProcessPoolExecutor(max_workers=max(1, min(processes, len(tasks))), mp_context=ctx,
                                  initializer=_init, initargs=(os.getpid(), init_name, tuple(initargs)))
    futures = [pool.submit(_call, fn, t) for t in tasks]
    journals: list[list] = []
    try:
        pending = set(futures)
        while pending:
            done, pending = cf.wait(pending, timeout=_POLL_SECONDS, return_when=cf.FIRST_EXCEPTION)
            if poll is not None:
                poll()
            for f in done:
                if f.exception() is None:
                    journals.append(f.result()[1])
            failed = [f for f in done if f.exception() is not None]
            if failed:
                f = failed[0]
                exc = f.exception()
                if isinstance(exc, BrokenProcessPool):
                    i = futures.index(f)
                    label = labels[i] if labels else f"task {i}"
                    raise WorkerError(f"a worker process died while running {label} "
                                      f"({fn.__name__}): killed, out of memory or crashed") from None
                raise exc
    except BaseException:
        _stop(pool)
        for j in journals:
            io.rollback(j)
        raise
    pool.shutdown(wait=True)
    for j in journals:
        io.adopt(j)
    return [f.result()[0] for f in futures]


def _stop(pool: cf.ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the running workers now."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.kill()
    for p in procs:
        p.join(timeout=5)
