"""`fetch`: the authors' data files into the checkout, pinned and checksummed (DVC's import-url,
done by a stage so that it works without a network too).

Each file of ``data.source.files`` (name -> sha256) is looked for, in order, in the folders of
``data.source.local`` (relative to the params file: a copy already on disk, such as this
project's machines have beside the checkout), then downloaded from the authors' public
repository at the pinned commit (``data.source.url``). Whatever the origin, the bytes must have
the pinned sha256, and they are written atomically to ``--out-dir``. A file found nowhere is one
error that says where to get it and which parameter names it; nothing is written then.
"""

from __future__ import annotations

import hashlib
import logging
import urllib.error
import urllib.request
from pathlib import Path

from pipeline import params as P
from pipeline.errors import DataError
from pipeline.io import atomic_path, write_json

log = logging.getLogger(__name__)


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="the study's params file (its data.source section)")
    parser.add_argument("--out-dir", default="data/external/zambelli2019", help="where the files go")
    parser.add_argument("--manifest", help="also write what was fetched, from where, with the checksums (JSON)")


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def url_of(src: P.Source, name: str) -> str:
    return src.url.format(repository=src.repository, commit=src.commit, folder=src.folder, file=name)


def find(src: P.Source, name: str, base: Path) -> tuple[bytes, str, list[str]]:
    """(the file's bytes, where they came from, what was tried and why it failed)."""
    tried = []
    for folder in src.local:
        path = (base / folder / name)
        if not path.is_file():
            tried.append(f"{path}: not there")
            continue
        data = path.read_bytes()
        if _digest(data) != src.files[name]:
            tried.append(f"{path}: sha256 {_digest(data)[:12]}... is not the pinned {src.files[name][:12]}...")
            continue
        return data, str(path), tried
    url = url_of(src, name)
    try:
        with urllib.request.urlopen(url, timeout=src.timeout_s) as r:  # noqa: S310 (a pinned https URL)
            data = r.read()
    except (urllib.error.URLError, OSError, ValueError) as exc:
        tried.append(f"{url}: {getattr(exc, 'reason', exc)}")
        return b"", "", tried
    if _digest(data) != src.files[name]:
        tried.append(f"{url}: sha256 {_digest(data)[:12]}... is not the pinned {src.files[name][:12]}...")
        return b"", "", tried
    return data, url, tried


def run(args) -> int:
    prm = P.load(args.params)
    if prm.data is None:
        raise P.ParamError("data", "the fetch stage needs a data: section (data.source)", prm.source)
    src = prm.data.source
    base = Path(prm.source).parent
    found = {}
    for name in src.files:
        data, origin, tried = find(src, name, base)
        if not origin:
            raise DataError(Path(args.out_dir) / name,
                            f"the authors' file {name} was found nowhere. Tried: " + "; ".join(tried)
                            + f". Download it from https://github.com/{src.repository}/tree/{src.commit}/{src.folder} "
                            f"into a folder and list that folder in data.source.local of {prm.source} "
                            f"(relative to it); or set data.train_mat there to a copy of your own")
        found[name] = (data, origin)
    manifest = {"repository": src.repository, "commit": src.commit, "files": {}}
    for name, (data, origin) in found.items():
        with atomic_path(Path(args.out_dir) / name) as tmp:
            Path(tmp).write_bytes(data)
        manifest["files"][name] = {"sha256": src.files[name], "bytes": len(data), "from": origin}
        log.info("%s: %d bytes from %s (sha256 %s)", name, len(data), origin, src.files[name])
    if args.manifest:
        write_json(args.manifest, manifest)
    return 0
