"""File helpers: inputs checked before they are read, outputs checked before work starts,
atomic writes (temporary path, then rename), all-or-nothing stages, and hashing.

- ``check_input`` / ``read_text`` / ``read_json``: a missing file, a folder, an unreadable
  file, a binary or UTF-16 file where UTF-8 text is expected, and JSON of the wrong shape are
  each a DataError naming the file.
- ``check_output`` / ``check_output_dir``: an output whose path is a folder, or whose parent is
  a file or not writable, is an OutputError before any work is done.
- ``atomic_path`` (``atomic_file``: the same, the file open): a temporary file beside the
  target (``.<name>.tmp-<pid>``), renamed onto it on success. Inside ``transaction()`` (the CLI runs every stage in one) each replaced file is
  kept aside until the stage ends, so a stage that fails leaves every output as it was.
- Temporary files of a run that died (its pid no longer alive) are removed by the next
  write of the same output (``remove_stale``).
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import hashlib
import json
import os
import re
from pathlib import Path

from pipeline.errors import DataError, OutputError

# .<name>.tmp-<pid> (atomic_path, atomic_file), .<name>.bak-<pid> (transaction) and
# .<name>.<pid>.partial (the MCAP writers' name before atomic_file: left by older runs)
_STALE = re.compile(r"^\.(?P<name>.+?)(?:\.(?:tmp|bak)-(?P<pid1>\d+)|\.(?P<pid2>\d+)\.partial)$")


# --- inputs -------------------------------------------------------------------------------

def _a(what: str) -> str:
    return f"{'an' if what[:1].lower() in 'aeiou' or what.startswith('MCAP') else 'a'} {what}"


def check_input(path, what: str = "file") -> Path:
    """``path`` as a Path if it is a readable regular file, else a DataError naming it."""
    path = Path(path)
    what = _a(what)
    if not path.exists():
        raise DataError(path, f"no such file (expected {what})")
    if path.is_dir():
        raise DataError(path, f"is a folder, expected {what}")
    if not os.access(path, os.R_OK):
        raise DataError(path, f"cannot be read (permission denied; expected {what})")
    return path


def read_text(path, what: str = "text file") -> str:
    """The UTF-8 text of ``path``; a binary or otherwise encoded file is a DataError."""
    path = check_input(path, what)
    raw = path.read_bytes()
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")) or (raw and b"\x00" in raw[:4096]):
        kind = "UTF-16 text" if raw.startswith((b"\xff\xfe", b"\xfe\xff")) else "binary data"
        raise DataError(path, f"holds {kind}, expected a UTF-8 {what}")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(path, f"is not UTF-8 text (byte {exc.start}: {exc.reason}), expected a UTF-8 {what}") from None


def read_json(path, expect: type = dict, what: str = "JSON file"):
    """The JSON in ``path``, whose top level must be ``expect`` (dict or list)."""
    text = read_text(path, what)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DataError(path, f"not valid JSON ({exc})") from None
    if not isinstance(data, expect):
        names = {dict: "an object ({...})", list: "a list ([...])"}
        raise DataError(path, f"the top level is {names.get(type(data), type(data).__name__)}, "
                              f"expected {names.get(expect, expect.__name__)} ({what})")
    return data


def describe(exc: OSError) -> str:
    """An OSError as '<file>: <what>' (the CLI's last resort for a file it cannot use)."""
    where = exc.filename if exc.filename is not None else "(file)"
    what = {IsADirectoryError: "is a folder, expected a file", NotADirectoryError: "a part of the path is a file, not a folder",
            FileNotFoundError: "no such file or folder", PermissionError: "permission denied"}.get(type(exc))
    return f"{where}: {what or exc.strerror or exc}"


# --- outputs ------------------------------------------------------------------------------

def _check_parents(path: Path) -> None:
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(path, f"its parent {parent} is a file, not a folder")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise OutputError(path, f"the folder {parent} is not writable")
            return


def check_output(path) -> Path:
    """An output file's path, checked: not a folder, parents folders (or absent) and writable."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(path, "a folder is in the way of the output file")
    if path.exists() and not os.access(path, os.W_OK) and not os.access(path.parent, os.W_OK):
        raise OutputError(path, "the file and its folder are not writable")
    _check_parents(path)
    remove_stale(path)
    return path


OUTPUT_SUFFIXES = {".parquet", ".json", ".pt", ".yaml", ".mcap", ".png", ".rrd", ".md", ".npz", ".svg", ".tsv", ".csv"}


def check_output_dir(path) -> Path:
    """An output folder's path, checked: a folder or absent, parents folders, writable."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(path, "a file is in the way of the output folder")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(path, "the folder is not writable")
        # a folder named like an output file (train.parquet, seed_0.pt) is in the way of one:
        # no stage makes such folders
        for entry in sorted(path.iterdir()):
            if entry.is_dir() and not entry.name.startswith(".") and entry.suffix.lower() in OUTPUT_SUFFIXES:
                raise OutputError(entry, "a folder is in the way of an output file")
        remove_stale_in(path)
    else:
        _check_parents(path)
    return path


def pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _stale(entry: Path, name: str | None = None) -> bool:
    m = _STALE.match(entry.name)
    if m is None or (name is not None and m["name"] != name):
        return False
    pid = int(m["pid1"] or m["pid2"])
    return pid != os.getpid() and not pid_alive(pid)


def remove_stale(path) -> list[Path]:
    """Remove the temporary files of ``path`` left by runs that died (pid no longer alive)."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    gone = []
    for entry in path.parent.glob(f".{glob_escape(path.name)}.*"):
        if entry.is_file() and _stale(entry, path.name):
            entry.unlink(missing_ok=True)
            gone.append(entry)
    return gone


def remove_stale_in(folder) -> list[Path]:
    """Remove every dead run's temporary file directly inside ``folder``."""
    gone = []
    for entry in Path(folder).glob(".*"):
        if entry.is_file() and _stale(entry):
            entry.unlink(missing_ok=True)
            gone.append(entry)
    return gone


def glob_escape(name: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", name)


def prepare_output(final) -> Path:
    """Checks ``final`` (see check_output), creates its folder, removes dead runs' files."""
    final = check_output(final)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(final, f"cannot create its folder ({exc.strerror})") from None
    return final


# --- all or nothing -----------------------------------------------------------------------

class _Transaction:
    """The outputs a stage has put in place, each with the file it replaced (kept aside as
    ``.<name>.bak-<pid>`` until the stage ends), so that a failure can undo them all."""

    def __init__(self):
        self.journal: list[tuple[str, str | None]] = []  # (final, backup or None), in order
        self._seen: set[str] = set()

    def put(self, tmp: Path, final: Path) -> None:
        key = str(final)
        backup = None
        if key not in self._seen and final.is_file():
            backup = final.with_name(f".{final.name}.bak-{os.getpid()}")
            os.replace(final, backup)
        try:
            os.replace(tmp, final)
        except OSError:
            if backup is not None:
                os.replace(backup, final)
            raise
        if key not in self._seen:
            self._seen.add(key)
            self.journal.append((key, None if backup is None else str(backup)))

    def adopt(self, journal) -> None:
        for final, backup in journal:
            if final not in self._seen:
                self._seen.add(final)
                self.journal.append((final, backup))

    def commit(self) -> None:
        for _, backup in self.journal:
            if backup is not None:
                Path(backup).unlink(missing_ok=True)
        self.journal, self._seen = [], set()

    def rollback(self) -> None:
        for final, backup in reversed(self.journal):
            with contextlib.suppress(OSError):
                if backup is None:
                    Path(final).unlink(missing_ok=True)
                else:
                    os.replace(backup, final)
        self.journal, self._seen = [], set()


_current: contextvars.ContextVar[_Transaction | None] = contextvars.ContextVar("transaction", default=None)


@contextlib.contextmanager
def transaction(keep: bool = False):
    """All or nothing: every output written by ``atomic_path`` inside is undone (the previous
    file put back, a new one removed) if the block raises. With ``keep`` (a worker process),
    a clean exit leaves the previous files aside and yields the journal to hand to ``adopt``
    in the parent. Nested transactions hand their journal to the outer one."""
    outer = _current.get()
    tx = _Transaction()
    token = _current.set(tx)
    try:
        yield tx
    except BaseException:
        tx.rollback()
        raise
    finally:
        _current.reset(token)
    if outer is not None:
        outer.adopt(tx.journal)
    elif not keep:
        tx.commit()


def adopt(journal) -> None:
    """A worker's journal: undone with the current transaction, or settled now if none."""
    tx = _current.get()
    if tx is not None:
        tx.adopt([tuple(j) for j in journal])
    else:
        undo = _Transaction()
        undo.adopt([tuple(j) for j in journal])
        undo.commit()


def rollback(journal) -> None:
    undo = _Transaction()
    undo.adopt([tuple(j) for j in journal])
    undo.rollback()


def finish(tmp, final) -> None:
    """Rename a complete temporary file onto ``final`` (journaled in the current transaction).
    A rename that fails removes the temporary file and is an OutputError."""
    tmp, final = Path(tmp), Path(final)
    tx = _current.get()
    try:
        if tx is None:
            os.replace(tmp, final)
        else:
            tx.put(tmp, final)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(final, DISK_FULL if disk_full(exc, final.parent) else exc.strerror or str(exc)) from None


DISK_FULL = "the disk is full (no space left on the device): nothing written there, the temporary file removed"


def disk_full(exc: BaseException, where) -> bool:
    """``exc`` (raised while writing in the folder ``where``) is the disk being full: ENOSPC, or a
    library's own error (torch's 'file write failed', arrow's IOError) on a device with no space."""
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    if "No space left on device" in str(exc):
        return True
    if isinstance(exc, (OSError, RuntimeError)):  # torch's writer says only "unexpected pos ..."
        try:
            st = os.statvfs(where)
        except OSError:
            return False
        return st.f_bavail * st.f_frsize < 64 * 1024  # less than a few blocks left
    return False


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike):
    """Yield a temporary path beside ``final``; rename it to ``final`` only on success (at the
    end of the current transaction, if there is one). A full disk is an OutputError naming
    ``final``; the temporary file is removed whatever the error (Ctrl-C, SIGTERM too)."""
    final = prepare_output(final)
    tmp = final.with_name(f".{final.name}.tmp-{os.getpid()}")
    try:
        yield tmp
    except (OSError, RuntimeError) as exc:
        tmp.unlink(missing_ok=True)
        if disk_full(exc, final.parent):
            raise OutputError(final, DISK_FULL) from None
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if tmp.exists():
        finish(tmp, final)


@contextlib.contextmanager
def atomic_file(final: str | os.PathLike, mode: str = "wb"):
    """``atomic_path`` with the temporary file open: yield its stream (an MCAP writer's). The
    stream is closed before the rename; an exception (Ctrl-C too) removes the file."""
    with atomic_path(final) as tmp, open(tmp, mode) as stream:
        yield stream


def write_json(path, obj) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n")


def write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def save_figure(fig, path, dpi: int, format: str | None = None, **savefig) -> Path:
    """A matplotlib figure written atomically, then closed; ``format`` by default the one the
    path's suffix names (png, svg)."""
    import matplotlib.pyplot as plt

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=format or path.suffix.lstrip(".").lower(), dpi=dpi, **savefig)
    plt.close(fig)
    return path


def sha256(path) -> str:
    h = hashlib.sha256()
    with open(check_input(path), "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def field(data: dict, path, keys: str):
    """``data['a']['b']`` for keys 'a/b' (split on '/', as metrics keys hold dots:
    'self/multi_step/50/px_mean'); a missing key is a DataError naming it."""
    cur = data
    for k in keys.split("/"):
        if not isinstance(cur, dict) or k not in cur:
            raise DataError(path, f"no key '{keys}' (missing '{k}')", column=keys)
        cur = cur[k]
    return cur
