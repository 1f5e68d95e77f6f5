"""The closed loop's tracker carries the same measurement noise as the offline tracker."""

import dataclasses

import numpy as np

from pipeline.perception.noise import TrackerNoise
from pipeline.simulation.cameras import EYES


def test_observe_adds_the_runs_own_noise_stream(plant):
    q = [-35.0, 35.0, 0.0, 50.0]
    clean_cfg = plant.track
    try:
        clean = [plant.place(q)] + [plant.observe() for _ in range(2)]
        plant.track = dataclasses.replace(clean_cfg, noise_px=1.5, noise_seed=4)
        run = plant.runs
        noisy = [plant.place(q)] + [plant.observe() for _ in range(2)]
        again = [plant.place(q)] + [plant.observe() for _ in range(2)]
    finally:
        plant.track = clean_cfg
    for i, eye in enumerate(EYES):
        d = TrackerNoise(1.5, 4, f"plant/{run}/{eye}").offsets(3)
        got = np.array([o.v[2 * i:2 * i + 2] - c.v[2 * i:2 * i + 2] for o, c in zip(noisy, clean)])
        assert np.isfinite(got).all() and np.allclose(got, d)
    # the next run draws its own stream, not the same offsets again
    assert not np.allclose(np.array([o.v for o in again]), np.array([o.v for o in noisy]))
    # the hand itself did not move differently: the noise is on the measurement only
    assert np.allclose(np.array([o.v_true for o in noisy]), np.array([c.v_true for c in clean]))
