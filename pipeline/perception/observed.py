"""Tracking another agent's hand in an observation (pipeline/capture/observe.py).

`python -m pipeline track --input data/raw/others/piano_human.mcap --frames
data/processed/others/piano_human.parquet --metrics reports/metrics/tracking_piano_human.json`:
the track stage sees the recording's `observe` metadata and comes here. The same tracker
(the same tracker and `track:` params, pipeline/perception/stereo.py) follows the other agent's grey-gloved hand through
the robot's two eyes; the ground truth fills ``v_true`` and scores it, as for the babbling.

The observed table: one row per sample, the frames schema's columns for the features in
OBSERVED_FEATURES (names from pipeline.dataset.frames), metadata (key ``pipeline``) with
``kind: observed``, the agent, fps, the demonstrator's note-ons, the source.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.dataset import frames as frames_table, tables
from pipeline.errors import DataError
from pipeline.io import sha256, write_json
from pipeline.perception import recording as R, scoring, stereo

log = logging.getLogger(__name__)

KIND = "observed"
OBSERVED_FEATURES = ("sample", "time", "v", "v_true", "v_features", "lost", "edge", "in_view", "hand_pixels", "s")
COLUMNS = [c for f in OBSERVED_FEATURES for c in frames_table.columns(f)]
DESCRIPTIONS = {"v_true": "the other agent's hand centre projected (ground truth; scoring only)",
                "in_view": "ground truth: the other agent's hand centre projects inside the image",
                "s": "MIDI note the demonstrator sounds (the latest struck), -1 when silent"}


def default_paths(agent: str) -> dict:
    return {"frames": f"data/processed/others/{agent}.parquet",
            "metrics": f"reports/metrics/tracking_{agent}.json"}


def to_frame(values: dict) -> pd.DataFrame:
    """feature -> N x k (or N) array -> the observed table, in the frames schema's dtypes."""
    data = {}
    for name in OBSERVED_FEATURES:
        dt, names, _, _ = frames_table.FEATURES[name]
        a = np.asarray(values[name])
        a = a.reshape(len(a), -1)
        if a.shape[1] != max(len(names), 1):
            raise ValueError(f"feature {name}: {a.shape[1]} columns, expected {max(len(names), 1)}")
        for col, v in zip(frames_table.columns(name), a.T):
            data[col] = v.astype(dt)
    return pd.DataFrame(data)


def features_info() -> dict:
    return {name: {"dtype": dt, "shape": [max(len(names), 1)], "names": list(names) or None, "unit": unit,
                   "columns": frames_table.columns(name), "description": DESCRIPTIONS.get(name, desc)}
            for name, (dt, names, unit, desc) in frames_table.FEATURES.items() if name in OBSERVED_FEATURES}


def read_observed(path) -> tuple[pd.DataFrame, dict]:
    """(observed table, metadata); not an observed table, a missing column or a non-finite
    sample/time is a DataError naming it."""
    df, meta = tables.read_table(path, COLUMNS, KIND)
    if meta.get("kind") != KIND:
        raise DataError(path, f"not an observed table: its metadata says kind {meta.get('kind')!r}, expected {KIND!r}")
    for key in ("agent", "fps", "notes"):
        if key not in meta:
            raise DataError(path, f"observed table metadata lacks '{key}'")
    for col in ("sample", "time"):
        a = df[col].to_numpy(dtype=np.float64)
        if not np.isfinite(a).all():
            raise DataError(path, "value is not finite", row=int(np.argmin(np.isfinite(a))), column=col)
    for side in frames_table.EYE_SIDES:
        lost = df[f"lost.{side}"].to_numpy(bool)
        for col in (f"v.x_{side}", f"v.y_{side}"):
            found = np.isfinite(df[col].to_numpy(dtype=np.float64))
            bad = np.flatnonzero(found == lost)
            if len(bad):
                raise DataError(path, f"'{col}' must be NaN exactly where lost.{side}", row=int(bad[0]), column=col)
    return df, meta


def _played_as_asked(asked: list[int], played: list[int]) -> int:
    """Notes of the melody played in order (longest common subsequence)."""
    m, n = len(asked), len(played)
    best = np.zeros((m + 1, n + 1), dtype=int)
    for i in range(m):
        for j in range(n):
            best[i + 1, j + 1] = best[i, j] + 1 if asked[i] == played[j] else max(best[i, j + 1], best[i + 1, j])
    return int(best[m, n])


def babbling_reference(path, cfg) -> tuple[object, dict, dict | None]:
    """From the babbling's frames table: (hand-centre model or None, how it was chosen, the
    babbled tracked v range per channel {column: [min, max]} or None)."""
    if path is None:
        return None, {"applied": False, "why_not": "no --babbling-frames given: v is the blob centroid"}, None
    df, meta = frames_table.read(path)
    ranges = {c: [float(np.nanmin(df[c])), float(np.nanmax(df[c]))] for c in frames_table.columns("v")}
    if cfg.point != "centre":
        return None, {"applied": False, "why_not": f"track.point is {cfg.point}"}, ranges
    raw = meta.get("hand_centre_model")
    if raw is None:
        return None, {"applied": False, "source": str(path),
                      "why_not": "the babbling's frames table holds no hand-centre model: v is the blob centroid"}, ranges
    from pipeline.perception import centre

    try:
        models = centre.EyeModels.from_dict(raw)
    except (ValueError, KeyError, TypeError) as exc:
        raise DataError(path, f"metadata 'hand_centre_model' is not a hand-centre model per eye ({exc})",
                        column="hand_centre_model") from None
    report = {"source": str(path), "fitted_on": "the robot's babbling (its frames table); nothing of this "
                                                "recording fitted"}
    if not cfg.centre_on_others:
        return models, {**report, "applied": False,
                        "why_not": "track.centre_on_others is false: the model is the robot's own hand's, this is "
                                   "another hand (v is its blob centroid; the model's error on it: robot_model_here)"}, ranges
    return models, {**report, "applied": True}, ranges


def outside_range(v: np.ndarray, ranges: dict | None) -> dict | None:
    """Share of the tracked samples (both eyes) outside the babbled tracked v range on any channel."""
    if ranges is None:
        return None
    lo = np.array([ranges[c][0] for c in frames_table.columns("v")])
    hi = np.array([ranges[c][1] for c in frames_table.columns("v")])
    ok = np.isfinite(v).all(1)
    out = ((v[ok] < lo) | (v[ok] > hi)).any(1)
    per = {c: float(((v[ok][:, i] < lo[i]) | (v[ok][:, i] > hi[i])).mean()) if ok.any() else None
           for i, c in enumerate(frames_table.columns("v"))}
    return {"share_outside": float(out.mean()) if ok.any() else None, "samples": int(ok.sum()),
            "samples_outside": int(out.sum()), "per_channel": per,
            "babbled_range_px": {c: [round(a, 2), round(b, 2)] for c, (a, b) in ranges.items()},
            "definition": "samples tracked in both eyes with some v channel outside the babbling's tracked v "
                          "[min, max] (data/processed/frames.parquet)"}


def run(args, cfg, path: Path, checked: dict) -> int:
    """The track stage for an observation (called by pipeline.perception.track.run)."""
    info = R.observe_info(checked["metadata"])
    agent = info["agent"] or path.stem
    if info["sample_rate"] is None:
        raise DataError(path, "the `observe` metadata has no scene sample_rate", column="observe")
    fps = float(info["sample_rate"])
    t0 = time.perf_counter()
    sig = R.read_observed_signals(path)
    stereo.check_signals(path, sig, info["notes"], "no sample holds both /ground_truth/hand and /piano/keys")
    models, centre_report, ranges = babbling_reference(getattr(args, "babbling_frames", None), cfg)
    if not centre_report["applied"]:
        log.warning("hand-centre model not applied: %s", centre_report["why_not"])
    eyes = stereo.tracked(path, sig.time_ns, cfg)
    stereo.finish(eyes, models if centre_report.get("applied") else None, cfg, agent)
    seconds = time.perf_counter() - t0
    v, lost = stereo.v_and_lost(eyes, cfg)
    df = observed_frame(sig, eyes, v, lost, fps)
    metrics = score(sig, eyes, v, lost, models, centre_report, ranges)
    metrics.update(counts(info, sig, eyes, agent, cfg, len(df), seconds))
    frames_path = args.frames or default_paths(agent)["frames"]
    tables.write_table(frames_path, df, observed_meta(info, sig, eyes, agent, cfg, path, fps, len(df)))
    write_json(args.metrics or default_paths(agent)["metrics"], metrics)
    log_scores(metrics, agent, frames_path)
    return 0


def observed_frame(sig, eyes: dict, v: np.ndarray, lost: np.ndarray, fps: float) -> pd.DataFrame:
    return to_frame({
        "sample": np.rint(sig.time_ns * fps / 1e9).astype(np.int64), "time": sig.time_ns / 1e9, "v": v,
        "v_true": np.stack([sig.truth[e][k] for e in R.EYES for k in ("u", "v")], axis=1),
        "v_features": np.stack([eyes[e][k] for e in R.EYES for k in ("fx", "fy")], axis=1),
        "lost": lost, "edge": stereo.eye_columns(eyes, "edge"),
        "in_view": np.stack([sig.truth[e]["in_view"] for e in R.EYES], axis=1),
        "hand_pixels": stereo.eye_columns(eyes, "pixels"),
        "s": sig.note,
    })


def score(sig, eyes: dict, v: np.ndarray, lost: np.ndarray, models, centre_report: dict, ranges) -> dict:
    """Against this hand's centre on every frame; what the robot's hand-centre model would make of
    this hand when it is not applied; the share outside the babbled range."""
    metrics = scoring.score({e: (v[:, 2 * i], v[:, 2 * i + 1], lost[:, i], eyes[e]["edge"], eyes[e]["fx"],
                                 eyes[e]["fy"], sig.truth[e], eyes[e]["bx"], eyes[e]["by"])
                             for i, e in enumerate(R.EYES)}, "every frame (nothing of this recording is fitted)")
    if models is not None and not centre_report["applied"]:  # what the robot's model would make of this hand
        est = {e: models[e].apply(eyes[e]["bx"], eyes[e]["by"], eyes[e]["shape"]) for e in R.EYES}
        here = scoring.score({e: (est[e][0], est[e][1], lost[:, i], eyes[e]["edge"], eyes[e]["fx"], eyes[e]["fy"],
                                  sig.truth[e]) for i, e in enumerate(R.EYES)})
        centre_report["robot_model_here"] = {
            "label": "the robot's hand-centre model applied to this agent's blob, against this hand's centre",
            **{k: here["overall"]["mesh_centroid"][k] for k in ("median_px", "p95_px", "frames")}}
    metrics["centre_model"] = centre_report
    metrics["babbled_range"] = outside_range(v, ranges)
    return metrics


def counts(info: dict, sig, eyes: dict, agent: str, cfg, frames: int, seconds: float) -> dict:
    asked = [int(a["note"]) for a in info["notes_asked"]]
    played = [n for _, n, _ in sig.note_ons]
    return {"agent": agent, "point": cfg.point, "frames": frames,
            "redetections": {e: int(eyes[e]["redetected"].sum()) for e in R.EYES},
            "seconds": round(seconds, 2), "frames_per_second": round(2 * frames / seconds, 1),
            "notes": {"asked": len(asked), "played": len(played),
                      "played_as_asked": _played_as_asked(asked, played)}}


def observed_meta(info: dict, sig, eyes: dict, agent: str, cfg, path: Path, fps: float, frames: int) -> dict:
    return {"kind": KIND, "agent": agent, "fps": fps, "total_frames": frames,
            "notes": [{"time": round(t / 1e9, 6), "note": n, "velocity": vel} for t, n, vel in sig.note_ons],
            "notes_asked": info["notes_asked"], "source": str(path), "source_sha256": sha256(path),
            "seed": info["seed"], "keyboard_notes": info["notes"], "tracked_point": cfg.point,
            "tracker_noise": {"px": cfg.noise_px, "seed": cfg.noise_seed},
            "samples_dropped": sig.dropped, "missing_images": {e: eyes[e]["missing_images"] for e in R.EYES},
            "codebase": "pipeline.perception.observed", "features": features_info()}


def log_scores(metrics: dict, agent: str, frames_path) -> None:
    log.info("%s: tracked %d samples x 2 eyes in %.1f s -> %s", agent, metrics["frames"], metrics["seconds"],
             frames_path)
    for e in (*R.EYES, "overall"):
        m = metrics[e]
        vis, mesh = m["visible"], m["mesh_centroid"]
        log.info("%-7s in view %d, lost in view %s; vs hand centre (headline): median %s px, p95 %s px; vs visible "
                 "centroid: median %s px, p95 %s", e, m["frames_in_view"], _pct(m["lost_in_view"]),
                 _px(mesh["median_px"]), _px(mesh["p95_px"]), _px(vis["median_px"]), _px(vis["p95_px"]))
    if metrics["babbled_range"] is not None:
        log.info("samples outside the babbled tracked v range: %s", _pct(metrics["babbled_range"]["share_outside"]))
    if metrics["notes"]["asked"]:
        log.info("notes asked %d, played %d, played as asked %d", metrics["notes"]["asked"],
                 metrics["notes"]["played"], metrics["notes"]["played_as_asked"])


def _px(x) -> str:
    return "-" if x is None else f"{x:.2f}"


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.2f}%"
