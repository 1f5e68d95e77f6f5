"""`fetch`: the authors' files from a local copy or a pinned URL, checksummed, or one error."""

from __future__ import annotations

import functools
import hashlib
import http.server
import json
import threading

import pytest
import yaml

from pipeline.cli import main
from tests.conftest import ROOT

PAYLOAD = b"not the authors' data, but bytes with a known checksum\n" * 10


def params(tmp_path, local, url="http://127.0.0.1:9/{file}"):
    d = yaml.safe_load((ROOT / "studies" / "icub2019" / "params.yaml").read_text())
    d["data"]["source"].update({"files": {"train.mat": hashlib.sha256(PAYLOAD).hexdigest()}, "local": local,
                                "url": url, "timeout_s": 5})
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(d))
    return path


def fetch(tmp_path, prm):
    return main(["fetch", "--params", str(prm), "--out-dir", str(tmp_path / "out"),
                 "--manifest", str(tmp_path / "fetch.json")])


def test_a_local_copy_with_the_pinned_checksum_is_taken(tmp_path):
    (tmp_path / "copy").mkdir()
    (tmp_path / "copy" / "train.mat").write_bytes(PAYLOAD)
    assert fetch(tmp_path, params(tmp_path, ["missing", "copy"])) == 0
    assert (tmp_path / "out" / "train.mat").read_bytes() == PAYLOAD
    m = json.loads((tmp_path / "fetch.json").read_text())
    assert m["files"]["train.mat"]["from"].endswith("copy/train.mat") and m["commit"]


@pytest.fixture
def server(tmp_path):
    (tmp_path / "www").mkdir()
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(tmp_path / "www"))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    yield tmp_path / "www", f"http://127.0.0.1:{httpd.server_address[1]}/{{commit}}/{{file}}"
    httpd.shutdown()
    httpd.server_close()


def test_without_a_good_local_copy_the_pinned_url_is_downloaded_and_checked(tmp_path, server, capsys):
    www, url = server
    (tmp_path / "copy").mkdir()
    (tmp_path / "copy" / "train.mat").write_bytes(b"a corrupted copy")
    prm = params(tmp_path, ["copy"], url)
    commit = yaml.safe_load(prm.read_text())["data"]["source"]["commit"]
    (www / commit).mkdir()
    (www / commit / "train.mat").write_bytes(PAYLOAD)
    assert fetch(tmp_path, prm) == 0
    assert (tmp_path / "out" / "train.mat").read_bytes() == PAYLOAD
    assert json.loads((tmp_path / "fetch.json").read_text())["files"]["train.mat"]["from"].startswith("http://127.0.0.1")
    # the server's bytes are not the pinned ones: refused, nothing written
    (www / commit / "train.mat").write_bytes(b"changed upstream")
    (tmp_path / "out" / "train.mat").unlink()
    assert fetch(tmp_path, prm) == 2
    assert "is not the pinned" in capsys.readouterr().err and not (tmp_path / "out" / "train.mat").exists()


def test_found_nowhere_is_one_error_saying_where_to_get_it_and_which_parameter(tmp_path, capsys):
    assert fetch(tmp_path, params(tmp_path, ["nowhere"])) == 2
    err = capsys.readouterr().err
    assert "train.mat was found nowhere" in err and "data.source.local" in err and "github.com/" in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_the_pins_are_checked(tmp_path, capsys):
    prm = params(tmp_path, [])
    d = yaml.safe_load(prm.read_text())
    d["data"]["source"]["commit"] = "main"
    prm.write_text(yaml.safe_dump(d))
    assert fetch(tmp_path, prm) == 2 and "data.source.commit" in capsys.readouterr().err
