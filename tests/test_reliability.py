"""Bad inputs, by class: each is a named error (the CLI's one `error:` line, exit code 2), found
before the work, with nothing half-written left behind; workers die with their parent."""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from pipeline import errors, io, layout, workers
from pipeline.cli import main
from pipeline.dataset import frames as frames_table, tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.prepare import augment
from pipeline.errors import DataError, DivergedError, OutputError, ParamError, PipelineError, WorkerError
from pipeline.models import build_model, load_checkpoint, save_checkpoint
from tests.conftest import ROOT, paper_cases, small_params, synthetic_rows, write_mat
from tests.worker_tasks import dispatch


def _cli(capsys, *argv) -> tuple[int, str]:
    rc = main([str(a) for a in argv])
    return rc, capsys.readouterr().err


def _tables(tmp_path, n=80):
    rows = synthetic_rows(n)
    masks = {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()}
    inputs, targets, names = augment(rows, masks)
    train, test = tmp_path / "train.parquet", tmp_path / "test.parquet"
    tables.write_augmented(train, inputs, targets, names)
    tables.write_complete(test, rows)
    return train, test


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


# --- errors survive pickling, and a worker's error is the in-process error ----------------

def _all_subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _all_subclasses(sub)


def test_every_pipeline_error_round_trips_through_pickle():
    samples = {errors.ParamError: ("train.lr", "expected a number > 0", "p.yaml"),
               errors.DataError: ("f.parquet", "missing column 'x'", 3, "x"),
               errors.OutputError: ("out.json", "a folder is in the way"),
               errors.DivergedError: ("train.lr", "diverged", "p.yaml", 4),
               errors.WorkerError: ("a worker died",)}
    classes = [PipelineError, *_all_subclasses(PipelineError)]
    assert set(samples) <= set(classes)
    for cls in classes:
        err = cls(*samples.get(cls, ("a problem",)))
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is cls and str(back) == str(err) and back.__dict__ == err.__dict__


def test_a_worker_error_reaches_the_parent_unchanged_and_stops_the_others():
    t0 = time.perf_counter()
    with pytest.raises(DataError) as caught:
        workers.run(dispatch, [("fail", "x.mcap"), ("sleep", 300)], 2)
    assert str(caught.value) == str(DataError("x.mcap", "topic '/camera/left/image': image at 0 ns does not decode",
                                              column="/camera/left/image"))
    assert time.perf_counter() - t0 < 150  # the sleeping worker was stopped, not waited for


def test_a_worker_that_dies_is_a_named_error():
    with pytest.raises(WorkerError, match="seed 1"):
        workers.run(dispatch, [("sleep", 0), ("die", None)], 2, labels=["seed 0", "seed 1"])


def test_a_failed_task_undoes_the_files_of_the_tasks_that_finished(tmp_path):
    out = tmp_path / "a.txt"
    out.write_text("old")
    with pytest.raises(DataError):
        with io.transaction():
            workers.run(dispatch, [("write", str(out)), ("sleep", 2), ("fail", "x")], 1)
    assert out.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


# --- output paths: checked before the work, nothing left behind ---------------------------

def test_an_output_that_cannot_be_written_fails_before_the_work(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    train, test = _tables(tmp_path)
    params = small_params(tmp_path, tmp_path / "none.mat", epochs=10_000)
    t0 = time.perf_counter()
    rc, err = _cli(capsys, "train", "--params", params, "--train", train, "--validation", test,
                   "--out-dir", tmp_path / "file" / "models", "--live-dir", tmp_path / "live")
    assert rc == 2 and err.startswith("error: ") and "is a file, not a folder" in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 10  # 10000 epochs would take minutes
    (tmp_path / "models" / "seed_0.pt").mkdir(parents=True)  # in the way of the checkpoint
    rc, err = _cli(capsys, "train", "--params", params, "--train", train, "--validation", test,
                   "--out-dir", tmp_path / "models", "--live-dir", tmp_path / "live")
    assert rc == 2 and f"error: {tmp_path / 'models' / 'seed_0.pt'}: cannot write here: a folder is in the way" in err
    assert time.perf_counter() - t0 < 20
    (tmp_path / "out.npz").mkdir()
    rc, err = _cli(capsys, "reconstruct", "--checkpoint", tmp_path / "none.pt", "--input", test,
                   "--output", tmp_path / "out.npz")
    assert rc == 2 and "a folder is in the way" in err


def test_atomic_writers_name_a_folder_in_the_way_and_leave_no_partial_file(tmp_path):
    (tmp_path / "a.json").mkdir()
    (tmp_path / "b.mcap").mkdir()
    with pytest.raises(OutputError, match="a folder is in the way"):
        io.write_json(tmp_path / "a.json", {})
    with pytest.raises(OutputError, match="a folder is in the way"):
        with io.atomic_file(tmp_path / "b.mcap") as f:
            f.write(b"x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.mcap"]


def test_a_stage_that_fails_leaves_every_output_as_it_was(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text("old a")
    with pytest.raises(DataError):
        with io.transaction():
            io.write_json(a, {"new": 1})
            io.write_json(b, {"new": 2})
            assert json.loads(a.read_text()) == {"new": 1}  # readable inside the stage
            raise DataError("input", "bad")
    assert a.read_text() == "old a" and not b.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_a_bad_second_recipe_is_named_and_nothing_is_written(tmp_path, capsys):
    study = ROOT / "studies" / "icub2019" / "comparison"
    bad = tmp_path / "bad.yaml"
    recipe = yaml.safe_load((study / "vae.yaml").read_text())
    recipe["train"]["lr"] = -1
    bad.write_text(yaml.safe_dump(recipe))
    prm = yaml.safe_load((ROOT / "params.yaml").read_text())
    prm["comparison"] = {"seeds": [0], "jobs": 1, "epochs_scale": 0.1}
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(prm))
    out = tmp_path / "out"
    rc, err = _cli(capsys, "comparison-params", "--params", tmp_path / "params.yaml",
                   "--recipe", f"good={study / 'poe.yaml'}", "--recipe", f"bad={bad}", "--out-dir", out)
    assert rc == 2 and f"error: {bad}: parameter 'train.lr'" in err, err
    assert not out.exists() or not any(out.iterdir())


def test_stale_temporary_files_of_a_dead_run_are_removed_by_the_next(tmp_path):
    dead, alive = _dead_pid(), os.getppid()
    stale = [tmp_path / f".train.parquet.tmp-{dead}", tmp_path / f".babbling.mcap.{dead}.partial"]
    live = tmp_path / f".train.parquet.tmp-{alive}"
    for p in (*stale, live):
        p.write_text("x")
    train, _ = _tables(tmp_path)  # writes train.parquet
    with io.atomic_file(tmp_path / "babbling.mcap") as f:
        f.write(b"x")
    assert not any(p.exists() for p in stale) and live.exists()


# --- inputs checked by schema --------------------------------------------------------------

def test_a_text_column_is_named_in_every_table(tmp_path, capsys):
    train, test = _tables(tmp_path)
    import pyarrow.parquet as pq

    for path, col in ((train, "input.q_t.elbow"), (test, "v_t.x_L")):
        t = pq.read_table(path)
        i = t.schema.get_field_index(col)
        t = t.set_column(i, col, t.column(col).cast("string"))
        pq.write_table(t, path)
        with pytest.raises(DataError, match=f"column '{col}' holds text values, expected numbers"):
            (tables.read_augmented if path == train else tables.read_complete)(path)
    rc, err = _cli(capsys, "reconstruct", "--checkpoint", tmp_path / "none.pt", "--input", test,
                   "--output", tmp_path / "out.npz")
    assert rc == 2 and "column 'v_t.x_L' holds text values" in err
    # the frames table, by its features schema
    df = frames_table.to_frame({name: np.zeros((3, max(len(names), 1)))
                                for name, (_, names, _, _) in frames_table.FEATURES.items()})
    df["lost.L"] = ["yes", "no", "yes"]
    frames = tmp_path / "frames.parquet"
    tables.write_table(frames, df, {})
    with pytest.raises(DataError, match="column 'lost.L' holds text values, expected true/false values"):
        frames_table.read(frames)


def test_an_empty_training_table_is_named(tmp_path, capsys):
    train, test = _tables(tmp_path)
    tables.write_augmented(train, np.zeros((0, 28)), np.zeros((0, 28)), [])
    params = small_params(tmp_path, tmp_path / "none.mat")
    rc, err = _cli(capsys, "train", "--params", params, "--train", train, "--validation", test,
                   "--out-dir", tmp_path / "models", "--live-dir", tmp_path / "live")
    assert rc == 2 and f"error: {train}: the augmented table has no rows" in err


def test_a_checkpoint_is_checked_by_keys_config_and_shapes(tmp_path):
    path = tmp_path / "m.pt"
    torch.save({"model": "mvae"}, path)
    with pytest.raises(DataError, match="no key 'config'"):
        load_checkpoint(path)
    model = build_model({"name": "mvae"})
    save_checkpoint(path, model, {})
    payload = torch.load(path, weights_only=True)
    name = next(iter(payload["state_dict"]))
    payload["state_dict"][name] = torch.zeros(3, 3)
    torch.save(payload, path)
    with pytest.raises(DataError, match=f"tensor '{name}' has shape \\(3, 3\\)"):
        load_checkpoint(path)
    payload["config"]["no_such_option"] = 1
    torch.save(payload, path)
    with pytest.raises(DataError, match="config does not build"):
        load_checkpoint(path)


def test_json_inputs_are_checked_by_structure(tmp_path):
    from pipeline.evaluation.summary import _load
    from pipeline.report import inputs

    norm = Normalisation(-np.ones(28), np.ones(28), layout.UNITS)
    path = tmp_path / "normalisation.json"
    d = norm.to_dict()
    del d["channels"]["q_t.elbow"]["min"]
    path.write_text(json.dumps(d))
    with pytest.raises(DataError, match="channel 'q_t.elbow': no 'min'"):
        Normalisation.load(path)
    metrics = tmp_path / "metrics.json"
    metrics.write_text("[1, 2]")
    for load in (_load, inputs.metrics):
        with pytest.raises(DataError, match="the top level is a list"):
            load(metrics)


def test_text_files_are_checked_by_encoding_and_kind(tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_bytes(bytes(range(256)))
    rc, err = _cli(capsys, "train", "--params", params)
    assert rc == 2 and "holds binary data, expected a UTF-8 params file" in err
    csv = tmp_path / "rows.csv"
    csv.write_text(",".join(layout.CHANNELS) + "\n" + ",".join(["0"] * 28) + "\n", encoding="utf-16")
    with pytest.raises(DataError, match="UTF-16"):
        from pipeline.evaluation.reconstruct import load_rows

        load_rows(csv)
    folder = tmp_path / "babbling.mcap"
    folder.mkdir()
    rc, err = _cli(capsys, "summary", folder)
    assert rc == 2 and err.strip() == f"error: {folder}: is a folder, expected an MCAP recording"


# --- values that pass validation, then fail: a named result -------------------------------

def test_training_divergence_is_named_by_epoch_and_params_and_leaves_no_checkpoint(tmp_path, capsys):
    train, test = _tables(tmp_path)
    params = small_params(tmp_path, tmp_path / "none.mat", lr=1e6, epochs=20)
    out = tmp_path / "models"
    rc, err = _cli(capsys, "train", "--params", params, "--train", train, "--validation", test,
                   "--out-dir", out, "--live-dir", tmp_path / "live")
    assert rc == 2 and "parameter 'train.lr': training diverged at epoch" in err and "Traceback" not in err
    assert not list(out.glob("*.pt")) if out.exists() else True


def test_errors_name_their_source(tmp_path, capsys):
    mat = write_mat(tmp_path / "one.mat", synthetic_rows(1))
    params = small_params(tmp_path, mat)
    rc, err = _cli(capsys, "prepare", "--params", params, "--out-dir", tmp_path / "data")
    assert rc == 2 and str(mat) in err and "data.validation.folds" in err and "1 distinct samples" in err
    params = small_params(tmp_path, tmp_path / "missing.mat")
    rc, err = _cli(capsys, "prepare", "--params", params, "--out-dir", tmp_path / "data")
    assert rc == 2 and "missing.mat: no such file" in err


# --- workers die with their parent -----------------------------------------------------------

def _children(pid: int) -> set[int]:
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has died; only its exit status waits for a reaper


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_killed_training_stage_leaves_no_process_behind(tmp_path):
    train, test = _tables(tmp_path)
    params = small_params(tmp_path, tmp_path / "none.mat", epochs=100_000, seeds=[0, 1], jobs=2)
    parent = subprocess.Popen([sys.executable, "-m", "pipeline", "train", "--params", str(params), "--train", str(train),
                               "--validation", str(test), "--out-dir", str(tmp_path / "models"),
                               "--live-dir", str(tmp_path / "live")],
                              cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 180
        seen: set[int] = set()
        while time.time() < deadline and len(seen) < 3:  # two workers and the resource tracker
            seen |= _children(parent.pid)
            time.sleep(0.2)
        assert len(seen) >= 3, f"the stage started {len(seen)} processes"
        # killed while both workers train (each has opened its dvclive folder)
        while time.time() < deadline and not all((tmp_path / "live" / f"seed_{s}").exists() for s in (0, 1)):
            time.sleep(0.2)
        assert parent.poll() is None
        seen |= _children(parent.pid)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.time() + 30  # a few seconds; more on a busy machine
        while time.time() < deadline and any(_alive(p) for p in seen):
            time.sleep(0.2)
        assert not [p for p in seen if _alive(p)]
        assert not list((tmp_path / "models").glob("*.pt")) if (tmp_path / "models").exists() else True
    finally:
        parent.kill()
        for p in seen if "seen" in locals() else ():
            if _alive(p):
                os.kill(p, signal.SIGKILL)
