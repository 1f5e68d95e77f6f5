"""`babbling-stats`: how the babbling moves, beside the real iCub's babbling (the twin check).

From one babbling recording: the lag-1 autocorrelation of the commands u, the hand in the
eyes v and the joints q (averaged over a block's channels), the lag-5 one of u, the samples
between sign changes of each joint's command, the shares of samples with touch and with a
note sounding, the range of each joint and image axis, and the one-step MSE% of v of holding
still and of constant velocity. Beside each: the authors' value (constants below, with their
source) and whether ours lies within the tolerance.

v is the exact projection of the hand centre (the recording's ground truth) in the samples
where it is in view: the statistics of the babbling itself, before any tracker. Given the
recording's frames table (``--frames``), the v statistics are those of the tracked v instead,
what the model is trained on and what the authors' values are of (their tracker's output); the
exact projection's are kept beside.

Every statistic above was a target of the simulator's tuning (``TUNED``: the parameter). The
held-out checks (``held_out_checks``) are not: the spectrum of v's per-sample velocity, where
the hand is in the image, and touch and sound per fifth of the hand's image position, each
computed the same way on the twin and on the authors' training file (``--real``), with the
distance between the two. Without that file they say "not available" and give the twin's side.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from pipeline import paper
from pipeline.errors import DataError
from pipeline.io import write_json
from pipeline.layout import BLOCKS, JOINTS, URDF_JOINTS, VISION

log = logging.getLogger(__name__)

# --- the authors' values ---------------------------------------------------------------
# The real iCub's babbling as measured for this project on the authors' published test file
# (pipeline.paper.REAL_BABBLING). The lag-1 figures can be checked on the authors' training
# file (each row holds t and t-1): tests/capture/test_statistics.py does when the file is
# beside the project.
AUTHORS_RECORDING = paper.AUTHORS_RECORDING
# Ranges: implied by the paper's Table 3, where each MSE% (on the [-1, 1] scale / 4) sits
# beside an error in units. An RMS error e on a channel of range R is e / (R / 2) on the
# [-1, 1] scale, so MSE% = 100 (2 e / R)^2 / 4 = 100 (e / R)^2, and R = e / sqrt(MSE% / 100).
PAPER_UNITS = paper.TABLE3_UNITS  # Table 3: (MSE%, the error in units) of q (deg), v (px), u (deg/s)


def implied_range(mse_percent: float, error: float) -> float:
    """The channel range R for which an RMS error ``error`` is ``mse_percent`` MSE%."""
    return error / math.sqrt(mse_percent / 100.0)


AUTHORS = {
    **paper.REAL_BABBLING,
    "range.q": (float(np.mean([implied_range(*c) for c in PAPER_UNITS["q"]])),
                "the paper's Table 3: MSE% and deg of joint reconstruction, R = e / sqrt(MSE%/100)"),
    "range.v": (implied_range(*PAPER_UNITS["v"][0]),
                "the paper's Table 3: MSE% and px of vision reconstruction, R = e / sqrt(MSE%/100)"),
    "range.u": (float(np.mean([implied_range(*c) for c in PAPER_UNITS["u"]])),
                "the paper's Table 3: MSE% and deg/s of motor reconstruction, R = e / sqrt(MSE%/100)"),
}
# (kind, size): "abs" = within +-size of the value; "rel" = within +-size x the value (of a
# range's ends); "within" = inside the authors' range
TOLERANCE = {
    "autocorrelation_lag1.u": ("abs", 0.03),
    "autocorrelation_lag1.v": ("abs", 0.03),
    "autocorrelation_lag1.q": ("abs", 0.03),
    "autocorrelation_lag5.u": ("abs", 0.05),
    "sign_change_interval.u": ("rel", 0.15),
    "share.touch": ("within", None),
    "share.sound": ("within", None),
    "range.q": ("rel", 0.40),
    "range.v": ("rel", 0.40),
    "range.u": ("rel", 0.40),
    "hold_mse_percent.v": ("rel", 0.40),
    "constant_velocity_mse_percent.v": ("rel", 0.40),
}


# Which parameter of the simulator was chosen to hit each statistic (docs/simulation.md): a
# statistic the twin was tuned to match is no evidence that the twin is as hard as the robot.
# Every statistic above was; a verdict against the paper needs a held-out check instead.
TUNED = {
    "autocorrelation_lag1.u": "babble.cycle_length, babble.sine (the robot's half sines of 10 samples)",
    "autocorrelation_lag1.v": "babble.pattern, babble.reach (out-and-back, chosen on the lag-1 of q and u)",
    "autocorrelation_lag1.q": "babble.pattern, babble.reach (out-and-back, chosen on the lag-1 of q and u)",
    "autocorrelation_lag5.u": "babble.cycle_length",
    "sign_change_interval.u": "babble.cycle_length",
    "share.touch": "babble.keyboard_position (the key tops' height)",
    "share.sound": "piano.ON_FRACTION (a note sounds at 0.9 of the key travel) and babble.keyboard_position",
    "range.q": "babble.joint_limits",
    "range.v": "babble.joint_limits, babble.eye_tilt, babble.eye_version",
    "range.u": "babble.u_max",
    "hold_mse_percent.v": "track.noise_px (chosen from this and the constant-velocity figure)",
    "constant_velocity_mse_percent.v": "track.noise_px (chosen from this and the hold-still figure)",
}


# --- held-out checks: statistics no parameter of the simulator was fitted to --------------
# Computed on the twin's babbling and, the same way, on the authors' training file (the study's
# fetch stage brings it in; read by path, never copied): the real value, the twin's, and their
# ratio or distance. No tolerance and no verdict key (in_tolerance, ok ...): these report how
# far the twin is from the robot; they do not unlock a verdict against the paper by themselves
# (pipeline.report.verdicts reads every verdict key of this file).
REAL_FILE = "studies/icub2019/data/external/zambelli2019/final_database_train.mat"
REAL_FPS = 4.0  # the authors' recordings: 4 Hz (pipeline.paper.AUTHORS_RECORDING)
# The spectrum of v's per-sample velocity (dv_t = v_t - v_{t-1}, a row's own t and t-1 halves).
# The authors' file holds 1845 shuffled samples; re-chained (pipeline.dataset.fragments) they
# make 583 fragments, half of them 1-2 samples long and 59 of at least 8: too short for
# windowed periodograms (Welch), and a single pair gives only the velocity's variance, no
# spectrum. So the velocity's autocorrelation is estimated lag by lag from every pair of
# samples k apart inside a fragment (lag 8, 2 s, still rests on 223 pairs), and the spectrum
# is its Fourier transform under a Bartlett window (Blackman-Tukey). The twin goes through
# the same estimator on its tracked runs, so that the estimator's own bias is shared.
SPECTRUM_MAX_LAG = 8
SPECTRUM_BANDS = 4  # equal bands from 0 to the Nyquist frequency (0-0.5-1-1.5-2 Hz at 4 Hz)
POSITION_BINS = 5  # bins of the hand's image coordinate, each holding a fifth of the samples
HELD_OUT_NOTE = ("Held out: no parameter of the simulator was chosen to match these. The velocity's lag-1 "
                 "autocorrelation is not quite free of the tuning: it is about 1 - CV / (2 hold) of the two tuned "
                 "one-step baselines (track.noise_px); the longer lags and the band shares are free. On the real "
                 "side the longer lags rest on the longer re-chained fragments only (real_pairs). The touch and "
                 "sound shares per bin rest on the tuned overall shares; where in the image they happen (where_*, "
                 "the distance) does not.")


def fragment_velocities(rows: np.ndarray) -> list[np.ndarray]:
    """v's per-sample velocity (v_t - v_{t-1}, the [-1, 1] scale) of complete 28-column rows
    in time order within each re-chained fragment (pipeline.dataset.fragments.chain)."""
    from pipeline.dataset import fragments

    rows = np.asarray(rows, dtype=np.float64)
    dv = rows[:, BLOCKS["v_t"].slice] - rows[:, BLOCKS["v_prev"].slice]
    return [dv[f] for f in fragments.chain(rows)]


def run_velocities(v) -> list[np.ndarray]:
    """v's per-sample velocity over each run of consecutive samples where v is finite (N x 4,
    NaN = lost)."""
    v = _2d(v)
    dv = np.diff(v, axis=0)
    idx = np.nonzero(np.isfinite(dv).all(1))[0]
    if not len(idx):
        return []
    return [dv[r] for r in np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1)]


def velocity_autocorrelation(sequences, max_lag: int = SPECTRUM_MAX_LAG) -> tuple[np.ndarray, list[int]]:
    """(lags 0..max_lag x channels, pairs per lag): the autocorrelation of sequences of
    velocities (each T x C), every pair of samples k apart inside one sequence, about the
    pooled mean and variance."""
    seqs = [np.asarray(x, dtype=np.float64) for x in sequences if len(x)]
    if not seqs:
        raise ValueError("no velocity samples")
    pooled = np.concatenate(seqs)
    mu, var = pooled.mean(0), pooled.var(0)
    acf, pairs = [], []
    for k in range(max_lag + 1):
        num, n = np.zeros(pooled.shape[1]), 0
        for x in seqs:
            if len(x) > k:
                num += ((x[:len(x) - k] - mu) * (x[k:] - mu)).sum(0)
                n += len(x) - k
        if n == 0:
            raise ValueError(f"no pair of samples {k} apart: the sequences are too short for lag {max_lag}")
        acf.append(np.where(var > 0, num / n / np.where(var > 0, var, 1), np.nan))
        pairs.append(n)
    return np.array(acf), pairs


def spectrum(acf: np.ndarray, fps: float, points: int = 201) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies 0..fps/2 in Hz, power spectral density per channel, points x C) from an
    autocorrelation (lags 0..M x C) under a Bartlett window; negative estimates clipped to 0."""
    m = len(acf) - 1
    f = np.linspace(0.0, fps / 2, points)
    lags = np.arange(1, m + 1)
    w = 1.0 - lags / (m + 1)
    cos = np.cos(2 * np.pi * np.outer(f / fps, lags))  # points x M
    psd = acf[0][None, :] + 2 * cos @ (w[:, None] * acf[1:])
    return f, np.clip(psd, 0.0, None)


def spectrum_summary(f: np.ndarray, psd: np.ndarray, bands: int = SPECTRUM_BANDS) -> tuple[np.ndarray, np.ndarray]:
    """(the spectral centroid per channel in Hz, the share of power per band x channel), over
    ``bands`` equal bands from 0 to f's top (trapezoidal integration)."""
    def integral(y, x):
        return np.trapezoid(y, x, axis=0)

    total = integral(psd, f)
    centroid = integral(f[:, None] * psd, f) / total
    edges = np.linspace(f[0], f[-1], bands + 1)
    shares = []
    for a, b in zip(edges[:-1], edges[1:]):
        inside = (f >= a) & (f <= b)
        shares.append(integral(psd[inside], f[inside]) / total)
    return centroid, np.array(shares)


def velocity_stats(sequences, fps: float) -> dict:
    acf, pairs = velocity_autocorrelation(sequences)
    f, psd = spectrum(acf, fps)
    centroid, shares = spectrum_summary(f, psd)
    edges = np.linspace(0.0, fps / 2, SPECTRUM_BANDS + 1)
    return {"acf": acf, "pairs": pairs, "centroid": centroid, "shares": shares,
            "bands_hz": [[float(a), float(b)] for a, b in zip(edges[:-1], edges[1:])],
            "samples": int(sum(len(x) for x in sequences)), "sequences": len(sequences)}


def scaled(v, lo=None, hi=None) -> np.ndarray:
    """v on the [-1, 1] scale of each channel's range (max - min over the finite values), as
    the dataset normalises it."""
    v = _2d(v)
    lo = np.nanmin(v, 0) if lo is None else lo
    hi = np.nanmax(v, 0) if hi is None else hi
    return 2 * (v - lo) / np.where(hi > lo, hi - lo, 1.0) - 1


def by_position(coordinate, flag, bins: int = POSITION_BINS) -> dict:
    """Over ``bins`` bins of a coordinate holding equal shares of its samples (its own
    quantiles: robust to a few outliers stretching the range): the bins' edges, the share of a
    bin's samples where ``flag`` holds, and the share of the flagged samples that fall in each
    bin (where). NaN coordinates skipped."""
    c = np.asarray(coordinate, dtype=np.float64)
    flag = np.asarray(flag, dtype=bool)
    ok = np.isfinite(c)
    c, flag = c[ok], flag[ok]
    if len(c) < bins:
        raise ValueError(f"{len(c)} samples with a position: too few for {bins} bins")
    edges = np.quantile(c, np.linspace(0, 1, bins + 1))
    b = np.clip(np.searchsorted(edges[1:-1], c, side="right"), 0, bins - 1)
    count = np.bincount(b, minlength=bins)
    hits = np.bincount(b[flag], minlength=bins)
    return {"edges": edges.tolist(), "share": [float(h / n) if n else None for h, n in zip(hits, count)],
            "where": (hits / max(int(flag.sum()), 1)).tolist(), "samples": int(len(c)), "flagged": int(flag.sum())}


POSITION_PERCENTILES = (5, 25, 50, 75, 95)


def position_percentiles(coordinate) -> list[float]:
    c = np.asarray(coordinate, dtype=np.float64)
    return np.percentile(c[np.isfinite(c)], POSITION_PERCENTILES).tolist()


def held_out_series_twin(v, touch, sound) -> dict:
    """The twin's inputs to the held-out checks: v in px (N x 4, NaN = lost), touch and sound (N)."""
    v = _2d(v)
    vs = scaled(v)
    both = np.isfinite(v).all(1)
    return {"velocities": run_velocities(v), "x": np.where(both, vs[:, [0, 2]].mean(1), np.nan),
            "y": np.where(both, vs[:, [1, 3]].mean(1), np.nan), "touch": np.asarray(touch, bool),
            "sound": np.asarray(sound, bool)}


def held_out_series_real(rows: np.ndarray) -> dict:
    """The same from the authors' distinct complete rows (the [-1, 1] scale of their recording):
    touch p_t > 0, a note sounding s_t > -1."""
    rows = np.asarray(rows, dtype=np.float64)
    v = rows[:, BLOCKS["v_t"].slice]
    return {"velocities": fragment_velocities(rows), "x": v[:, [0, 2]].mean(1), "y": v[:, [1, 3]].mean(1),
            "touch": rows[:, BLOCKS["p_t"].start] > 0, "sound": rows[:, BLOCKS["s_t"].start] > -1 + 1e-6}


def read_real(path) -> np.ndarray:
    """The authors' distinct complete samples (each once, first appearance order) of a file in
    their format (pipeline.dataset.matfile: a bad file is a DataError naming it)."""
    from pipeline.dataset.matfile import load_mat

    mat = load_mat(path)
    rows = np.asarray(mat.targets, dtype=np.float64)
    _, first = np.unique(rows, axis=0, return_index=True)
    return rows[np.sort(first)]


def _ratio(twin, real):
    return float(twin / real) if real not in (0, None) and twin is not None and np.isfinite(real) else None


def _tv(a, b) -> float:
    """The total variation distance of two distributions over the same bins (0 same, 1 disjoint)."""
    return float(0.5 * np.abs(np.asarray(a, float) - np.asarray(b, float)).sum())


def held_out(twin: dict, twin_fps: float, real: dict | None, real_source: str, why_missing: str = "") -> dict:
    """The held-out checks, name -> entry: ``held_out: true``, what it measures, the twin's
    value, and (when the real file is there) the real value, their ratio or distance; else
    ``available: false`` with why."""
    base = {"held_out": True, "tuned_by": None, "real_source": real_source if real is not None else None}
    if real is None:
        base.update({"available": False, "why": why_missing})
    else:
        base["available"] = True
    out = {}
    try:
        tw = velocity_stats(twin["velocities"], twin_fps)
        rl = velocity_stats(real["velocities"], REAL_FPS) if real is not None else None
    except ValueError as exc:  # too few consecutive samples for the lags (a short recording)
        for key in ("velocity_autocorrelation.v", "velocity_spectrum_centroid.v", "velocity_spectrum_bands.v"):
            out[key] = {**base, "available": False, "why": f"not computed: {exc}", "twin": None}
        tw = None
    if tw is not None:
        out.update(_velocity_checks(base, tw, rl))
    out.update(_position_checks(base, twin, real))
    return out


def _velocity_checks(base: dict, tw: dict, rl: dict | None) -> dict:
    out = {}
    lags = list(range(1, SPECTRUM_MAX_LAG + 1))

    def mean_over(x):
        return float(np.nanmean(x))

    e = {**base, "what": f"autocorrelation of v's per-sample velocity at lags 1-{SPECTRUM_MAX_LAG} (mean over "
                         "the 4 channels); distance: the largest difference over the lags",
         "lags": lags, "twin": [mean_over(r) for r in tw["acf"][1:]], "twin_pairs": tw["pairs"][1:]}
    if rl is not None:
        e.update({"real": [mean_over(r) for r in rl["acf"][1:]], "real_pairs": rl["pairs"][1:],
                  "distance": float(np.max(np.abs(np.nanmean(tw["acf"][1:], 1) - np.nanmean(rl["acf"][1:], 1))))})
    out["velocity_autocorrelation.v"] = e

    e = {**base, "what": "spectral centroid (Hz) of v's per-sample velocity (Blackman-Tukey, lags 0-"
                         f"{SPECTRUM_MAX_LAG}, Bartlett window), per channel; value: the mean over channels",
         "twin": mean_over(tw["centroid"]), "per_channel": {c: {"twin": float(x)} for c, x in zip(VISION, tw["centroid"])}}
    if rl is not None:
        e.update({"real": mean_over(rl["centroid"]), "ratio": _ratio(mean_over(tw["centroid"]), mean_over(rl["centroid"]))})
        for c, x in zip(VISION, rl["centroid"]):
            e["per_channel"][c].update({"real": float(x), "ratio": _ratio(e["per_channel"][c]["twin"], float(x))})
    out["velocity_spectrum_centroid.v"] = e

    e = {**base, "what": "share of the power of v's per-sample velocity in each band (mean over channels); "
                         "distance: the total variation distance of the band shares, mean over channels",
         "bands_hz": tw["bands_hz"], "twin": np.nanmean(tw["shares"], 1).tolist()}
    if rl is not None:
        e.update({"real": np.nanmean(rl["shares"], 1).tolist(),
                  "ratio": [_ratio(a, b) for a, b in zip(np.nanmean(tw["shares"], 1), np.nanmean(rl["shares"], 1))],
                  "distance": float(np.mean([_tv(tw["shares"][:, c], rl["shares"][:, c]) for c in range(len(VISION))]))})
    out["velocity_spectrum_bands.v"] = e
    return out


def _position_checks(base: dict, twin: dict, real: dict | None) -> dict:
    out = {}
    for axis in ("y", "x"):
        e = {**base, "what": f"percentiles {', '.join(map(str, POSITION_PERCENTILES))} of the hand's image {axis} (mean "
                             "of the eyes, on the [-1, 1] scale of its range): where the hand spends its time; "
                             "distance: the largest difference",
             "percentiles": list(POSITION_PERCENTILES), "twin": position_percentiles(twin[axis])}
        if real is not None:
            e["real"] = position_percentiles(real[axis])
            e["distance"] = float(np.max(np.abs(np.subtract(e["twin"], e["real"]))))
        out[f"image_position_{axis}.v"] = e
    for flag, label in (("touch", "touch"), ("sound", "a note sounding")):
        for axis in ("y", "x"):
            t = by_position(twin[axis], twin[flag])
            e = {**base, "what": f"share of samples with {label} per fifth of the hand's image {axis} (mean of the "
                                 f"eyes; {POSITION_BINS} bins of equal sample counts, lowest {axis} first); distance: the "
                                 f"total variation distance of where the {flag} samples fall (where_*), 0 = the same "
                                 "places, 1 = disjoint",
                 "twin": t["share"], "where_twin": t["where"]}
            if real is not None:
                r = by_position(real[axis], real[flag])
                e.update({"real": r["share"], "where_real": r["where"],
                          "ratio": [_ratio(a, b) for a, b in zip(t["share"], r["share"])],
                          "distance": _tv(t["where"], r["where"])})
            out[f"{flag}_by_image_{axis}.{'p' if flag == 'touch' else 's'}"] = e
    return out


def held_out_markdown(doc: dict) -> str:
    """The held-out checks of a babbling.json as a list (the report's babbling section)."""
    checks = doc.get("held_out_checks") or {}
    if not checks:
        return ""

    def fmt(x):
        if x is None:
            return "-"
        if isinstance(x, list):
            return " / ".join(fmt(y) for y in x)
        return f"{x:.3g}" if isinstance(x, float) else str(x)

    first = next(iter(checks.values()))
    head = ("Held-out checks (no parameter of the simulator was fitted to them), real robot "
            + (f"(`{first['real_source']}`)" if first.get("available") else f"not available: {first.get('why')}")
            + " against the twin:")
    lines = [head, ""]
    for key, e in checks.items():
        line = f"- {key}: real {fmt(e.get('real'))}, twin {fmt(e.get('twin'))}"
        if e.get("lags"):
            line += f" (lags {e['lags'][0]}-{e['lags'][-1]})"
        if e.get("percentiles"):
            line += f" (percentiles {' / '.join(map(str, e['percentiles']))})"
        if "where_twin" in e:
            line += " (per fifth of the samples, lowest first)"
        if e.get("bands_hz"):
            line += f" (bands {', '.join(f'{a:g}-{b:g}' for a, b in e['bands_hz'])} Hz)"
        if e.get("ratio") is not None and not isinstance(e["ratio"], list):
            line += f"; ratio {fmt(e['ratio'])}"
        if e.get("distance") is not None:
            line += f"; distance {fmt(e['distance'])}"
        if e.get("where_real") is not None:
            line += f"; where: real {fmt(e['where_real'])}, twin {fmt(e['where_twin'])}"
        lines.append(line)
    return "\n".join(lines + ["", doc.get("held_out_note", HELD_OUT_NOTE)])


# --- the statistics ----------------------------------------------------------------------
def _2d(x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    return x[:, None] if x.ndim == 1 else x


def autocorrelation(x, lag: int) -> list[float]:
    """Per channel: the Pearson correlation of x[t] and x[t + lag] over the pairs where both are
    finite (NaN = missing). x: N or N x C. A constant channel gives NaN."""
    x = _2d(x)
    if lag < 1 or lag >= len(x):
        raise ValueError(f"lag must be in [1, {len(x) - 1}], got {lag}")
    out = []
    for a, b in zip(x[:-lag].T, x[lag:].T):
        ok = np.isfinite(a) & np.isfinite(b)
        a, b = a[ok], b[ok]
        if len(a) < 3 or a.std() == 0 or b.std() == 0:
            out.append(float("nan"))
            continue
        out.append(float(np.corrcoef(a, b)[0, 1]))
    return out


def sign_change_interval(u) -> list[float]:
    """Per channel: samples per sign change, (pairs) / (pairs (u_{t-1}, u_t) whose signs differ),
    over the pairs where both are finite. An exact zero is a sign of its own, as in the
    authors' figure: a command starts every cycle at exactly 0 (7-18 % of a joint's commands
    in the authors' training file are exactly 0), so + 0 + counts two changes. inf when the
    sign never changes."""
    u = _2d(u)
    out = []
    for col in u.T:
        a, b = col[:-1], col[1:]
        ok = np.isfinite(a) & np.isfinite(b)
        changes = int(np.count_nonzero(np.sign(a[ok]) != np.sign(b[ok])))
        out.append(float(ok.sum() / changes) if changes else float("inf"))
    return out


def value_range(x) -> list[float]:
    """Per channel: max - min over the finite values."""
    return [float(np.nanmax(c) - np.nanmin(c)) for c in _2d(x).T]


def baseline_mse_percent(v, ranges) -> tuple[float, float]:
    """One-step MSE% (on the [-1, 1] scale of each channel's range, / 4 x 100) of holding still
    (v_t = v_{t-1}) and of constant velocity (v_t = 2 v_{t-1} - v_{t-2}), over the samples where
    the three are finite, averaged over the channels."""
    v = _2d(v)
    half = np.asarray(ranges, dtype=np.float64) / 2
    hold, cv = [], []
    for c in range(v.shape[1]):
        x = v[:, c] / half[c]
        t, p1, p2 = x[2:], x[1:-1], x[:-2]
        ok = np.isfinite(t) & np.isfinite(p1) & np.isfinite(p2)
        hold.append(np.mean((t[ok] - p1[ok]) ** 2) / 4 * 100)
        cv.append(np.mean((t[ok] - 2 * p1[ok] + p2[ok]) ** 2) / 4 * 100)
    return float(np.mean(hold)), float(np.mean(cv))


def statistics(u, q, v, touch, sound) -> dict:
    """The twin statistics of one babbling: u, q (N x 4), v (N x 4, NaN out of view), touch and
    sound (N, bool)."""
    rv = value_range(v)
    hold, cv = baseline_mse_percent(v, rv)
    per = {
        "autocorrelation_lag1.u": autocorrelation(u, 1),
        "autocorrelation_lag1.v": autocorrelation(v, 1),
        "autocorrelation_lag1.q": autocorrelation(q, 1),
        "autocorrelation_lag5.u": autocorrelation(u, 5),
        "sign_change_interval.u": sign_change_interval(u),
        "range.q": value_range(q),
        "range.v": rv,
        "range.u": value_range(u),
    }
    names = {"u": JOINTS, "q": JOINTS, "v": VISION}
    out = {}
    for key, vals in per.items():
        chans = names[key.split(".")[1]]
        entry = {"per_channel": dict(zip(chans, vals))}
        if key.startswith("autocorrelation"):
            entry["value"] = float(np.nanmean(vals))  # averaged over the block's channels
        out[key] = entry
    out["share.touch"] = {"value": float(np.mean(touch))}
    out["share.sound"] = {"value": float(np.mean(sound))}
    out["hold_mse_percent.v"] = {"value": hold}
    out["constant_velocity_mse_percent.v"] = {"value": cv}
    return out


def _bounds(key: str) -> tuple[float, float]:
    ref = AUTHORS[key][0]
    kind, size = TOLERANCE[key]
    lo, hi = (ref, ref) if not isinstance(ref, tuple) else ref
    if kind == "abs":
        return lo - size, hi + size
    if kind == "rel":
        return lo * (1 - size), hi * (1 + size)
    return lo, hi


def verdicts(stats: dict) -> dict:
    """Each statistic with the authors' value, the accepted interval and the verdict: a
    statistic given per channel is in tolerance when every channel is (the autocorrelations:
    their average over the channels)."""
    out = {}
    for key, entry in stats.items():
        lo, hi = _bounds(key)
        if "value" in entry:
            checked = [entry["value"]]
        else:
            checked = list(entry["per_channel"].values())
        ok = all(np.isfinite(x) and lo <= x <= hi for x in checked)
        ref, source = AUTHORS[key]
        kind, size = TOLERANCE[key]
        out[key] = {**entry, "authors": list(ref) if isinstance(ref, tuple) else ref,
                    "source": source, "tolerance": {"kind": kind, "size": size},
                    "accepted": [lo, hi], "in_tolerance": bool(ok), "tuned_by": TUNED.get(key)}
    return out


# --- reading a recording ------------------------------------------------------------------
TOPICS = ("/joint_commands", "/joint_states", "/touch", "/piano/keys", "/ground_truth/hand")


def _arm_positions(msg, path) -> list[float]:
    """The four babbling joints' positions (rad, JOINTS order) of one /joint_states message,
    which also holds the wrist and the held joints: picked by their URDF names."""
    by_name = {j.name: j.position for j in msg.joints}
    missing = [URDF_JOINTS[j] for j in JOINTS if URDF_JOINTS[j] not in by_name]
    if missing:
        raise DataError(path, f"a /joint_states message has no joint {', '.join(missing)}", column="/joint_states")
    return [by_name[URDF_JOINTS[j]] for j in JOINTS]


def read_recording(path) -> dict[str, np.ndarray]:
    """u (deg/s, sent), q (deg), v (px, exact projection, NaN out of view), touch, sound, and
    the sample rate (fps, Hz, from the log times)."""
    from pipeline.capture.reading import iter_messages

    rows: dict[str, dict[int, object]] = {t: {} for t in TOPICS}
    for topic, t, msg in iter_messages(path, topics=list(TOPICS)):  # a damaged file is a DataError
        rows[topic][t] = msg
    missing = [t for t in TOPICS if not rows[t]]
    if missing:
        raise DataError(path, f"no messages on {', '.join(missing)}; expected a babbling recording")
    times = sorted(set.intersection(*(set(rows[t]) for t in TOPICS)))
    if len(times) < 10:
        raise DataError(path, f"{len(times)} complete samples; at least 10 needed")
    topic, t = "", 0
    try:
        topic = "/joint_commands"
        u = np.array([[float(x) for x in rows[topic][t]["velocity_deg_s"]] for t in times], dtype=float)
        if u.ndim != 2 or u.shape[1] != len(JOINTS):
            raise ValueError(f"velocity_deg_s holds {u.shape[1:] or 'no'} values, expected {len(JOINTS)}")
        topic = "/joint_states"
        q = np.degrees([_arm_positions(rows[topic][t], path) for t in times])
        topic = "/ground_truth/hand"
        v = np.full((len(times), 4), np.nan)
        for i, t in enumerate(times):
            gt = rows[topic][t]
            for e, eye in enumerate(("left", "right")):
                if gt[eye]["in_view"]:
                    v[i, 2 * e:2 * e + 2] = float(gt[eye]["u"]), float(gt[eye]["v"])
        topic = "/touch"
        touch = np.array([bool(rows[topic][t]["touch"]) for t in times])
        topic = "/piano/keys"
        sound = np.array([bool(rows[topic][t]["sounding"]) for t in times])
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise DataError(path, f"topic '{topic}': a message does not hold what the capture writes "
                              f"({type(exc).__name__}: {exc})", column=topic) from None
    step = np.median(np.diff(np.asarray(times, dtype=np.float64))) if len(times) > 1 else 0.0
    fps = 1e9 / step if step > 0 else REAL_FPS  # log times in ns
    return {"u": u, "q": q, "v": v, "touch": touch, "sound": sound, "fps": float(fps)}


V_KEYS = ("autocorrelation_lag1.v", "range.v", "hold_mse_percent.v", "constant_velocity_mse_percent.v")


def read_tracked(path, samples: int) -> np.ndarray:
    """v as tracked (px, N x 4 in VISION order, NaN where lost) from a frames table, row k =
    sample k of the recording."""
    from pipeline.dataset import frames as frames_table

    df, _ = frames_table.read(path)
    if len(df) != samples or not np.array_equal(df["sample"].to_numpy(), np.arange(samples)):
        raise DataError(path, f"expected the {samples} samples of the recording, one row each, in order; "
                        f"got {len(df)} rows", column="sample")
    return df[frames_table.columns("v")].to_numpy(dtype=np.float64)


def report(series: dict, source: str, tracked=None, tracked_source: str = "", real_rows=None,
           real_source: str = "", real_missing: str = "the authors' file was not given") -> dict:
    """The statistics and verdicts. ``tracked``: v as the tracker gave it (the frames table),
    which the v statistics then use, as the authors' values are of their tracker's output; the
    exact projection's are kept beside, under ``exact_projection``. ``real_rows``: the authors'
    distinct complete samples (read_real), for the held-out checks (``held_out_checks``);
    without them those say why (``real_missing``) and give the twin's side only."""
    exact = verdicts(statistics(series["u"], series["q"], series["v"], series["touch"], series["sound"]))
    checked = exact
    doc = {"recording": source, "samples": int(len(series["u"])),
           "v": "exact projection of the hand centre, samples in view"}
    if tracked is not None:
        checked = verdicts(statistics(series["u"], series["q"], tracked, series["touch"], series["sound"]))
        doc["v"] = f"as tracked ({tracked_source}; NaN where lost), as the authors' values are of their tracker's"
        doc["exact_projection"] = {k: exact[k] for k in V_KEYS}
    v = tracked if tracked is not None else series["v"]
    fps = float(series.get("fps") or REAL_FPS)
    real = held_out_series_real(real_rows) if real_rows is not None else None
    checks = held_out(held_out_series_twin(v, series["touch"], series["sound"]), fps, real, real_source, real_missing)
    doc.update({"statistics": checked,
                "all_in_tolerance": all(e["in_tolerance"] for e in checked.values()),
                "out_of_tolerance": [k for k, e in checked.items() if not e["in_tolerance"]],
                "tuned": [k for k, e in checked.items() if e.get("tuned_by")],
                "held_out": [k for k, e in checked.items() if not e.get("tuned_by")] + list(checks),
                "held_out_checks": checks, "held_out_note": HELD_OUT_NOTE, "twin_fps": fps,
                "note": "tuned: statistics a parameter of the simulator was chosen to match (tuned_by); "
                        "being in tolerance is then by construction, not a sign that the twin is as hard "
                        "as the robot"})
    return doc


def markdown(doc: dict) -> str:
    def fmt(x):
        if isinstance(x, list):
            return "-".join(fmt(y) for y in x)
        return f"{x:.3g}" if isinstance(x, float) else str(x)

    lines = [f"| statistic | authors' | accepted | ours | in tolerance |", "|---|---|---|---|---|"]
    for key, e in doc["statistics"].items():
        ours = fmt(e["value"]) if "value" in e else ", ".join(fmt(x) for x in e["per_channel"].values())
        lines.append(f"| {key} | {fmt(e['authors'])} | {fmt(e['accepted'][0])}-{fmt(e['accepted'][1])} "
                     f"| {ours} | {'yes' if e['in_tolerance'] else 'no'} |")
    return "\n".join(lines)


def add_arguments(parser) -> None:
    parser.add_argument("--input", default="data/raw/babbling.mcap", help="babbling recording (MCAP)")
    parser.add_argument("--frames", default=None,
                        help="the recording's frames table (track): the v statistics on the tracked v; "
                             "without it, on the exact projection")
    parser.add_argument("--real", default=REAL_FILE,
                        help="the authors' training file (.mat, as the real-data study's fetch stage brings it in): "
                             "the held-out checks' real side; absent, those checks say 'not available'")
    parser.add_argument("--metrics", default="reports/metrics/babbling.json",
                        help="the statistics, the authors' values and the verdicts (JSON)")


def run(args) -> int:
    from pathlib import Path

    series = read_recording(args.input)
    tracked = read_tracked(args.frames, len(series["u"])) if args.frames else None
    real_rows, missing = None, ""
    if args.real and Path(args.real).is_file():
        real_rows = read_real(args.real)  # there but bad: a DataError naming it
    else:
        missing = (f"no file {args.real} (the real-data study's fetch stage brings it in: "
                   "dvc repro studies/icub2019/dvc.yaml)" if args.real else "--real not given")
        log.warning("held-out checks without the real side: %s", missing)
    doc = report(series, str(args.input), tracked, str(args.frames), real_rows, str(args.real), missing)
    write_json(args.metrics, doc)
    print(markdown(doc))
    print()
    print(held_out_markdown(doc))
    if not doc["all_in_tolerance"]:
        log.warning("out of tolerance: %s", ", ".join(doc["out_of_tolerance"]))
    return 0
