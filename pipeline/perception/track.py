"""`track`: babbling MCAP -> data/processed/frames.parquet (+ meta/) and tracking metrics.

Both eyes are tracked by ``pipeline.perception.stereo``. The ground truth is read only to fill
the ``v_true`` columns, to fit the hand-centre model on the calibration part and to score the
tracker; the tracker never sees it.
Everything is computed before anything is written, so a bad input leaves no output.
A recording of another agent (an `observe` metadata record: pipeline/capture/observe.py) is
tracked by pipeline.perception.observed into an observed table instead.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from pipeline.dataset import frames as frames_table
from pipeline.errors import ParamError
from pipeline.io import sha256, write_json
from pipeline.perception import centre, config as C, recording as R, scoring, stereo, trackers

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


def held_out(n: int, blocks: int, share: float) -> np.ndarray:
    """Boolean mask over n samples in time order: the last ``share`` of each of ``blocks``
    equal blocks (the hand-centre model's held-out part; the rest calibrates it)."""
    i = np.arange(n)
    block = np.minimum(i * blocks // max(n, 1), blocks - 1)
    starts = np.array([np.argmax(block == b) if (block == b).any() else n for b in range(blocks)])
    sizes = np.bincount(block, minlength=blocks)
    pos = i - starts[block]
    return pos >= np.ceil((1 - share) * sizes[block]).astype(int)


def fit_centre(eyes: dict, truth: dict, cfg: C.TrackConfig, holdout: np.ndarray, source: str = "params.yaml"):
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
        try:
            m = centre.fit(eyes[e]["x"][sel], eyes[e]["y"][sel], eyes[e]["shape"][sel], t["u"][sel], t["v"][sel],
                           degree=cfg.centre_degree, ridge=cfg.centre_ridge)
        except ValueError as exc:  # collinear features (a border never touched) and no ridge
            raise ParamError(f"{C.SECTION}.centre_ridge", f"the {e} eye's hand-centre fit has no unique solution "
                             f"with ridge {cfg.centre_ridge:g} ({exc}); expected a ridge > 0", source) from None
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


def build_frames(sig: R.Signals, eyes: dict, cfg: C.TrackConfig, fps: float):
    """The frames DataFrame from the signals and both eyes' tracks."""
    n = len(sig.time_ns)
    v, lost = stereo.v_and_lost(eyes, cfg)
    values = {
        "sample": np.rint(sig.time_ns * fps / 1e9).astype(np.int64),
        "time": sig.time_ns / 1e9,
        "cycle": sig.cycle, "phase": sig.phase,
        "q": sig.q_deg, "v": v,
        "v_true": np.stack([sig.truth[e][k] for e in R.EYES for k in ("u", "v")], axis=1),
        "v_features": np.stack([eyes[e][k] for e in R.EYES for k in ("fx", "fy")], axis=1),
        "lost": lost, "edge": stereo.eye_columns(eyes, "edge"),
        "in_view": np.stack([sig.truth[e]["in_view"] for e in R.EYES], axis=1),
        "hand_pixels": stereo.eye_columns(eyes, "pixels"),
        "p": (sig.touch_mean > cfg.touch_threshold).astype(np.int64),
        "touch_mean": sig.touch_mean,
        "s": sig.note, "u": sig.u_deg_s,
    }
    assert all(len(np.asarray(a)) == n for a in values.values())
    return frames_table.to_frame(values)


def run(args) -> int:
    cfg = C.load(args.params)
    trackers.check(cfg, args.params)
    log.info("track params: %s", cfg)
    path = Path(args.input)
    if R.observe_info(R.check(path, topics=[])["metadata"]) is not None:  # another agent, observed
        from pipeline.perception import observed

        return observed.run(args, cfg, path, R.check(path, topics=R.OBSERVED_TOPICS))
    args.frames = args.frames or "data/processed/frames.parquet"
    args.metrics = args.metrics or "reports/metrics/tracking.json"
    babble, sig = load(path)
    t0 = time.perf_counter()
    eyes, holdout, models, centre_report, estimate = track(path, sig, cfg, args.params)
    seconds = time.perf_counter() - t0
    df = build_frames(sig, eyes, cfg, float(babble["sample_rate"] or 4.0))
    metrics = score(df, eyes, sig, cfg, holdout, models, centre_report, estimate, seconds)
    frames_table.write(args.frames, args.meta_dir, df, frames_meta(path, babble, sig, eyes, cfg, models, len(df)))
    write_json(args.metrics, metrics)
    log_scores(metrics)
    return 0


def load(path: Path) -> tuple[dict, R.Signals]:
    """The babbling's metadata and signals, checked."""
    babble = R.babble_info(R.check(path)["metadata"])
    sig = R.read_signals(path)
    stereo.check_signals(path, sig, babble["notes"],
                         "no sample holds every signal (joint states, commands, touch, keys, ground truth)")
    return babble, sig


def track(path: Path, sig: R.Signals, cfg: C.TrackConfig, source: str = "params.yaml"):
    """Both eyes tracked, the hand-centre model fitted on the calibration part (and applied when
    track.point is centre; else its estimate is kept to score beside), the noise added:
    (eyes, the held-out mask, models or None, the model's report, the unapplied estimate or None)."""
    eyes = stereo.tracked(path, sig.time_ns, cfg)
    holdout = held_out(len(sig.time_ns), cfg.centre_blocks, cfg.centre_holdout)
    models, centre_report = fit_centre(eyes, sig.truth, cfg, holdout, source)  # fitted and scored whatever the point
    estimate = None
    if models is not None and cfg.point != "centre":  # scored beside, not applied: v is track.point's
        estimate = {e: models[e].apply(eyes[e]["x"], eyes[e]["y"], eyes[e]["shape"]) for e in R.EYES}
        models = None
    stereo.finish(eyes, models, cfg, "babbling")
    return eyes, holdout, models, centre_report, estimate


def score(df, eyes: dict, sig: R.Signals, cfg: C.TrackConfig, holdout: np.ndarray, models, centre_report: dict,
          estimate, seconds: float) -> dict:
    """The tracking metrics: against the mesh centroid on the held-out part when the model is
    applied (else on every frame), the model's report, counts and speed."""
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
    return metrics


def frames_meta(path: Path, babble: dict, sig: R.Signals, eyes: dict, cfg: C.TrackConfig, models, n: int) -> dict:
    return frames_table.info(n, float(babble["sample_rate"] or 4.0),
                  source={"path": str(path), "sha256": sha256(path), "seed": babble["seed"]},
                  keyboard_notes=babble["notes"],
                  highest_note=max(babble["notes"]) if babble["notes"] else None,
                  touch_threshold=cfg.touch_threshold, tracked_point=cfg.point,
                  tracker_noise={"px": cfg.noise_px, "seed": cfg.noise_seed},
                  hand_centre_model=None if models is None else models.to_dict(),
                  samples_dropped=sig.dropped,
                  missing_images={e: eyes[e]["missing_images"] for e in R.EYES},
                  several_notes_sounding=int((sig.notes_sounding > 1).sum()))


def log_scores(metrics: dict) -> None:
    o, scored_on = metrics["overall"], metrics["headline"]["scored_on"]
    log.info("tracked %d samples x 2 eyes in %.1f s (%.0f frames/s)", metrics["frames"], metrics["seconds"],
             metrics["frames_per_second"])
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


def _px(x) -> str:
    return "-" if x is None else f"{x:.2f}"
