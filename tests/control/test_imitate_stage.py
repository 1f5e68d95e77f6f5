"""`python -m pipeline imitate` end to end on inputs made here: a short babbling in the
plant, its frames table and test split, the small model's checkpoint and an observed table."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml

from pipeline import layout
from pipeline.cli import main
from pipeline.control import targets as T
from pipeline.dataset import frames as frames_table, tables
from pipeline.models import save_checkpoint
from tests.control.conftest import BABBLE_SAMPLES, ROOT
from tests.control.test_scoring_targets import observed_table

TEST_PAIRS = np.arange(BABBLE_SAMPLES - 30, BABBLE_SAMPLES)  # the last 30 pairs: one contiguous run


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, babbled, small_model):
    model, _, norm, y = small_model
    d = tmp_path_factory.mktemp("imitate")
    n = BABBLE_SAMPLES
    v = babbled["v"]
    touch, sound = np.zeros(n), np.full(n, -1)
    touch[10:15], sound[10:15] = 1, 64  # a babbled press of the note the demonstration strikes (imitate.hear_notes)
    frames = frames_table.to_frame({"sample": np.arange(n), "time": np.arange(n) / 4.0, "cycle": np.zeros(n),
                         "phase": np.zeros(n), "q": babbled["q"], "v": v, "v_true": v, "v_features": v,
                         "lost": ~np.isfinite(v[:, ::2]), "edge": np.zeros((n, 2), bool),
                         "in_view": np.ones((n, 2), bool), "hand_pixels": np.full((n, 2), 100),
                         "p": touch, "touch_mean": touch / 2, "s": sound, "u": babbled["u"]})
    tables.write_table(d / "frames.parquet", frames, {"fps": 4.0})
    deaf = frames.copy()
    deaf[frames_table.columns("p")] = 0
    deaf[frames_table.columns("s")] = -1
    tables.write_table(d / "frames_no_press.parquet", deaf, {"fps": 4.0})
    rows = np.zeros((len(TEST_PAIRS), layout.DIM))
    for sig in ("q", "v", "u"):
        rows[:, layout.BLOCKS[f"{sig}_t"].slice] = babbled[sig][TEST_PAIRS]
        rows[:, layout.BLOCKS[f"{sig}_prev"].slice] = babbled[sig][TEST_PAIRS - 1]
    rows[:, layout.columns_of(["p", "s"])] = -1.0
    tables.write_complete(d / "test.parquet", np.clip(norm.normalise(rows), -1, 1), row_numbers=TEST_PAIRS, sequential=True)
    norm.save(d / "normalisation.json")
    save_checkpoint(d / "mvae.pt", model, {"seed": 0})
    for seed in (0, 1):  # two repetitions: the same weights, each its own noise streams
        save_checkpoint(d / "models" / f"seed_{seed}.pt", model, {"seed": seed})
    demo = v[40:48].copy()
    demo[3] = np.nan  # lost for a sample
    observed_table(d / "piano_human.parquet", demo, [{"time": 1.0, "note": 64, "velocity": 80}])
    prm = yaml.safe_load((ROOT / "params.yaml").read_text())
    prm["imitate"].update({"segments": 2, "segment_steps": 5, "compare_commands": True, "jobs": 1})
    prm["train"]["seeds"] = [0, 1]  # the checkpoints of models/
    (d / "params.yaml").write_text(yaml.safe_dump(prm, sort_keys=False))
    return d


def _args(d, **over):
    a = {"--params": d / "params.yaml", "--model": d / "mvae.pt", "--normalisation": d / "normalisation.json",
         "--frames": d / "frames.parquet", "--test": d / "test.parquet", "--others": d / "piano_human.parquet",
         "--metrics": d / "out" / "imitation.json", "--out-dir": d / "out", **over}
    return ["imitate"] + [str(x) for kv in a.items() for x in kv]


def test_the_stage_writes_its_metrics_trajectories_and_notes(inputs):
    d = inputs
    assert main(_args(d)) == 0
    m = json.loads((d / "out" / "imitation.json").read_text())
    assert m["seed"] == 0 and m["params"]["segment_steps"] == 5 and m["paper"]["babbling"]["model"] == 0.48
    for target in ("babbling", "piano_human"):
        for controller in ("model", "cartesian", "cartesian_calibrated", "cartesian_hand_centre", "memory"):
            s = m["targets"][target][controller]
            assert {"mse_percent", "px_mean", "px_rmse", "steps", "skipped", "vs_tracked", "vs_ground_truth"} <= set(s)
            assert s["vs_tracked"]["px_mean"] == s["px_mean"]
    assert set(m["targets"]["babbling"]["model"]["segments"]) == {"babbling_0", "babbling_1"}
    piano = m["targets"]["piano_human"]["model"]
    assert piano["notes"]["demonstrated"] == [64] and piano["notes"]["recall"] is not None
    assert {"step": 3, "reason": "lost", "target": "piano_human"} in piano["skipped"]
    assert set(m["command_choice"]) >= {"u_prev", "u_t", "ramp", "best", "default"}

    traj = pd.read_parquet(d / "out" / "trajectories.parquet")
    cols = ["target", "controller", "step", "time", *[f"target.{c}" for c in T.V], *T.V, *T.V_TRUE,
            *[f"q.{j}" for j in layout.JOINTS], *[f"u.{j}" for j in layout.JOINTS], "status"]
    assert list(traj.columns) == ["seed", *cols] and set(traj["seed"]) == {"0"}
    assert set(traj["controller"]) == {"model", "cartesian", "cartesian_calibrated", "cartesian_hand_centre", "memory"}
    assert m["cartesian"]["cartesian"] == "end_effector" and m["cartesian"]["cartesian_hand_centre"] == "hand_centre"
    assert m["cartesian"]["cartesian_calibrated"] == "calibrated" and m["cartesian"]["calibration"]["frames"] > 10
    assert len(m["cartesian"]["calibrated_offset_m"]) == 3
    assert set(traj["target"]) == {"babbling_0", "babbling_1", "piano_human"}
    assert len(traj[(traj.target == "babbling_0") & (traj.controller == "model")]) == 5
    assert (traj["status"].isin(["ok", "lost"]) | traj["status"].str.startswith("skipped:")).all()
    assert (traj[[f"u.{j}" for j in layout.JOINTS]].abs().to_numpy() <= 60.0 + 1e-9).all()
    assert json.loads(pq.read_schema(d / "out" / "trajectories.parquet").metadata[b"pipeline"])["kind"] == "imitation"
    notes = pd.read_parquet(d / "out" / "notes.parquet")
    assert list(notes.columns) == ["seed", "target", "controller", "time", "note", "velocity"]


def test_every_seed_is_a_repetition_and_the_result_does_not_depend_on_the_processes(inputs, tmp_path):
    d = inputs
    prm = yaml.safe_load((d / "params.yaml").read_text())
    prm["imitate"].update({"compare_commands": False, "segments": 1})
    docs = {}
    for jobs in (1, 2):
        prm["imitate"]["jobs"] = jobs
        (tmp_path / f"p{jobs}.yaml").write_text(yaml.safe_dump(prm))
        out = tmp_path / f"o{jobs}"
        assert main(_args(d, **{"--params": tmp_path / f"p{jobs}.yaml", "--model": d / "models",
                                "--metrics": out / "m.json", "--out-dir": out})) == 0
        m = json.loads((out / "m.json").read_text())
        m.pop("runtime_s")
        assert m["params"].pop("jobs") == jobs
        docs[jobs] = m
        assert pd.read_parquet(out / "trajectories.parquet").equals(pd.read_parquet(tmp_path / "o1" / "trajectories.parquet"))
    assert docs[1] == docs[2]
    m = docs[1]
    assert m["seeds"] == ["0", "1"] and m["repetitions"] == 2
    each = [m["per_seed"][k]["targets"]["babbling"]["model"]["mse_percent"] for k in m["seeds"]]
    assert each[0] != each[1]  # the same model, its own tracker-noise streams per repetition
    spread = m["spread"]["targets"]["babbling"]["model"]["mse_percent"]
    assert spread["min"] == min(each) and spread["max"] == max(each)
    assert m["targets"]["babbling"]["model"]["mse_percent"] == pytest.approx(float(np.median(each)))


def test_a_missing_demonstration_is_reported_not_silent(inputs, caplog):
    d = inputs
    assert main(_args(d, **{"--others": d / "absent.parquet", "--metrics": d / "o2" / "m.json",
                            "--out-dir": d / "o2"})) == 0
    m = json.loads((d / "o2" / "m.json").read_text())
    assert m["targets"]["piano_human"]["status"] == "not run" and "absent.parquet" in m["targets"]["piano_human"]["reason"]


def test_bad_params_and_inputs_are_errors_naming_them(inputs, tmp_path, capsys):
    d = inputs
    prm = yaml.safe_load((d / "params.yaml").read_text())
    prm["imitate"]["command"] = "u_next"
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(prm))
    assert main(_args(d, **{"--params": tmp_path / "p.yaml"})) == 2
    assert "imitate.command" in capsys.readouterr().err
    prm["imitate"].update(command="u_prev", cartesian_point="wrist")
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(prm))
    assert main(_args(d, **{"--params": tmp_path / "p.yaml"})) == 2
    assert "imitate.cartesian_point" in capsys.readouterr().err
    observed_table(tmp_path / "fast.parquet", np.full((4, 4), 100.0), [], fps=30.0)
    assert main(_args(d, **{"--others": tmp_path / "fast.parquet"})) == 2
    assert "fast.parquet" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig, code", [(__import__("signal").SIGTERM, 143)])
def test_a_signal_stops_the_repetitions_workers_and_leaves_nothing(inputs, tmp_path, sig, code):
    import subprocess
    import sys
    import time

    from tests.test_reliability import _alive, _children

    d = inputs
    prm = yaml.safe_load((d / "params.yaml").read_text())
    prm["imitate"].update({"jobs": 2, "segments": 2, "segment_steps": 5, "compare_commands": True})
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(prm))
    out = tmp_path / "out"
    argv = _args(d, **{"--params": tmp_path / "p.yaml", "--model": d / "models", "--metrics": out / "m.json",
                       "--out-dir": out})
    parent = subprocess.Popen([sys.executable, "-m", "pipeline", *argv], cwd=ROOT, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE)
    seen: set[int] = set()
    t0 = time.time()
    while len(seen) < 2 and parent.poll() is None and time.time() - t0 < 120:
        seen |= _children(parent.pid)
        time.sleep(0.05)
    time.sleep(1.0)  # the workers are running their repetitions
    seen |= _children(parent.pid)
    parent.send_signal(sig)
    _, err = parent.communicate(timeout=60)
    assert parent.returncode == code, err.decode()[-500:]
    deadline = time.time() + 5
    while any(_alive(p) for p in seen) and time.time() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in seen), "a worker outlived the stage"
    assert not out.exists() or not any(out.rglob("*")), "something was written"
    assert b"Traceback" not in err


def test_a_demonstrated_note_the_babbling_never_pressed_is_an_error_naming_it(inputs, tmp_path, capsys):
    """imitate.hear_notes: the demonstration strikes MIDI 64 and no babbled frame held a key
    down: the stage stops before any run, naming the demonstration, the note and the frames."""
    d = inputs
    prm = yaml.safe_load((d / "params.yaml").read_text())
    prm["imitate"].update(refine=3, posture_prior=5.0, hear_notes=True)
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(prm))
    out = tmp_path / "out"
    assert main(_args(d, **{"--params": tmp_path / "p.yaml", "--frames": d / "frames_no_press.parquet",
                            "--metrics": out / "m.json", "--out-dir": out})) == 2
    err = capsys.readouterr().err
    assert "piano_human.parquet" in err and "64" in err and "frames_no_press.parquet" in err and "Traceback" not in err
    assert not out.exists()


def test_a_models_folder_without_a_listed_seed_is_an_error_naming_it(inputs, tmp_path, capsys):
    """train.seeds [0, 1] and a models folder holding seed_0.pt only: the stage stops before any
    run, naming the folder, the missing seed and train.seeds; nothing written."""
    import shutil

    d = inputs
    models = tmp_path / "models"
    models.mkdir()
    shutil.copy(d / "models" / "seed_0.pt", models / "seed_0.pt")
    out = tmp_path / "out"
    assert main(_args(d, **{"--model": models, "--metrics": out / "m.json", "--out-dir": out})) == 2
    err = capsys.readouterr().err
    assert str(models) in err and "seed(s) [1]" in err and "train.seeds" in err and "Traceback" not in err
    assert not out.exists()
