"""The `track:` section of params.yaml, validated into a frozen dataclass.

Unknown keys and bad values raise a ParamError naming ``track.<key>``.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.errors import ParamError
from pipeline.params import from_dict, load_yaml, require

SECTION = "track"
POINTS = ("centre", "centroid", "features")


@dataclass(frozen=True)
class TrackConfig:
    tracker: str = "grey_blob"  # pipeline/perception/trackers.py: REGISTRY
    touch_threshold: float = 0.01  # on the mean taxel activation (0-1): touch = mean > threshold
    # hand colour: the hand is grey (R = G = B up to shading) against white, cream keys, a
    # dark case and a red arm
    max_chroma: int = 4  # max(R, G, B) - min(R, G, B) at most this
    min_value: int = 50  # max(R, G, B) in [min_value, max_value]: not the dark case, not the white background
    max_value: int = 250
    min_pixels: int = 30  # a blob smaller than this is not the hand
    max_corners: int = 40  # goodFeaturesToTrack inside the hand window
    corner_quality: float = 0.01
    corner_distance: int = 3  # px between corners
    reseed_below: int = 12  # re-detect corners when fewer tracked points survive
    lk_window: int = 21  # px, Lucas-Kanade window side
    lk_levels: int = 3  # pyramid levels above the image
    fb_threshold: float = 1.0  # px, forward-backward error above which a point is dropped
    window_margin: int = 8  # px around the hand blob: the tracking window
    # v = centre: the hand centre estimated from the blob (pipeline/perception/centre.py); centroid:
    # the centroid of the hand's pixels in the window; features: the paper's mean of the tracked points
    point: str = "centroid"
    # the hand-centre model, fitted on the babbling capture (pipeline/perception/centre.py)
    centre_blocks: int = 5  # the capture cut into this many blocks of time ...
    centre_holdout: float = 0.2  # ... the last share of each held out of the fit, and scored
    centre_degree: int = 2  # 1: linear in the blob's features; 2: and their pairwise products
    centre_ridge: float = 1.0  # ridge penalty on the standardised features
    centre_min_frames: int = 300  # calibration frames per eye at least, else no model (v = the centroid)
    # the model is the robot's own hand's; another agent's hand (the glove) has another shape: false
    # tracks it by the blob centroid (the model's error on it is reported beside), true applies the model
    centre_on_others: bool = False
    # the tracker's measurement noise: white, per image axis, on the reported position (px; 0 = none;
    # pipeline/perception/noise.py); seeded by noise_seed and the stream (recording and eye)
    noise_px: float = 0.0
    noise_seed: int = 0
    workers: int = 2  # processes, one eye each


def from_params(raw: dict, source: str = "params.yaml") -> TrackConfig:
    cfg = from_dict(TrackConfig, raw.get(SECTION), SECTION, source)
    require(0 <= cfg.touch_threshold < 1, f"{SECTION}.touch_threshold", "expected a number in [0, 1)", source)
    require(0 <= cfg.max_chroma <= 255, f"{SECTION}.max_chroma", "expected an integer in [0, 255]", source)
    require(0 <= cfg.min_value < cfg.max_value <= 255, f"{SECTION}.min_value",
            "expected 0 <= min_value < max_value <= 255", source)
    for key in ("min_pixels", "max_corners", "corner_distance", "lk_window", "workers"):
        require(getattr(cfg, key) >= 1, f"{SECTION}.{key}", "expected an integer >= 1", source)
    require(cfg.lk_window % 2 == 1, f"{SECTION}.lk_window", "expected an odd number of pixels", source)
    require(0 <= cfg.reseed_below <= cfg.max_corners, f"{SECTION}.reseed_below",
            "expected an integer in [0, max_corners]", source)
    require(0 <= cfg.lk_levels <= 6, f"{SECTION}.lk_levels", "expected an integer in [0, 6]", source)
    require(0 < cfg.corner_quality < 1, f"{SECTION}.corner_quality", "expected a number in (0, 1)", source)
    require(cfg.fb_threshold > 0, f"{SECTION}.fb_threshold", "expected a number > 0", source)
    require(cfg.window_margin >= 0, f"{SECTION}.window_margin", "expected an integer >= 0", source)
    require(cfg.point in POINTS, f"{SECTION}.point", f"expected one of {list(POINTS)}", source)
    require(cfg.centre_blocks >= 1, f"{SECTION}.centre_blocks", "expected an integer >= 1", source)
    require(0 < cfg.centre_holdout < 1, f"{SECTION}.centre_holdout", "expected a share in (0, 1)", source)
    require(cfg.centre_degree in (1, 2), f"{SECTION}.centre_degree", "expected 1 or 2", source)
    require(cfg.centre_ridge >= 0, f"{SECTION}.centre_ridge", "expected a number >= 0", source)
    require(cfg.centre_min_frames >= 1, f"{SECTION}.centre_min_frames", "expected an integer >= 1", source)
    require(0 <= cfg.noise_px <= 10, f"{SECTION}.noise_px", "expected a number of px in [0, 10]", source)
    require(cfg.noise_seed >= 0, f"{SECTION}.noise_seed", "expected an integer >= 0", source)
    return cfg


def load(path) -> TrackConfig:
    return from_params(load_yaml(path), str(path))


__all__ = ["TrackConfig", "from_params", "load", "ParamError"]
