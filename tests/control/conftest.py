"""A real plant (PyBullet scene, eyes, trackers) and a small MVAE trained in seconds on a
short babbling run in that plant, shared by the control tests.

The small model is a real model with the real interface, good enough for the loop's
plumbing (inputs, outputs, saturation, bad targets), not as a controller: trained on tens of
seconds of babbling it does not track (measured: it drifts off even on its own training
trajectories). The test that the model moves the hand towards a target uses the workspace
model (models/mvae.pt, 4000 samples), and skips when it is absent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from pipeline import layout
from pipeline.capture.babbling import Babbler
from pipeline.capture.config import from_dict as babble_from_dict
from pipeline.control.config import ImitateConfig
from pipeline.control.plant import Plant
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.prepare import augment
from pipeline.models import build_model
from pipeline.models.inference import frozen
from pipeline.params import Train
from pipeline.perception.config import TrackConfig
from pipeline.training.loop import fit

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "mvae.pt"
NORMALISATION = ROOT / "data" / "processed" / "normalisation.json"
BABBLE_SAMPLES = 120  # 30 s of babbling at 4 Hz
CASES = {"complete": ["q_t", "q_prev", "v_t", "v_prev", "p_t", "p_prev", "s_t", "s_prev", "u_t", "u_prev"],
         "previous_only": ["q_prev", "v_prev", "p_prev", "s_prev", "u_prev"],
         "imitation": ["q_prev", "v_t", "v_prev"], "vision_only": ["v_t", "v_prev"]}


@pytest.fixture(scope="session")
def babble():
    return babble_from_dict({"seed": 0})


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
    babbler = Babbler(plant.babble.u_max, plant.babble.cycle_length, rng)
    obs = plant.place([-35.0, 35.0, 0.0, 50.0])
    q, v, u = [], [], []
    for k in range(samples):
        t0 = k / plant.babble.sample_rate
        sent, _ = plant.act(lambda c, qn: babbler.command(t0 + c * plant.dt_control))
        q.append(obs.q), v.append(obs.v), u.append(sent)
        obs = plant.observe()
    return {"q": np.array(q), "v": np.array(v), "u": np.array(u)}


@pytest.fixture(scope="session")
def workspace_model():
    """(frozen net, Normalisation) of the pipeline's trained model; skips if it is absent."""
    from pipeline.models import load_checkpoint

    if not (MODEL.exists() and NORMALISATION.exists()):
        pytest.skip(f"{MODEL} or {NORMALISATION} absent (run the pipeline: dvc repro train)")
    model, _ = load_checkpoint(MODEL)
    return frozen(model), Normalisation.load(NORMALISATION)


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
    return model, frozen(model), norm, y
