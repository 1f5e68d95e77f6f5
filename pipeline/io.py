"""File helpers: atomic writes (temporary path, then rename) and hashing."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from pathlib import Path

from pipeline.errors import DataError


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike):
    """Yield a temporary path beside ``final``; rename it to ``final`` only on success."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, final)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_json(path, obj) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n")


def write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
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
