"""The tracker's measurement noise (track.noise_px): its draws, and the track stage adding it."""

import argparse
import dataclasses
import json

import numpy as np
import pytest

from pipeline.dataset import frames as frames_table
from pipeline.errors import ParamError
from pipeline.perception import config as C, noise, recording as R


def test_no_noise_draws_nothing_and_adds_zeros():
    n = noise.TrackerNoise(0.0, 0, "babbling/left")
    assert n.rng is None and not n.offsets(5).any()


def test_noise_is_white_with_the_asked_std_and_its_own_stream():
    a = noise.TrackerNoise(1.2, 0, "babbling/left").offsets(20000)
    assert a.shape == (20000, 2)
    assert np.allclose(a.std(0), 1.2, rtol=0.02) and np.all(np.abs(a.mean(0)) < 0.03)
    lag1 = np.corrcoef(a[1:, 0], a[:-1, 0])[0, 1]
    assert abs(lag1) < 0.03  # white
    assert np.array_equal(a, noise.TrackerNoise(1.2, 0, "babbling/left").offsets(20000))  # seeded
    assert not np.allclose(a, noise.TrackerNoise(1.2, 0, "babbling/right").offsets(20000))
    assert not np.allclose(a, noise.TrackerNoise(1.2, 1, "babbling/left").offsets(20000))
    # drawn frame by frame or at once: the same sequence (the closed loop draws one frame at a time)
    one = noise.TrackerNoise(1.2, 0, "babbling/left")
    assert np.array_equal(np.concatenate([one.offsets(1) for _ in range(10)]), a[:10])


def test_noise_params_are_validated(tmp_path):
    p = tmp_path / "params.yaml"
    for text, key in (("noise_px: -1", "track.noise_px"), ("noise_px: 50", "track.noise_px"),
                      ("noise_seed: -2", "track.noise_seed")):
        p.write_text(f"track:\n  {text}\n")
        with pytest.raises(ParamError, match=key):
            C.load(p)


def test_the_track_stage_adds_the_noise_to_v_and_not_to_lost_frames(tracked, tmp_path):
    from pipeline.perception import track

    params = tmp_path / "params.yaml"
    params.write_text("track:\n  workers: 1\n  noise_px: 1.5\n  noise_seed: 3\n")
    args = argparse.Namespace(params=str(params), input=str(tracked[0]["mcap"]), frames=str(tmp_path / "f.parquet"),
                              meta_dir=str(tmp_path / "meta"), metrics=str(tmp_path / "m.json"))
    assert track.run(args) == 0
    clean, _ = frames_table.read(tracked[0]["frames"])
    noisy, meta = frames_table.read(tmp_path / "f.parquet")
    assert meta["tracker_noise"] == {"px": 1.5, "seed": 3}
    for eye in R.EYES:
        side = R.SIDE[eye]
        d = noise.TrackerNoise(1.5, 3, f"babbling/{eye}").offsets(len(clean))
        for i, ax in enumerate(("x", "y")):
            got = (noisy[f"v.{ax}_{side}"] - clean[f"v.{ax}_{side}"]).to_numpy()
            lost = clean[f"lost.{side}"].to_numpy()
            assert np.allclose(got[~lost], d[~lost, i]) and np.isnan(noisy[f"v.{ax}_{side}"][lost]).all()
        # the other signals are the same
        assert np.array_equal(noisy[f"lost.{side}"], clean[f"lost.{side}"])
    assert np.array_equal(noisy["p.touch"], clean["p.touch"])
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["overall"]["mesh_centroid"]["median_px"] != json.loads(tracked[0]["metrics"].read_text())[
        "overall"]["mesh_centroid"]["median_px"]
