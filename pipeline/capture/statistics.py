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
"""

from __future__ import annotations

import logging
import math

import numpy as np

from pipeline import paper
from pipeline.errors import DataError
from pipeline.io import write_json
from pipeline.layout import JOINTS, URDF_JOINTS, VISION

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
    """u (deg/s, sent), q (deg), v (px, exact projection, NaN out of view), touch, sound."""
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
    return {"u": u, "q": q, "v": v, "touch": touch, "sound": sound}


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


def report(series: dict, source: str, tracked=None, tracked_source: str = "") -> dict:
    """The statistics and verdicts. ``tracked``: v as the tracker gave it (the frames table),
    which the v statistics then use, as the authors' values are of their tracker's output; the
    exact projection's are kept beside, under ``exact_projection``."""
    exact = verdicts(statistics(series["u"], series["q"], series["v"], series["touch"], series["sound"]))
    checked = exact
    doc = {"recording": source, "samples": int(len(series["u"])),
           "v": "exact projection of the hand centre, samples in view"}
    if tracked is not None:
        checked = verdicts(statistics(series["u"], series["q"], tracked, series["touch"], series["sound"]))
        doc["v"] = f"as tracked ({tracked_source}; NaN where lost), as the authors' values are of their tracker's"
        doc["exact_projection"] = {k: exact[k] for k in V_KEYS}
    doc.update({"statistics": checked,
                "all_in_tolerance": all(e["in_tolerance"] for e in checked.values()),
                "out_of_tolerance": [k for k, e in checked.items() if not e["in_tolerance"]],
                "tuned": [k for k, e in checked.items() if e.get("tuned_by")],
                "held_out": [k for k, e in checked.items() if not e.get("tuned_by")],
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
    parser.add_argument("--metrics", default="reports/metrics/babbling.json",
                        help="the statistics, the authors' values and the verdicts (JSON)")


def run(args) -> int:
    series = read_recording(args.input)
    tracked = read_tracked(args.frames, len(series["u"])) if args.frames else None
    doc = report(series, str(args.input), tracked, str(args.frames))
    write_json(args.metrics, doc)
    print(markdown(doc))
    if not doc["all_in_tolerance"]:
        log.warning("out of tolerance: %s", ", ".join(doc["out_of_tolerance"]))
    return 0
