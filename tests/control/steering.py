"""The steering model of tests/control/conftest.py, built in a process of its own:

    python -m tests.control.steering OUT_DIR    # OUT_DIR/steering.pt (state dict), OUT_DIR/normalisation.json

It takes a minute of one core (STEER_SAMPLES of physics-only babbling, then STEER_TRAIN's 400
epochs), and the rest of the suite runs on one core too: when a session will need it, the
control conftest starts this process as soon as the tests are collected (pytest_collection_finish),
and the fixture waits for it and loads the files. The same function builds it in the test
process when the process was not started (a single test file run on its own) or failed.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

from pipeline import params as P
from pipeline.dataset.build import config_from, pairs
from pipeline.dataset.normalisation import Normalisation
from pipeline.dataset.prepare import augment
from pipeline.models import build_model
from pipeline.training.loop import fit

MODEL, NORM = "steering.pt", "normalisation.json"


def build(babble, eyes):
    """(trained torch model, Normalisation): params.yaml's model, cases and train recipe
    (STEER_TRAIN's schedule) on a physics-only babbling of STEER_SAMPLES samples."""
    from tests.control.conftest import ROOT, STEER_SAMPLES, STEER_TRAIN, physics_babble

    prm = P.load(ROOT / "params.yaml")
    sig = physics_babble(babble, eyes, STEER_SAMPLES, config_from(prm).highest_note)
    y = pairs(sig, np.arange(1, STEER_SAMPLES))
    assert np.all(np.isfinite(y))
    norm = Normalisation.fit(y)
    inputs, targets, _ = augment(norm.normalise(y), {n: prm.case_masks[n] for n in prm.train_cases})
    model = build_model(prm.model, prm.source, seed=0)
    fit(model, inputs, targets, dataclasses.replace(prm.train, **STEER_TRAIN), seed=0)
    return model, norm


def load(out: Path):
    """The model and normalisation that ``main`` wrote to ``out``."""
    import torch

    from tests.control.conftest import ROOT

    prm = P.load(ROOT / "params.yaml")
    model = build_model(prm.model, prm.source, seed=0)
    model.load_state_dict(torch.load(out / MODEL, weights_only=True))
    model.eval()
    return model, Normalisation.load(out / NORM)


def main(out: str) -> None:
    import os

    import torch

    from pipeline.workers import die_with_parent

    die_with_parent(os.getppid())  # a test session killed leaves no build behind
    from pipeline.control.plant import Plant
    from pipeline.perception.config import TrackConfig
    from tests.control.conftest import babble

    cfg = babble.__wrapped__()
    plant = Plant(cfg, TrackConfig())
    try:
        model, norm = build(cfg, plant.eyes)
    finally:
        plant.close()
    out_dir = Path(out)
    torch.save(model.state_dict(), out_dir / f".{MODEL}.tmp")
    norm.save(out_dir / NORM)
    (out_dir / f".{MODEL}.tmp").rename(out_dir / MODEL)  # the model last: its file says the build is done


if __name__ == "__main__":
    main(sys.argv[1])
