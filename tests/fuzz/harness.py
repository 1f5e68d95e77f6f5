"""Running one mutated file through a reader, and what the case ended in.

A case ends in one of:

- ``valid``: exit code 0 (the mutated file was still a valid file), its outputs written;
- ``named``: exit code 2, one ``error:`` line naming the mutated file, nothing at the outputs;
- a failure: ``traceback`` (an exception other than the project's errors reached the top),
  ``hang`` (over the time limit), ``partial`` (an error, but files at the outputs),
  ``unnamed`` (exit 2 whose message does not name the file), ``exit`` (another exit code),
  ``wrong`` (exit 0, but not the result the mutated file should give: a recording whose
  messages were only reordered gives the seed's result; a truncated one that was recovered
  says in a warning how many messages were lost).
"""

from __future__ import annotations

import contextlib
import logging
import io as _io
import signal
import traceback
from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path

from pipeline.cli import main
from pipeline.errors import PipelineError

FAILURES = ("traceback", "hang", "partial", "unnamed", "exit", "wrong")

# reader -> Counter of outcomes, and the failures' details (the session's summary prints them)
RESULTS: dict[str, Counter] = defaultdict(Counter)
DETAILS: dict[str, list[str]] = defaultdict(list)


class Hang(BaseException):
    """The time limit of a case (a BaseException: no `except Exception` in the code swallows it)."""


@contextlib.contextmanager
def time_limit(seconds: float):
    def on_alarm(signum, frame):
        raise Hang()

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@dataclass
class Outcome:
    kind: str
    detail: str = ""
    stdout: str = ""
    warnings: list = None

    @property
    def failed(self) -> bool:
        return self.kind in FAILURES


def _files_under(out: Path) -> list[Path]:
    return sorted(p for p in out.rglob("*") if p.is_file()) if out.exists() else []


def run_cli(argv: list, mutated: Path, out: Path, timeout: float = 20.0) -> Outcome:
    """``python -m pipeline <argv>`` in this process; ``out``: the folder holding every output."""
    err, sink = _io.StringIO(), _io.StringIO()
    warnings = _Warnings()
    try:
        with time_limit(timeout), contextlib.redirect_stderr(err), contextlib.redirect_stdout(sink), warnings:
            rc = main([str(a) for a in argv])
    except Hang:
        return Outcome("hang", f"over {timeout} s")
    except SystemExit as exc:  # argparse
        return Outcome("exit", f"SystemExit {exc.code}: {err.getvalue()[-300:]}")
    except BaseException as exc:
        return Outcome("traceback", _short(exc))
    text = err.getvalue()
    left = _files_under(out)
    if rc == 0:
        return Outcome("valid", stdout=sink.getvalue(), warnings=warnings.messages)
    if rc != 2:
        return Outcome("exit", f"exit {rc}: {text[-300:]}")
    line = [l for l in text.splitlines() if l.startswith("error:")]
    if not line or "Traceback" in text:
        return Outcome("unnamed", text[-500:])
    if str(mutated) not in line[-1]:
        return Outcome("unnamed", line[-1])
    if left:
        return Outcome("partial", f"{line[-1]}; left: {[str(p.relative_to(out)) for p in left]}")
    return Outcome("named", line[-1])


class _Warnings(logging.Handler):
    """The warnings the project logs during a case."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(record.getMessage())

    def __enter__(self):
        logging.getLogger("pipeline").addHandler(self)
        return self

    def __exit__(self, *exc):
        logging.getLogger("pipeline").removeHandler(self)


def run_reader(fn, mutated: Path, timeout: float = 20.0) -> Outcome:
    """A reader called directly (one no CLI command reads alone): its error must be the
    project's, naming the file; the CLI turns that into the one ``error:`` line."""
    try:
        with time_limit(timeout), contextlib.redirect_stdout(_io.StringIO()):
            fn(mutated)
    except Hang:
        return Outcome("hang", f"over {timeout} s")
    except PipelineError as exc:
        return Outcome("named", str(exc)) if str(mutated) in str(exc) else Outcome("unnamed", str(exc))
    except OSError as exc:  # the CLI's last resort names the file too
        return Outcome("named", str(exc)) if str(mutated) in str(exc.filename) else Outcome("unnamed", str(exc))
    except BaseException as exc:
        return Outcome("traceback", _short(exc))
    return Outcome("valid")


def record(reader: str, mutation: str, case: int, outcome: Outcome) -> None:
    RESULTS[reader][outcome.kind] += 1
    RESULTS[reader][f"mutation:{mutation}"] += 1
    if outcome.failed:
        DETAILS[reader].append(f"case {case} ({mutation}): {outcome.kind}: {outcome.detail}")


def check(reader: str) -> None:
    """Fail the test with every failed case of ``reader``."""
    bad = DETAILS.get(reader, [])
    assert not bad, f"{len(bad)} failed cases of {reader}:\n" + "\n".join(bad[:10])


def summary_lines() -> list[str]:
    lines = []
    total = Counter()
    for reader in sorted(RESULTS):
        c = RESULTS[reader]
        n = c["valid"] + c["named"] + sum(c[k] for k in FAILURES)
        total.update({k: c[k] for k in ("valid", "named", *FAILURES)})
        total["cases"] += n
        muts = ", ".join(f"{k.split(':', 1)[1]} {v}" for k, v in sorted(c.items()) if k.startswith("mutation:"))
        lines.append(f"{reader:28s} cases {n:4d}: valid {c['valid']:4d}, named error {c['named']:4d}, "
                     + ", ".join(f"{k} {c[k]}" for k in FAILURES) + f"  ({muts})")
    lines.append(f"{'total':28s} cases {total['cases']:4d}: valid {total['valid']:4d}, named error "
                 f"{total['named']:4d}, " + ", ".join(f"{k} {total[k]}" for k in FAILURES))
    return lines


def _short(exc: BaseException) -> str:
    """The exception and the innermost project frame it passed (where to fix it)."""
    frames = traceback.extract_tb(exc.__traceback__)
    ours = [f for f in frames if "/pipeline/" in f.filename] or frames
    f = ours[-1]
    return f"{type(exc).__name__}: {str(exc)[:200]} at {f.filename.split('/pipeline/')[-1]}:{f.lineno} ({f.name})"
