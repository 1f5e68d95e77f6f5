"""Both eyes of one recording tracked: what the babbling's stage (``track``) and the others'
(``observed``) share.

Each eye is tracked in its own process (the eyes are independent), its results aligned to the
samples' times, the hand-centre model applied (or not) and the tracker's noise added; then
the tracked v and its lost mask are the four-column layout of ``v``.
"""

from __future__ import annotations

import numpy as np

from pipeline import workers
from pipeline.errors import DataError
from pipeline.perception import config as C, noise, recording as R, trackers
from pipeline.perception.hand import SHAPE_FIELDS

NO_SHAPE = np.full(len(SHAPE_FIELDS), np.nan)
FIELDS = ("time_ns", "x", "y", "lost", "edge", "pixels", "fx", "fy", "redetected", "shape")


def track_eye(path: str, eye: str, cfg: C.TrackConfig, position: int = 0, progress: bool = True) -> dict:
    """Track the hand through one eye's images: arrays keyed by log time order. ``x``, ``y``
    are the blob's centroid, ``shape`` its SHAPE_FIELDS (the hand-centre model is applied
    after, by ``apply_centre``)."""
    import cv2
    from tqdm import tqdm

    cv2.setNumThreads(1)  # one process per eye already fills the cores
    tracker = trackers.make(cfg)
    out = {k: [] for k in FIELDS}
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


def align(path, eye: str, tracked: dict, times: np.ndarray) -> dict:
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


def tracked(path, times: np.ndarray, cfg: C.TrackConfig) -> dict:
    """Both eyes tracked through the recording and aligned to the samples' ``times``."""
    raw = track_eyes(path, cfg)
    return {e: align(path, e, raw[e], times) for e in R.EYES}


def apply_centre(eyes: dict, models) -> None:
    """``x``, ``y`` become the estimated hand centre; the blob centroid stays as ``bx``, ``by``."""
    for e in R.EYES:
        ey = eyes[e]
        ey["bx"], ey["by"] = ey["x"].copy(), ey["y"].copy()
        if models is not None:
            ey["x"], ey["y"] = models[e].apply(ey["bx"], ey["by"], ey["shape"])


def finish(eyes: dict, models, cfg: C.TrackConfig, recording: str) -> None:
    """The hand-centre model (or None) applied, then the tracker's noise added (stream
    ``recording``/eye), in place."""
    apply_centre(eyes, models)
    noise.add_to_eyes(eyes, cfg.noise_px, cfg.noise_seed, recording)


def v_and_lost(eyes: dict, cfg: C.TrackConfig) -> tuple[np.ndarray, np.ndarray]:
    """The tracked v (x_L, y_L, x_R, y_R; track.point's point, NaN where lost: never a stale
    or zero position) and the per-eye lost mask."""
    use_features = cfg.point == "features"
    v = np.stack([eyes[e]["fx" if use_features else "x"] if ax == 0 else eyes[e]["fy" if use_features else "y"]
                  for e in R.EYES for ax in (0, 1)], axis=1)
    lost = np.stack([eyes[e]["lost"] | (use_features & ~np.isfinite(eyes[e]["fx"])) for e in R.EYES], axis=1)
    v[np.repeat(lost, 2, axis=1)] = np.nan
    return v, lost


def check_signals(path, sig, notes, empty: str) -> None:
    """A DataError when no sample was read (``empty`` says which signals) or a sounding note is
    not one of the keyboard's ``notes``."""
    if len(sig.time_ns) == 0:
        raise DataError(path, empty)
    if (sig.note >= 0).any() and notes and not set(sig.note[sig.note >= 0]) <= set(notes):
        raise DataError(path, "a sounding note is not one of the keyboard's notes", column="/piano/keys")


def eye_columns(eyes: dict, key: str) -> np.ndarray:
    return np.stack([eyes[e][key] for e in R.EYES], axis=1)
