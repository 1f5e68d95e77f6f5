"""The twin statistics on signals whose answer is known, and the authors' lag-1 figures."""

import json

import numpy as np
import pytest

from pipeline.capture import statistics as st
from pipeline.cli import main
from tests.conftest import REAL_TRAIN


def ar1(phi: float, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.zeros(n)
    e = rng.normal(size=n)
    for t in range(1, n):
        x[t] = phi * x[t - 1] + e[t]
    return x


def test_autocorrelation_of_an_ar1_process_is_phi_to_the_lag():
    x = ar1(0.9, 40000, 0)
    assert st.autocorrelation(x, 1)[0] == pytest.approx(0.9, abs=0.01)
    assert st.autocorrelation(x, 5)[0] == pytest.approx(0.9 ** 5, abs=0.02)
    two = np.stack([x, ar1(0.5, 40000, 1)], 1)
    r = st.autocorrelation(two, 1)
    assert r[0] == pytest.approx(0.9, abs=0.01) and r[1] == pytest.approx(0.5, abs=0.02)


def test_autocorrelation_of_a_sine_is_the_cosine_of_the_lag_phase_and_skips_missing():
    t = np.arange(20000)
    x = np.sin(2 * np.pi * t / 20.0)
    assert st.autocorrelation(x, 1)[0] == pytest.approx(np.cos(2 * np.pi / 20), abs=1e-3)
    assert st.autocorrelation(x, 5)[0] == pytest.approx(0.0, abs=1e-3)  # a quarter period
    holed = x.copy()
    holed[::7] = np.nan  # missing samples (hand out of view) drop their pairs only
    assert st.autocorrelation(holed, 1)[0] == pytest.approx(np.cos(2 * np.pi / 20), abs=1e-3)
    assert np.isnan(st.autocorrelation(np.ones(50), 1)[0])


def test_sign_changes_count_zero_as_a_sign_of_its_own():
    # a sine of period 20 sampled at its zeros: + (9 samples) 0 - (9) 0 ...: 4 changes per period
    x = np.round(np.sin(2 * np.pi * np.arange(2001) / 20.0), 12)
    assert st.sign_change_interval(x)[0] == pytest.approx(5.0, rel=1e-3)
    # without exact zeros (shifted half a sample): 2 changes per period
    y = np.sin(2 * np.pi * (np.arange(2001) + 0.5) / 20.0)
    assert st.sign_change_interval(y)[0] == pytest.approx(10.0, rel=1e-3)
    assert st.sign_change_interval(np.ones(10))[0] == float("inf")
    assert st.sign_change_interval(np.array([1, -1, 1, -1, 1.0]))[0] == 1.0


def test_ranges_shares_and_baselines_on_known_signals():
    t = np.arange(4000)
    v = np.stack([10 * t % 100, np.full(4000, 3.0) + t * 0.0 + (t % 2)], 1).astype(float)
    assert st.value_range(v) == [90.0, 1.0]
    ramp = np.arange(100.0)[:, None]  # moves 1 per sample over a range of 99
    hold, cv = st.baseline_mse_percent(ramp, [99.0])
    assert hold == pytest.approx(100 * (1 / 99) ** 2) and cv == pytest.approx(0.0)
    assert st.implied_range(0.46, 1.29) == pytest.approx(19.02, abs=0.01)
    assert st.implied_range(0.05, 1.85) == pytest.approx(82.7, abs=0.1)


def test_verdicts_use_the_tolerances():
    rng = np.random.default_rng(0)
    n = 2000
    u = np.stack([ar1(0.95, n, s) for s in range(4)], 1)
    q = np.cumsum(u, 0) * 0.01
    v = np.stack([ar1(0.96, n, 10 + s) for s in range(4)], 1)
    touch, sound = rng.random(n) < 0.2, rng.random(n) < 0.07
    out = st.verdicts(st.statistics(u, q, v, touch, sound))
    assert out["autocorrelation_lag1.u"]["in_tolerance"]  # 0.95 against 0.951 +- 0.03
    assert not out["autocorrelation_lag5.u"]["in_tolerance"]  # 0.95^5 = 0.77 against 0.09 +- 0.05
    assert out["share.touch"]["in_tolerance"] and out["share.sound"]["in_tolerance"]
    assert out["share.touch"]["accepted"] == [0.17, 0.22]
    assert out["sign_change_interval.u"]["accepted"] == pytest.approx([5.6 * 0.85, 5.9 * 1.15])
    assert set(out["range.q"]["per_channel"]) == {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow"}


def test_the_stage_reads_a_capture_and_names_a_bad_file(short_capture, tmp_path, capsys):
    path, stats = short_capture
    out = tmp_path / "babbling.json"
    assert main(["babbling-stats", "--input", str(path), "--metrics", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["samples"] == stats.samples
    assert doc["statistics"]["share.touch"]["value"] == pytest.approx(stats.touch / stats.samples)
    assert doc["statistics"]["autocorrelation_lag1.u"]["authors"] == 0.951
    assert "| autocorrelation_lag1.u | 0.951 |" in capsys.readouterr().out
    # q is the four babbling joints, as the tracking stage reads them (not the wrist or held joints)
    from pipeline.capture.statistics import read_recording
    from pipeline.perception.recording import read_signals
    assert np.allclose(read_recording(path)["q"], read_signals(path).q_deg, atol=1e-9)
    assert len(doc["statistics"]["autocorrelation_lag1.q"]["per_channel"]) == 4
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap")
    assert main(["babbling-stats", "--input", str(bad), "--metrics", str(tmp_path / "b.json")]) == 2
    assert "bad.mcap" in capsys.readouterr().err and not (tmp_path / "b.json").exists()


@pytest.mark.skipif(not REAL_TRAIN.exists(), reason="the authors' file is not beside the project")
def test_the_authors_lag1_figures_on_their_training_file():
    """Each row of the authors' training file holds t and t-1 (normalised): the correlation of
    the two halves is the lag-1 autocorrelation, close to the constants measured on their
    sequential recording."""
    from pipeline.dataset.matfile import load_mat

    mat = load_mat(REAL_TRAIN)
    y = np.asarray(mat.targets, dtype=np.float64)[:1845]  # the first of the four augmentation cases
    for sig, start in (("u", 20), ("v", 8), ("q", 0)):
        r = np.mean([np.corrcoef(y[:, start + c], y[:, start + 4 + c])[0, 1] for c in range(4)])
        assert r == pytest.approx(st.AUTHORS[f"autocorrelation_lag1.{sig}"][0], abs=0.01)
    changes = (np.sign(y[:, 20:24]) != np.sign(y[:, 24:28])).mean(0)
    assert np.all((1 / changes > 5.6 * 0.85) & (1 / changes < 5.9 * 1.15))
    assert 0.17 <= (y[:, 16] > 0).mean() <= 0.22 and 0.04 <= (y[:, 18] > -1).mean() <= 0.10


def test_the_v_statistics_are_of_the_tracked_v_when_given():
    n = 400
    t = np.arange(n)
    sine = np.sin(2 * np.pi * t / 20)[:, None]
    series = {"u": np.repeat(sine, 4, 1), "q": np.repeat(sine, 4, 1), "v": 40 * np.repeat(sine, 4, 1),
              "touch": t % 5 == 0, "sound": t % 10 == 0}
    jitter = np.random.default_rng(0).normal(0, 2.0, (n, 4))
    exact = st.report(series, "rec.mcap")
    tracked = st.report(series, "rec.mcap", series["v"] + jitter, "frames.parquet")
    assert "exact_projection" not in exact and "frames.parquet" in tracked["v"]
    # the tracker's jitter: constant velocity is hurt three times as much as holding still
    e, tr = exact["statistics"], tracked["statistics"]
    assert tr["constant_velocity_mse_percent.v"]["value"] - e["constant_velocity_mse_percent.v"]["value"] \
        == pytest.approx(6 * 4.0 / (tr["range.v"]["per_channel"]["x_L"] / 2) ** 2 / 4 * 100, rel=0.25)
    assert tracked["exact_projection"]["hold_mse_percent.v"] == e["hold_mse_percent.v"]
    assert tr["autocorrelation_lag1.u"] == e["autocorrelation_lag1.u"]  # only v changes
