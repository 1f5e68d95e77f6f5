"""A real plant (PyBullet scene, eyes, trackers) and two real MVAEs trained here, shared by the
control tests.

The small model, trained in seconds on 30 s of babbling in the plant (tracked v), is good
enough for the loop's plumbing (inputs, outputs, saturation, bad targets), not as a controller:
it does not track (measured: it drifts off even on its own training trajectories).

The steering model is trained in the test session, so that the tests that the loop moves the hand
towards a target run everywhere (a fresh clone has no models/mvae.pt): a physics-only babbling of
STEER_SAMPLES samples in the real scene (Babbler + clip_to_limits, as pipeline/capture/record.py
does, but not rendered: v is the exact projection of the hand centre in both eyes, the tracker's
target; the tests are about the control loop, not the tracker), the dataset's pairs and
normalisation, the augmentation with params.yaml's training cases, params.yaml's model and train
recipe with a shorter, faster schedule (STEER_TRAIN). Measured (load 2.5, one thread): 16 s of
babbling and ~55 s of training; it is built in a process of its own started when the tests are
collected (tests/control/steering.py), beside the rest of the suite.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from pipeline import layout
from pipeline.capture.babbling import Babbler, clip_to_limits
from pipeline.capture.config import from_dict as babble_from_dict
from pipeline.capture.record import scene_config
from pipeline.control.config import ImitateConfig
from pipeline.control.plant import Plant
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.prepare import augment
from pipeline.models import build_model
from pipeline.models.inference import NumpyModel
from pipeline.params import Train
from pipeline.perception.config import TrackConfig
from pipeline.simulation.cameras import EYES
from pipeline.simulation.robot import SPEED_LIMIT_DEG_S
from pipeline.simulation.scene import Scene
from pipeline.simulation.touch import hand_centre
from pipeline.training.loop import fit

ROOT = Path(__file__).resolve().parents[2]
BABBLE_SAMPLES = 120  # 30 s of babbling at 4 Hz
STEER_SAMPLES = 3000  # 12.5 min of babbling at 4 Hz, physics only
# params.yaml's train recipe with a short schedule of larger, faster batches. Measured on
# test_loop's targets (GOAL 33 px from the start): 220 epochs got the hand to 5 px on the path and to
# 2 px when GOAL was held on one machine, and stalled at 16 px on another (floating point differs
# by CPU); 400 epochs steer on both; 100 epochs at batch 128 stall at ~12-15 px.
STEER_TRAIN = {"epochs": 400, "batch_size": 512, "lr": 0.008, "threads": 1}
CASES = {"complete": ["q_t", "q_prev", "v_t", "v_prev", "p_t", "p_prev", "s_t", "s_prev", "u_t", "u_prev"],
         "previous_only": ["q_prev", "v_prev", "p_prev", "s_prev", "u_prev"],
         "imitation": ["q_prev", "v_t", "v_prev"], "vision_only": ["v_t", "v_prev"]}


@pytest.fixture(scope="session")
def babble():
    """The controllers' test workspace: the wide joint box, fast half-sine babbling and the
    keyboard out of the way (random amplitudes: a random walk over the whole box), where GOAL
    (test_loop.py) is reachable by the palm frame and the
    resting arm touches nothing. The pipeline's default babbling (the real robot's twin, a
    +-10 deg box with the keyboard under the hand) is tested in tests/capture."""
    return babble_from_dict({
        "seed": 0, "cycle_length": 1.5, "u_max": 20.0, "sine": "half", "pattern": "random",
        "joint_limits": {"shoulder_pitch": [-60.0, -15.0], "shoulder_roll": [15.0, 55.0],
                         "shoulder_yaw": [-15.0, 35.0], "elbow": [25.0, 85.0]},
        "keyboard_position": [-0.30, 0.20, -0.02]})


@pytest.fixture(scope="session")
def plant(babble):
    pl = Plant(babble, TrackConfig())
    yield pl
    pl.close()


@pytest.fixture
def imitate_cfg():
    return ImitateConfig(segments=1, segment_steps=6)


def babble_in(plant, samples: int, seed: int = 0) -> dict:
    """Babble in the plant as the capture does (u_k sent at t_k, updated at control_rate);
    q, tracked v and u per sample."""
    rng = np.random.default_rng(seed)
    babbler = Babbler.for_config(plant.babble, rng)
    obs = plant.place([-35.0, 35.0, 0.0, 50.0])
    q, v, u = [], [], []
    for k in range(samples):
        t0 = k / plant.babble.sample_rate
        sent, _ = plant.act(lambda c, qn: babbler.command(t0 + c * plant.dt_control, qn))
        q.append(obs.q), v.append(obs.v), u.append(sent)
        obs = plant.observe()
    return {"q": np.array(q), "v": np.array(v), "u": np.array(u)}


def physics_babble(babble, eyes, samples: int, highest_note: int) -> dict:
    """Babbling in a fresh physics Scene, as the capture runs it (u_k computed and sent at t_k,
    updated at control_rate, clipped to the joint box and the speed limit), without rendering:
    per sample q, the exact pixels of the hand centre in both eyes (v), touch and sound in the
    layout's units (p, s) and the first command sent (u)."""
    cfg = babble
    scene = Scene(scene_config(cfg))
    try:
        babbler = Babbler.for_config(cfg, np.random.default_rng(cfg.seed))
        limits = np.array([cfg.joint_limits[j] for j in layout.JOINTS], dtype=float)
        dt = 1.0 / cfg.control_rate
        speed = min(SPEED_LIMIT_DEG_S.values())
        point = hand_centre()
        out = {k: [] for k in ("q", "v", "p", "s", "u")}
        control = 0
        for _ in range(samples):
            q, _ = scene.arm_state()
            pos, rot = scene.robot.link_pose(scene.robot.hand)
            hand = pos + rot @ point
            out["v"].append([c for eye in EYES for c in eyes[eye].project(hand)[:2]])
            out["p"].append([1.0 if scene.skin.read()["touch"] else -1.0])
            sounding = [n for n, on in zip(scene.piano.notes, scene.piano.sounding) if on]
            out["s"].append([max(sounding) / highest_note if sounding else -1.0])
            for c in range(cfg.controls_per_sample):
                qc = q if c == 0 else scene.arm_state()[0]
                u, _ = clip_to_limits(babbler.command(control * dt, qc), qc, limits, dt, speed)
                if c == 0:
                    out["u"].append(u)
                scene.set_arm_velocity(u)
                control += 1
                for _ in range(cfg.steps_per_control):
                    scene.step()
            out["q"].append(q)
    finally:
        scene.close()
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def pytest_collection_modifyitems(session, config, items):
    """The tests that use steering_model run last: the longest the background build overlaps."""
    late = [i for i in items if "steering_model" in getattr(i, "fixturenames", ())]
    if late:
        ids = {id(i) for i in late}
        items[:] = [i for i in items if id(i) not in ids] + late


def pytest_collection_finish(session):
    """A session that will use steering_model starts building it now, in a process of its own
    (tests/control/steering.py): it runs on the core the rest of the suite leaves idle. Not
    under pytest-xdist (``.ci/run``'s ``-n``): every worker collects every test, so each would
    start a build, and the workers already keep the cores busy; the fixture builds it there."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        return
    if any("steering_model" in getattr(item, "fixturenames", ()) for item in session.items):
        out = Path(tempfile.mkdtemp(prefix="steering-"))
        proc = subprocess.Popen([sys.executable, "-m", "tests.control.steering", str(out)], cwd=ROOT,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        _BACKGROUND["steering"] = (proc, out)


def pytest_sessionfinish(session):
    if "steering" in _BACKGROUND:
        proc, out = _BACKGROUND.pop("steering")
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        proc.stderr.close()
        shutil.rmtree(out, ignore_errors=True)


_BACKGROUND: dict = {}


@pytest.fixture(scope="session")
def steering_model(plant, babble):
    """(frozen net, Normalisation) of an MVAE that steers: params.yaml's model, cases and train
    recipe (STEER_TRAIN's schedule) on a physics-only babbling of STEER_SAMPLES samples; built
    by the background process when the session started one, else here."""
    from tests.control import steering

    if "steering" in _BACKGROUND:
        proc, out = _BACKGROUND["steering"]
        err = proc.stderr.read()
        if proc.wait() == 0 and (out / steering.MODEL).exists():
            model, norm = steering.load(out)
            return NumpyModel(model, frozen=True), norm
        warnings.warn(f"the steering model's background build failed (exit {proc.returncode}): "
                      f"building it here\n{err[-2000:]}")
    model, norm = steering.build(babble, plant.eyes)
    return NumpyModel(model, frozen=True), norm


@pytest.fixture(scope="session")
def babbled(plant):
    return babble_in(plant, BABBLE_SAMPLES)


@pytest.fixture(scope="session")
def small_model(plant, babbled):
    """(model, frozen net, Normalisation, training pairs in physical units): an MVAE trained on the
    four cases of a short babbling run in the plant (u_k at sample k, as in the dataset)."""
    d = babbled
    k = np.arange(1, BABBLE_SAMPLES)
    k = k[np.isfinite(d["v"][k]).all(1) & np.isfinite(d["v"][k - 1]).all(1)]
    y = np.zeros((len(k), layout.DIM))
    for sig in ("q", "v", "u"):
        y[:, layout.BLOCKS[f"{sig}_t"].slice] = d[sig][k]
        y[:, layout.BLOCKS[f"{sig}_prev"].slice] = d[sig][k - 1]
    y[:, layout.columns_of(["p", "s"])] = -1.0  # no touch, silent
    norm = Normalisation.fit(y)
    inputs, targets, _ = augment(norm.normalise(y), {n: layout.mask_of(b) for n, b in CASES.items()})
    torch.manual_seed(0)
    model = build_model({"name": "mvae", "activation": "elu", "sample_latent": False}, seed=0)
    fit(model, inputs, targets, Train(epochs=60, batch_size=64, lr=3e-3), seed=0)
    return model, NumpyModel(model, frozen=True), norm, y
