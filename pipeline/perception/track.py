"""`track`: babbling MCAP -> data/processed/frames.parquet (+ meta/) and tracking metrics.

Each eye is tracked in its own process (the eyes are independent). The ground truth is read
only to fill the ``v_true`` columns and to score the tracker; the tracker never sees it.
Everything is computed before anything is written, so a bad input leaves no output.
A recording of another agent (an `observe` metadata record: pipeline/capture/observe.py) is
tracked by pipeline.perception.observed into an observed table instead.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from pipeline import workers
from pipeline.dataset import frames as F
from pipeline.errors import DataError
from pipeline.io import sha256, write_json
from pipeline.perception import centre, config as C, noise, recording as R, scoring
from pipeline.perception import trackers
from pipeline.perception.hand import SHAPE_FIELDS

log = logging.getLogger(__name__)


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file with a track: section")
    parser.add_argument("--input", default="data/raw/babbling.mcap",
                        help="babbling recording, or an observation of another agent (MCAP)")
    parser.add_argument("--frames", default=None,
                        help="per-sample table written (default data/processed/frames.parquet; for an "
                             "observation, the observed table data/processed/others/<agent>.parquet)")
    parser.add_argument("--meta-dir", default="data/processed/meta",
                        help="info.json and stats.json written here (babbling only)")
    parser.add_argument("--metrics", default=None,
                        help="tracker scores written (default reports/metrics/tracking.json; for an "
                             "observation reports/metrics/tracking_<agent>.json)")
    parser.add_argument("--babbling-frames", default=None,
                        help="for an observation: the babbling's frames table, whose metadata holds the hand-centre "
                             "model applied (and whose tracked v range the observation is compared with)")


NO_SHAPE = np.full(len(SHAPE_FIELDS), np.nan)


def track_eye(path: str, eye: str, cfg: C.TrackConfig, position: int = 0, progress: bool = True) -> dict:
    """Track the hand through one eye's images: arrays keyed by log time order. ``x``, ``y``
    are the blob's centroid, ``shape`` its SHAPE_FIELDS (the hand-centre model is applied
    after, by the stage)."""
    import cv2
    from tqdm import tqdm

    cv2.setNumThreads(1)  # one process per eye already fills the cores
    tracker = trackers.make(cfg)
    out = {k: [] for k in ("time_ns", "x", "y", "lost", "edge", "pixels", "fx", "fy", "redetected", "shape")}
    for t, img in tqdm(R.iter_images(path, eye), desc=f"track {eye}", unit="frame", position=position,
                       disable=not progress, mininterval=2.0):
        o = tracker.update(img)
        for k, v in (("time_ns", t), ("x", o.x), ("y", o.y), ("lost", o.lost), ("edge", o.edge),
                     ("pixels", o.pixels), ("fx", o.feature_x), ("fy", o.feature_y), ("redetected", o.redetected),
                     ("shape", NO_SHAPE if o.shape is None else o.shape)):
            out[k].append(v)
    return {k: np.asarray(v) for k, v in out.items()}


def track_eyes(path, cfg: C.TrackConfig, progress: bool = True) -> dict:
    path = str(path)
    if cfg.workers == 1:
        return {eye: track_eye(path, eye, cfg, i, progress) for i, eye in enumerate(R.EYES)}
    tasks = [(path, eye, cfg, i, progress) for i, eye in enumerate(R.EYES)]
    results = workers.run(track_eye, tasks, cfg.workers, labels=[f"the {eye} eye" for eye in R.EYES])
    return dict(zip(R.EYES, results))


def _align(path, eye: str, tracked: dict, times: np.ndarray) -> dict:
    """The eye's results at the signal samples' times; a sample without an image is lost."""
    idx = {int(t): i for i, t in enumerate(tracked["time_ns"])}
    missing = [t for t in times if int(t) not in idx]
    if len(missing) == len(times):
        raise DataError(path, f"topic '{R.image_topic(eye)}' has no image at any sample time", column=R.image_topic(eye))
    n = len(times)
    out = {"x": np.full(n, np.nan), "y": np.full(n, np.nan), "fx": np.full(n, np.nan), "fy": np.full(n, np.nan),
           "lost": np.ones(n, bool), "edge": np.zeros(n, bool), "pixels": np.zeros(n, np.int64),
           "redetected": np.zeros(n, bool), "shape": np.full((n, len(SHAPE_FIELDS)), np.nan)}
    for j, t in enumerate(times):
        i = idx.get(int(t))
        if i is None:
            continue
        for k in out:
            out[k][j] = tracked[k][i]
    out["missing_images"] = len(missing)
    return out


def held_out(n: int, blocks: int, share: float) -> np.ndarray:
    """Boolean mask over n samples in time order: the last ``share`` of each of ``blocks``
    equal blocks (the hand-centre model's held-out part; the rest calibrates it)."""
    i = np.arange(n)
    block = np.minimum(i * blocks // max(n, 1), blocks - 1)
    starts = np.array([np.argmax(block == b) if (block == b).any() else n for b in range(blocks)])
    sizes = np.bincount(block, minlength=blocks)
    pos = i - starts[block]
    return pos >= np.ceil((1 - share) * sizes[block]).astype(int)


def fit_centre(eyes: dict, truth: dict, cfg: C.TrackConfig, holdout: np.ndarray):
    """Per eye, the hand-centre model fitted on the calibration frames (not held out, hand in
    view, tracked, its centre's projection known); (EyeModels or None, report dict)."""
    models, report = {}, {"calibration": "babbling frames outside the held-out part, hand in view and tracked",
                          "label": "the projection of the hand's centroid (the robot's forward kinematics through "
                                   "its calibrated eyes: /ground_truth/hand u, v)",
                          "blocks": cfg.centre_blocks, "held_out_share": cfg.centre_holdout,
                          "degree": cfg.centre_degree, "ridge": cfg.centre_ridge}
    for e in R.EYES:
        t = truth[e]
        sel = (~holdout & t["in_view"] & ~eyes[e]["lost"] & np.isfinite(t["u"]) & np.isfinite(eyes[e]["x"])
               & np.isfinite(eyes[e]["shape"]).all(1))
        report[e] = {"calibration_frames": int(sel.sum())}
        if sel.sum() < cfg.centre_min_frames:
            report[e]["fitted"] = False
            continue
        m = centre.fit(eyes[e]["x"][sel], eyes[e]["y"][sel], eyes[e]["shape"][sel], t["u"][sel], t["v"][sel],
                       degree=cfg.centre_degree, ridge=cfg.centre_ridge)
        models[e] = m
        report[e].update({"fitted": True, "fit_residual_median_px": round(m.fitted_on["median_px"], 3),
                          "fit_residual_p95_px": round(m.fitted_on["p95_px"], 3)})
    if len(models) < len(R.EYES):
        report["fitted"] = False
        report["why_not"] = (f"fewer than track.centre_min_frames = {cfg.centre_min_frames} calibration frames "
                             "in an eye: v is the blob centroid")
        return None, report
    report["fitted"] = True
    return centre.EyeModels(models), report


def apply_centre(eyes: dict, models) -> None:
    """``x``, ``y`` become the estimated hand centre; the blob centroid stays as ``bx``, ``by``."""
    for e in R.EYES:
        ey = eyes[e]
        ey["bx"], ey["by"] = ey["x"].copy(), ey["y"].copy()
        if models is not None:
            ey["x"], ey["y"] = models[e].apply(ey["bx"], ey["by"], ey["shape"])


def build_frames(sig: R.Signals, eyes: dict, cfg: C.TrackConfig, fps: float):
    """The frames DataFrame from the signals and both eyes' tracks."""
    n = len(sig.time_ns)
    use_features = cfg.point == "features"
    v = np.stack([eyes[e]["fx" if use_features else "x"] if ax == 0 else eyes[e]["fy" if use_features else "y"]
                  for e in R.EYES for ax in (0, 1)], axis=1)
    lost = np.stack([eyes[e]["lost"] | (use_features & ~np.isfinite(eyes[e]["fx"])) for e in R.EYES], axis=1)
    v[np.repeat(lost, 2, axis=1)] = np.nan  # never a stale or zero position
    values = {
        "sample": np.rint(sig.time_ns * fps / 1e9).astype(np.int64),
        "time": sig.time_ns / 1e9,
        "cycle": sig.cycle, "phase": sig.phase,
        "q": sig.q_deg, "v": v,
        "v_true": np.stack([sig.truth[e][k] for e in R.EYES for k in ("u", "v")], axis=1),
        "v_features": np.stack([eyes[e][k] for e in R.EYES for k in ("fx", "fy")], axis=1),
        "lost": lost, "edge": np.stack([eyes[e]["edge"] for e in R.EYES], axis=1),
        "in_view": np.stack([sig.truth[e]["in_view"] for e in R.EYES], axis=1),
        "hand_pixels": np.stack([eyes[e]["pixels"] for e in R.EYES], axis=1),
        "p": (sig.touch_mean > cfg.touch_threshold).astype(np.int64),
        "touch_mean": sig.touch_mean,
        "s": sig.note, "u": sig.u_deg_s,
    }
    assert all(len(np.asarray(a)) == n for a in values.values())
    return F.to_frame(values)


def run(args) -> int:
    cfg = C.load(args.params)
    trackers.check(cfg, args.params)
    log.info("track params: %s", cfg)
    path = Path(args.input)
    if R.observe_info(R.check(path, topics=[])["metadata"]) is not None:  # another agent, observed
        from pipeline.perception import observed

        return observed.run(args, cfg, path, R.check(path, topics=R.OBSERVED_TOPICS), track_eyes, _align)
    args.frames = args.frames or "data/processed/frames.parquet"
    args.metrics = args.metrics or "reports/metrics/tracking.json"
    checked = R.check(path)
    babble = R.babble_info(checked["metadata"])
    fps = float(babble["sample_rate"] or 4.0)
    t0 = time.perf_counter()
    sig = R.read_signals(path)
    if len(sig.time_ns) == 0:
        raise DataError(path, "no sample holds every signal (joint states, commands, touch, keys, ground truth)")
    if (sig.note >= 0).any() and babble["notes"] and not set(sig.note[sig.note >= 0]) <= set(babble["notes"]):
        raise DataError(path, "a sounding note is not one of the keyboard's notes", column="/piano/keys")
    tracked = track_eyes(path, cfg)
    eyes = {e: _align(path, e, tracked[e], sig.time_ns) for e in R.EYES}
    holdout = held_out(len(sig.time_ns), cfg.centre_blocks, cfg.centre_holdout)
    models, centre_report = fit_centre(eyes, sig.truth, cfg, holdout)  # fitted and scored whatever the point
    estimate = None
    if models is not None and cfg.point != "centre":  # scored beside, not applied: v is track.point's
        estimate = {e: models[e].apply(eyes[e]["x"], eyes[e]["y"], eyes[e]["shape"]) for e in R.EYES}
        models = None
    apply_centre(eyes, models)
    noise.add_to_eyes(eyes, cfg.noise_px, cfg.noise_seed, "babbling")
    seconds = time.perf_counter() - t0
    df = build_frames(sig, eyes, cfg, fps)

    scored_on = ("the held-out part of the babbling (the last "
                 f"{cfg.centre_holdout:g} of each of {cfg.centre_blocks} blocks of time), not fitted"
                 if models is not None else "every frame")
    scored = holdout if models is not None else np.ones(len(df), bool)
    metrics = scoring.score({e: (eyes[e]["x"] if cfg.point != "features" else eyes[e]["fx"],
                                 eyes[e]["y"] if cfg.point != "features" else eyes[e]["fy"],
                                 df[f"lost.{R.SIDE[e]}"].to_numpy(), eyes[e]["edge"],
                                 eyes[e]["fx"], eyes[e]["fy"], sig.truth[e], eyes[e]["bx"], eyes[e]["by"], scored)
                             for e in R.EYES}, scored_on)
    centre_report["held_out_samples"] = int(holdout.sum())
    centre_report["applied"] = models is not None
    if estimate is not None:  # the hand-centre estimate (track.point: centre) on the held-out part, not v
        est = scoring.score({e: (estimate[e][0], estimate[e][1], df[f"lost.{R.SIDE[e]}"].to_numpy(), eyes[e]["edge"],
                                 eyes[e]["fx"], eyes[e]["fy"], sig.truth[e], None, None, holdout) for e in R.EYES})
        centre_report["estimate_held_out"] = {
            "label": "the hand-centre estimate (track.point: centre), not applied, against the mesh centroid on the "
                     "held-out part", **{k: est["overall"]["mesh_centroid"][k] for k in ("median_px", "p95_px", "frames")},
            "edge": {k: est["overall"]["mesh_centroid"]["edge"][k] for k in ("median_px", "p95_px", "frames")}}
    metrics["centre_model"] = centre_report
    metrics["point"] = cfg.point
    metrics["frames"] = len(df)
    metrics["redetections"] = {e: int(eyes[e]["redetected"].sum()) for e in R.EYES}
    metrics["seconds"] = round(seconds, 2)
    metrics["frames_per_second"] = round(2 * len(df) / seconds, 1)

    meta = F.info(len(df), fps,
                  source={"path": str(path), "sha256": sha256(path), "seed": babble["seed"]},
                  keyboard_notes=babble["notes"],
                  highest_note=max(babble["notes"]) if babble["notes"] else None,
                  touch_threshold=cfg.touch_threshold, tracked_point=cfg.point,
                  tracker_noise={"px": cfg.noise_px, "seed": cfg.noise_seed},
                  hand_centre_model=None if models is None else models.to_dict(),
                  samples_dropped=sig.dropped,
                  missing_images={e: eyes[e]["missing_images"] for e in R.EYES},
                  several_notes_sounding=int((sig.notes_sounding > 1).sum()))
    F.write(args.frames, args.meta_dir, df, meta)
    write_json(args.metrics, metrics)
    o = metrics["overall"]
    log.info("tracked %d samples x 2 eyes in %.1f s (%.0f frames/s)", len(df), seconds, metrics["frames_per_second"])
    for e in (*R.EYES, "overall"):
        m = metrics[e]
        vis, mesh, blob = m["visible"], m["mesh_centroid"], m["blob_centroid"]
        log.info("%-7s lost in view %.2f%% (%d of %d); vs mesh centroid (headline, %s): median %s px, p95 %s px; "
                 "vs visible centroid: median %s, p95 %s; blob centroid vs mesh centroid: median %s, p95 %s", e,
                 100 * m["lost_in_view"], m["frames_lost_in_view"], m["frames_in_view"], scored_on,
                 _px(mesh["median_px"]), _px(mesh["p95_px"]), _px(vis["median_px"]), _px(vis["p95_px"]),
                 _px(blob["median_px"]), _px(blob["p95_px"]))
    if not metrics["meets_targets"]:
        log.warning("tracking misses its targets against the mesh centroid (median <= %.1f px, p95 <= %.1f px, "
                    "< %.0f%% lost): median %s, p95 %s, lost %.2f%% (see docs/perception.md)",
                    scoring.TARGETS["median_px"], scoring.TARGETS["p95_px"], 100 * scoring.TARGETS["lost_in_view"],
                    _px(o["mesh_centroid"]["median_px"]), _px(o["mesh_centroid"]["p95_px"]), 100 * o["lost_in_view"])
    return 0


def _px(x) -> str:
    return "-" if x is None else f"{x:.2f}"
