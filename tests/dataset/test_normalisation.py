import numpy as np
import pytest

from pipeline import layout
from pipeline.dataset.normalisation import Normalisation, physical_errors
from pipeline.errors import DataError


def _physical(n=50, seed=0):
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 28))
    x[:, :8] = rng.uniform(-60, 85, (n, 8))  # degrees
    x[:, 8:16] = rng.uniform(0, 320, (n, 8))  # pixels
    x[:, 16:20] = rng.choice([-1.0, 1.0], (n, 4))
    x[:, 20:] = rng.uniform(-20, 20, (n, 8))  # deg/s
    return x


def test_round_trip_and_range(tmp_path):
    x = _physical()
    norm = Normalisation.fit(x)
    y = norm.normalise(x)
    assert y.min() >= -1 - 1e-6 and y.max() <= 1 + 1e-6
    assert np.allclose(norm.denormalise(y), x, atol=1e-3)
    norm.save(tmp_path / "n.json")
    again = Normalisation.load(tmp_path / "n.json")
    assert np.allclose(again.lo, norm.lo) and again.units[0] == "deg" and again.units[8] == "px"


def test_t_and_prev_share_their_scale():
    norm = Normalisation.fit(_physical())
    for sig in layout.MODALITIES:
        t, prev = layout.BLOCKS[f"{sig}_t"].slice, layout.BLOCKS[f"{sig}_prev"].slice
        assert np.array_equal(norm.lo[t], norm.lo[prev]) and np.array_equal(norm.hi[t], norm.hi[prev])
    assert (norm.lo[16:20] == -1).all() and (norm.hi[16:20] == 1).all()


def test_errors_in_physical_units():
    x = _physical()
    norm = Normalisation.fit(x)
    y = norm.normalise(x)
    shifted = y.copy()
    shifted[:, :8] += 0.1  # 0.1 on the [-1, 1] scale = 0.1 x half range degrees
    e = physical_errors(shifted, y, norm, layout.columns_of(["q"]))
    assert e["mae"] == pytest.approx(np.mean(0.1 * norm.half_range[:8]), rel=1e-4)


def test_a_constant_channel_and_a_bad_file(tmp_path):
    x = _physical()
    x[:, 0] = x[:, 4] = 3.0
    with pytest.raises(DataError, match="q_t.shoulder_pitch is constant"):
        Normalisation.fit(x)
    (tmp_path / "bad.json").write_text('{"channels": {}}')
    with pytest.raises(DataError, match="bad.json.*q_t.shoulder_pitch"):
        Normalisation.load(tmp_path / "bad.json")
