"""``train.executor: ray``: the same training tasks as the local pool, as Ray tasks.

Each task (one seed, or one batched group of seeds: ``train.py``'s ``train_one`` /
``train_group``) runs in a Ray worker that may sit on another machine, so it shares no file
system with the driver: the task's input files (the params file, with the one its
``data: {from: ...}`` names, and the training and held-out tables) travel as bytes in Ray's
object store, the worker rebuilds them under a scratch folder in the same relative layout, runs
the task there with one torch thread as the local pool does, and sends back every file it
wrote (the checkpoint, the dvclive log). The driver writes them at their final paths only
once every task has succeeded, each file through the atomic writer, so a failed or
interrupted run leaves no checkpoint behind. Same arithmetic, same order: the weights are
bit for bit the local executor's (tests/training/test_remote.py).

``train.ray.address``: empty starts a local Ray for the run (``train.jobs`` CPUs) and stops it
after; ``auto`` or ``ray://head:10001`` joins a running cluster (docs/scale.md).
"""

from __future__ import annotations

import logging
import os
import tempfile
from pathlib import Path
from typing import Callable, Sequence

from pipeline import io
from pipeline.errors import ParamError, PipelineError, WorkerError

log = logging.getLogger(__name__)

# a task tuple: (seed, params path, train table, test table, checkpoint out, live dir)
_INPUTS = (1, 2, 3)
_OUT, _LIVE = 4, 5


def import_ray(source: str):
    try:
        import ray
    except ImportError:
        raise ParamError("train.executor", "is 'ray', but Ray is not installed in this environment: "
                         "pip install -e '.[ray]' (the version pinned in requirements-lock.txt), "
                         "or set train.executor: local", source) from None
    return ray


def _inputs_of(job: tuple) -> list[str]:
    """The files a training reads: its tables, its params file and the one that file's
    ``data: {from: ...}`` names (P.inherited_data resolves it relative to the params file)."""
    from pipeline.params import load_yaml

    files = [os.path.abspath(job[i]) for i in _INPUTS]
    data = load_yaml(job[1]).get("data")
    if isinstance(data, dict) and "from" in data:
        files.append(os.path.abspath(Path(job[1]).parent / str(data["from"])))
    return files


def _jobs_of(fn_name: str, task: tuple) -> list[tuple]:
    return list(task[0]) if fn_name == "train_group" else [task]


def _remote_task(fn_name: str, task: tuple, root: str, blobs: dict) -> tuple:
    """In a Ray worker: rebuild the inputs under a scratch folder, run the task there, return
    (its result, [(job index, 'out' | 'live', relative path, bytes), ...])."""
    import ray

    from pipeline.training import train as T

    with tempfile.TemporaryDirectory(prefix="pipeline-ray-") as tmp:
        base = Path(tmp) / "in"
        for path, ref in blobs.items():
            local = base / os.path.relpath(path, root)
            local.parent.mkdir(parents=True, exist_ok=True)
            local.write_bytes(ray.get(ref) if isinstance(ref, ray.ObjectRef) else ref)

        def here(path: str) -> str:
            return str(base / os.path.relpath(os.path.abspath(path), root))

        jobs = _jobs_of(fn_name, task)
        moved = []
        for k, j in enumerate(jobs):
            out = Path(tmp) / "out" / str(k) / Path(j[_OUT]).name
            live = Path(tmp) / "live" / str(k)
            out.parent.mkdir(parents=True, exist_ok=True)
            moved.append((j[0], here(j[1]), here(j[2]), here(j[3]), str(out), str(live)))
        T._init_worker(None)
        result = getattr(T, fn_name)(moved) if fn_name == "train_group" else getattr(T, fn_name)(*moved[0])
        files = []
        for k, j in enumerate(moved):
            files.append((k, "out", "", Path(j[_OUT]).read_bytes()))
            live = Path(j[_LIVE])
            for f in sorted(live.rglob("*")) if live.is_dir() else []:
                if f.is_file():
                    files.append((k, "live", str(f.relative_to(live)), f.read_bytes()))
    return result, files


def _unwrap(exc: BaseException) -> BaseException:
    """The PipelineError a Ray task raised (Ray wraps it in a RayTaskError), else ``exc``."""
    cause = getattr(exc, "cause", None)
    while cause is not None and not isinstance(cause, PipelineError) and getattr(cause, "cause", None) is not None:
        cause = cause.cause
    return cause if isinstance(cause, PipelineError) else exc


def run(fn: Callable, tasks: Sequence[tuple], prm, labels: Sequence[str],
        on_done: Callable[[int], None] | None = None) -> list:
    """``[fn(*t) for t in tasks]`` as Ray tasks (``fn``: train_one or train_group), their
    files written at the tasks' final paths once all succeeded. ``on_done(epochs)`` after
    each task (the progress bar)."""
    ray = import_ray(prm.source)
    cfg = prm.train
    fn_name = fn.__name__
    started = False
    if not ray.is_initialized():
        options = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
        if cfg.ray.address:
            log.info("joining the Ray cluster at %s", cfg.ray.address)
            # the nodes run this checkout's code (they need its requirements installed)
            code = {"py_modules": [str(Path(__file__).resolve().parents[1])]}
            try:
                ray.init(address=cfg.ray.address, runtime_env=code, **options)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ParamError("train.ray.address", f"cannot join a Ray cluster at {cfg.ray.address!r}: "
                                 f"{str(exc).splitlines()[0]}", prm.source) from None
        else:
            log.info("starting a local Ray with %d CPU(s) for this run", cfg.jobs)
            ray.init(num_cpus=cfg.jobs, **options)
        started = True
    try:
        jobs_of = [_jobs_of(fn_name, t) for t in tasks]
        paths = sorted({p for jobs in jobs_of for j in jobs for p in _inputs_of(j)})
        root = os.path.commonpath([os.path.dirname(p) for p in paths])
        refs = {p: ray.put(io.check_input(p).read_bytes()) for p in paths}
        remote = ray.remote(num_cpus=1, max_retries=0)(_remote_task)
        futures = []
        for jobs, task in zip(jobs_of, tasks):
            needed = {p: refs[p] for j in jobs for p in _inputs_of(j)}
            futures.append(remote.remote(fn_name, task, root, needed))
        index = {f: i for i, f in enumerate(futures)}
        answers: dict[int, tuple] = {}
        pending = list(futures)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                i = index[done[0]]
                try:
                    answers[i] = ray.get(done[0])
                except ray.exceptions.RayTaskError as exc:
                    raise _unwrap(exc) from None
                except ray.exceptions.RayError as exc:  # the worker or its node died, out of memory
                    raise WorkerError(f"a Ray worker died while running {labels[i]} ({fn_name}): "
                                      f"{type(exc).__name__}") from None
                if on_done is not None:
                    on_done(cfg.epochs * len(jobs_of[i]))
        except BaseException:
            for f in pending:
                ray.cancel(f, force=True)
            raise
        results = []
        for i, jobs in enumerate(jobs_of):
            result, files = answers[i]
            for k, kind, rel, data in files:
                final = Path(jobs[k][_OUT]) if kind == "out" else Path(jobs[k][_LIVE]) / rel
                final.parent.mkdir(parents=True, exist_ok=True)
                with io.atomic_file(final) as fh:
                    fh.write(data)
            results.append(result)
        return results
    finally:
        if started:
            ray.shutdown()
