"""`python -m pipeline <command>`: one subcommand per stage.

Each stage module exposes ``add_arguments(parser)`` and ``run(args) -> int``; it is imported
only when its command runs, so that ``python -m pipeline train`` never loads PyBullet.
"""

from __future__ import annotations

import argparse
import importlib
import json
import errno
import logging
import os
import signal
import sys
import threading

from pipeline import io, outputs
from pipeline.errors import PipelineError
from pipeline.provenance import versions

# command -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "babble": ("pipeline.capture.babble", "motor babbling in PyBullet, recorded to MCAP"),
    "babbling-stats": ("pipeline.capture.statistics", "the babbling's statistics beside the real robot's (reports/metrics/babbling.json)"),
    "summary": ("pipeline.capture.mcap_summary", "print a summary of an MCAP recording"),
    "observe": ("pipeline.capture.observe", "the robot watches other agents (a pianist, a free hand): one MCAP each"),
    "track": ("pipeline.perception.track", "track the hand in both eyes of a recording; frames.parquet"),
    "dataset": ("pipeline.dataset.build", "frames.parquet -> normalised, split, augmented train/test parquet"),
    "fetch": ("pipeline.dataset.fetch", "the authors' data files, pinned and checksummed, from a local copy or their repository"),
    "prepare": ("pipeline.dataset.prepare", "turn an authors' .mat file into train/test parquet"),
    "train": ("pipeline.training.train", "train a model on a training parquet"),
    "evaluate": ("pipeline.evaluation.evaluate", "score trained models on a test parquet"),
    "reconstruct": ("pipeline.evaluation.reconstruct", "reconstruct N x 28 rows with a checkpoint"),
    "predict": ("pipeline.evaluation.predict", "one- and multi-step prediction of own and others' visual trajectories from vision only"),
    "summarise": ("pipeline.evaluation.summary", "the paper's Table 3 (accuracy summary) from the metrics files"),
    "imitate": ("pipeline.control.imitate", "the model and a Cartesian baseline imitate visual trajectories in the simulator"),
    "comparison-params": ("pipeline.comparison.recipe", "a comparison model's params file for the simulated data"),
    "compare": ("pipeline.evaluation.compare", "Table 4 (forward / inverse / imitation) of several models' metrics, the paper's numbers beside"),
    "record": ("pipeline.report.record_stage", "a rerun recording (.rrd) of reconstruction, prediction, imitation or tracking"),
    "report": ("pipeline.report.stage", "the paper's figures (PNG) and the one-page report reports/README.md"),
    "experiments": ("pipeline.experiments", "`dvc exp show`, readable: the params that differ and the headline metrics"),
    "headline": ("pipeline.headline", "the headline metrics of a run (Tables 2-4, the tracker), small, for `dvc exp show`"),
}


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults in the help, once: not for options whose help already says its default or
    whose default is None (the help then says what happens without it)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default is None or "default" in text.lower():
            return text
        return super()._get_help_string(action)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="python -m pipeline", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="command")
    for name, (_, help_text) in COMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        parser.print_help() if not argv or argv[0] in ("-h", "--help") else parser.parse_args(argv)
        return 0 if not argv or argv[0] in ("-h", "--help") else 2

    name = argv[0]
    module = importlib.import_module(COMMANDS[name][0])
    stage = argparse.ArgumentParser(prog=f"python -m pipeline {name}", description=COMMANDS[name][1],
                                    formatter_class=_Help)
    module.add_arguments(stage)
    for action in stage._actions:  # a stage's own subcommands (record <kind>) show defaults too
        if isinstance(action, argparse._SubParsersAction):
            for sub_parser in action.choices.values():
                sub_parser.formatter_class = _Help
    args = stage.parse_args(argv[1:])
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    logging.getLogger("pipeline").info("%s on %s", name, json.dumps(versions(), sort_keys=True))
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None  # unwinds as Ctrl-C does
    watching = _end_with_dvc() if main_thread and os.environ.get("DVC_STAGE") else None
    try:
        outputs.check(name, args)  # a folder in the way fails now, not after the work
        with io.transaction():  # all or nothing: a stage that fails leaves every output as it was
            return int(module.run(args) or 0)
    except Terminated:
        print("terminated (SIGTERM): no output written, temporary files removed", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("interrupted (SIGINT): no output written, temporary files removed", file=sys.stderr)
        return 128 + signal.SIGINT
    except PipelineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file or folder that cannot be read or written, met past the checks
        if exc.errno == errno.ENOSPC:
            print(f"error: {exc.filename or '(file)'}: the disk is full (no space left on the device); "
                  "nothing was written", file=sys.stderr)
        else:
            print(f"error: {io.describe(exc)}", file=sys.stderr)
        return 2
    finally:
        if watching is not None:
            watching.set()
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread: unwinds like Ctrl-C (temporary files removed, the
    stage's outputs put back, workers stopped); the CLI exits with 143."""


def _terminate(signum, frame):
    raise Terminated()


_WATCH_SECONDS = 0.5


def _end_with_dvc() -> threading.Event:
    """A stage run by DVC (``DVC_STAGE`` set, by ``dvc repro`` and ``dvc exp run``) ends with
    the DVC process that runs it: when that parent is gone (``dvc queue kill --force`` sends
    SIGKILL to it alone, then the queue deletes the experiment's folder), the stage gets SIGTERM
    and unwinds as it does on SIGTERM (workers stopped, temporary files removed, exit 143)
    instead of running on as an orphan. A stage typed by hand (no ``DVC_STAGE``) outlives its
    shell as any command does (``nohup``). Set the returned event to stop watching."""
    parent, done = os.getppid(), threading.Event()

    def watch():
        while not done.wait(_WATCH_SECONDS):
            if os.getppid() != parent:
                os.kill(os.getpid(), signal.SIGTERM)
                return

    threading.Thread(target=watch, name="dvc-watch", daemon=True).start()
    return done


def exit_process(code: int):
    """End ``python -m pipeline`` with ``code``. After SIGINT or SIGTERM (130, 143) the stage has
    already stopped its workers, removed its temporary files and put its outputs back, and the
    process ends without the interpreter's teardown: measured on train, its workers were gone
    0.02-0.2 s after the signal and the process 0.5 s (idle) to 2.5 s (a busy machine) later, all
    of it a garbage collection of torch's objects and every module (benchmarks/signal_stop.py).
    The exit handlers still run (logging flushed; multiprocessing's finalizers: semaphores
    unlinked, the resource tracker told), then the streams are flushed."""
    if code not in (128 + signal.SIGINT, 128 + signal.SIGTERM):
        sys.exit(code)
    import atexit

    try:
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)
