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


# --- the held-out checks -------------------------------------------------------------------
def test_the_velocity_spectrum_finds_a_rhythm_and_a_white_floor():
    """A velocity swinging every 10 samples at 4 Hz puts its power near 0.4 Hz; white noise
    spreads it evenly over the bands (centroid at half the Nyquist frequency)."""
    t = np.arange(4000)
    swing = np.repeat(np.sin(2 * np.pi * t / 10)[:, None], 4, 1)
    sw = st.velocity_stats([swing], 4.0)
    assert sw["centroid"] == pytest.approx(np.full(4, 0.4), abs=0.12)
    assert np.all(sw["shares"][0] > 0.6)  # 0-0.5 Hz
    white = np.random.default_rng(0).normal(size=(4000, 4))
    wh = st.velocity_stats([white], 4.0)
    assert wh["centroid"] == pytest.approx(np.full(4, 1.0), abs=0.05)
    assert wh["shares"] == pytest.approx(np.full((4, 4), 0.25), abs=0.03)
    assert wh["bands_hz"] == [[0.0, 0.5], [0.5, 1.0], [1.0, 1.5], [1.5, 2.0]]


def test_short_fragments_give_the_autocorrelation_of_the_whole_sequence():
    """The real file's fragments are short: the estimator pools every lag-k pair inside them,
    so cutting one long AR(1) sequence into pieces of 3-25 samples keeps its autocorrelation
    (up to the pieces' own means, which the pooled mean does not remove)."""
    x = np.repeat(ar1(0.7, 20000, 1)[:, None], 2, 1)
    whole, _ = st.velocity_autocorrelation([x], 4)
    cuts = np.cumsum(np.random.default_rng(2).integers(3, 26, 2000))
    pieces = [p for p in np.split(x, cuts[cuts < len(x)]) if len(p)]
    cut, pairs = st.velocity_autocorrelation(pieces, 4)
    assert cut == pytest.approx(whole, abs=0.03)
    assert whole[1:, 0] == pytest.approx(0.7 ** np.arange(1, 5), abs=0.03)
    assert pairs[0] == len(x) and pairs[1] == len(x) - len(pieces)


def test_re_chained_rows_give_the_velocities_of_the_sequence():
    from tests.conftest import synthetic_rows

    rows = synthetic_rows(300).astype(np.float64)
    shuffled = rows[np.random.default_rng(0).permutation(len(rows))]
    seqs = st.fragment_velocities(shuffled)
    v = rows[:, 8:12]
    expected = v - rows[:, 12:16]
    longest = max(seqs, key=len)
    assert len(longest) > 100  # the smooth synthetic path re-chains into long runs
    start = int(np.argmin(np.abs(expected - longest[0]).sum(1)))
    assert np.allclose(longest, expected[start:start + len(longest)], atol=1e-6)
    assert sum(len(s) for s in seqs) == len(rows)


def test_position_bins_hold_equal_counts_and_say_where_a_flag_falls():
    y = np.linspace(-1, 1, 1000)
    flag = y > np.quantile(y, 0.8)  # only in the top fifth
    b = st.by_position(np.r_[y, np.nan], np.r_[flag, True])  # NaN positions skipped
    assert b["samples"] == 1000 and b["where"] == pytest.approx([0, 0, 0, 0, 1])
    assert b["share"] == pytest.approx([0, 0, 0, 0, 1], abs=0.01)


def _series(n=600, seed=0):
    t = np.arange(n)
    rng = np.random.default_rng(seed)
    sine = np.sin(2 * np.pi * t / 12)[:, None]
    v = 40 * np.repeat(sine, 4, 1) + rng.normal(0, 1, (n, 4))
    return {"u": np.repeat(sine, 4, 1), "q": np.repeat(sine, 4, 1), "v": v, "touch": v[:, 1] > 30,
            "sound": v[:, 1] > 38, "fps": 4.0}


def test_held_out_checks_carry_the_real_value_the_twins_and_no_verdict():
    """Each held-out check: held_out true, the real and the twin's values and their distance;
    none carries a verdict key, so none can turn a simulated cell's 'not judged' into a verdict
    (pipeline.report.verdicts reads every verdict key of babbling.json)."""
    from pipeline.report import verdicts
    from tests.conftest import synthetic_rows

    series = _series()
    doc = st.report(series, "rec.mcap", real_rows=synthetic_rows(400).astype(np.float64), real_source="real.mat")
    checks = doc["held_out_checks"]
    assert set(checks) <= set(doc["held_out"]) and len(checks) >= 8
    for key, e in checks.items():
        assert e["held_out"] is True and e["tuned_by"] is None and e["available"] is True, key
        assert e["real"] is not None and e["twin"] is not None and ("distance" in e or "ratio" in e), key
        assert e["real_source"] == "real.mat"
    assert not [p for p in verdicts.statistics(doc) if p.startswith("held_out_checks")]
    assert verdicts.statistics(doc) == verdicts.statistics({k: v for k, v in doc.items() if k != "held_out_checks"})
    # without the real rows: the twin's side only, each check saying so
    twin_only = st.report(series, "rec.mcap")["held_out_checks"]
    assert all(e["available"] is False and "real" not in e and e["twin"] is not None for e in twin_only.values())
    text = st.held_out_markdown(doc)
    assert "velocity_spectrum_centroid.v: real" in text and "touch_by_image_y.p" in text


def test_a_real_side_equal_to_the_twin_is_at_distance_zero():
    """The real side computed from rows built of the twin's own samples (re-chained into one
    sequence): the velocity checks' distances are 0 and their ratio 1; the position checks'
    differ only by the first sample, which no row holds at t."""
    from pipeline import layout

    series = _series(400)
    v = series["v"]
    rows = np.zeros((len(v) - 1, layout.DIM))
    vs = st.scaled(v)
    rows[:, layout.BLOCKS["v_t"].slice], rows[:, layout.BLOCKS["v_prev"].slice] = vs[1:], vs[:-1]
    p = np.where(series["touch"], 1, -1)
    s = np.where(series["sound"], 0.5, -1)
    rows[:, layout.BLOCKS["p_t"].start], rows[:, layout.BLOCKS["p_prev"].start] = p[1:], p[:-1]
    rows[:, layout.BLOCKS["s_t"].start], rows[:, layout.BLOCKS["s_prev"].start] = s[1:], s[:-1]
    rows[:, layout.BLOCKS["q_t"].start] = np.linspace(-1, 1, len(rows))  # every row distinct
    rows[1:, layout.BLOCKS["q_prev"].start] = rows[:-1, layout.BLOCKS["q_t"].start]
    rows[0, layout.BLOCKS["q_prev"].start] = -1.5  # no predecessor
    checks = st.report(series, "rec.mcap", real_rows=rows, real_source="same")["held_out_checks"]
    for key, e in checks.items():
        assert e["distance" if "distance" in e else "ratio"] is not None, key
        if "distance" in e:
            assert e["distance"] == pytest.approx(0, abs=1e-9 if key.startswith("velocity") else 0.02), key
    assert checks["velocity_spectrum_centroid.v"]["ratio"] == pytest.approx(1.0, abs=1e-6)


def test_the_stage_says_not_available_without_the_real_file(short_capture, tmp_path, capsys):
    path, _ = short_capture
    out = tmp_path / "babbling.json"
    assert main(["babbling-stats", "--input", str(path), "--metrics", str(out), "--real", str(tmp_path / "none.mat")]) == 0
    doc = json.loads(out.read_text())
    e = doc["held_out_checks"]["velocity_spectrum_centroid.v"]
    assert e["available"] is False and "none.mat" in e["why"] and e["twin"] is not None
    assert "not available: no file" in capsys.readouterr().out
    bad = tmp_path / "bad.mat"
    bad.write_bytes(b"not a mat file")
    assert main(["babbling-stats", "--input", str(path), "--metrics", str(tmp_path / "b.json"), "--real", str(bad)]) == 2
    assert "bad.mat" in capsys.readouterr().err and not (tmp_path / "b.json").exists()


@pytest.mark.skipif(not REAL_TRAIN.exists(), reason="the authors' file is not beside the project")
def test_the_held_out_checks_on_the_authors_file(short_capture, tmp_path):
    """The real side from the authors' training file: 1845 distinct samples, their velocities
    re-chained into 583 fragments."""
    path, _ = short_capture
    out = tmp_path / "babbling.json"
    assert main(["babbling-stats", "--input", str(path), "--metrics", str(out), "--real", str(REAL_TRAIN)]) == 0
    e = json.loads(out.read_text())["held_out_checks"]["velocity_autocorrelation.v"]
    assert e["available"] is True and e["real_pairs"][0] == 1845 - 583
    assert all(-1 <= r <= 1 for r in e["real"])
