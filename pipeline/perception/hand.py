"""Hand tracker for one eye: colour blobs find the hand, corner features follow it.

As in the paper, corners (``cv2.goodFeaturesToTrack``) inside a window around the hand are
followed from frame to frame with pyramidal Lucas-Kanade and re-seeded when too few survive.
At 4 Hz the hand moves tens of pixels between frames, more than LK converges from, so each
frame also gives a colour mask of the (grey) hand; the blob's displacement is LK's initial
flow, a point must land back on hand pixels and pass a forward-backward check, and the blob
the points vote for is the hand (the colour alone re-finds it when no point survives).

The position reported is the centroid of the hand's pixels in the window (``point:
centroid``): the feature mean (the paper's point, kept as ``feature_x/feature_y``) follows
wherever the corners happen to be, and so wanders over the hand from one re-seed to the next.
No hand blob: the frame is lost (NaN position, ``lost`` True), never zero or stale.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from pipeline.perception.config import TrackConfig


@dataclass(frozen=True)
class Sighting:
    """One frame's sighting of the hand by a tracker (one eye)."""

    x: float  # px, NaN when lost
    y: float
    lost: bool
    edge: bool  # the hand's blob touches the image border: part of it may be out of view
    pixels: int  # hand pixels in the window
    points: int  # tracked feature points after this frame
    feature_x: float  # mean of the tracked points, px (the paper's point), NaN when lost
    feature_y: float
    redetected: bool  # the window came from the colour cue alone (no tracked point voted)
    shape: np.ndarray | None = None  # the blob's shape (SHAPE_FIELDS), for the hand-centre model; None when lost
    centroid_x: float = float("nan")  # the blob's centroid, px (x, y above: the estimated hand centre when a
    centroid_y: float = float("nan")  # hand-centre model is given, else the same centroid)


# the blob's shape, what the hand-centre model (pipeline/perception/centre.py) reads: pixel count,
# central second and third moments (px^2, px^3), the bounding box relative to the centroid (px,
# pixel edges) and whether it touches each image border (0/1)
SHAPE_FIELDS = ("area", "mu20", "mu11", "mu02", "mu30", "mu21", "mu12", "mu03",
                "box_left", "box_top", "box_right", "box_bottom",
                "border_left", "border_top", "border_right", "border_bottom")


def blob_shape(region: np.ndarray, x0: int, y0: int, width: int, height: int) -> np.ndarray:
    """SHAPE_FIELDS of a boolean hand region whose top-left pixel is at (x0, y0) in an image of
    ``width`` x ``height``."""
    m = cv2.moments(region.astype(np.uint8), binaryImage=True)
    ys, xs = np.nonzero(region)
    cx, cy = m["m10"] / m["m00"], m["m01"] / m["m00"]
    return np.array([m["m00"], m["mu20"], m["mu11"], m["mu02"], m["mu30"], m["mu21"], m["mu12"], m["mu03"],
                     xs.min() - cx - 0.5, ys.min() - cy - 0.5, xs.max() - cx + 0.5, ys.max() - cy + 0.5,
                     float(x0 + xs.min() == 0), float(y0 + ys.min() == 0),
                     float(x0 + xs.max() == width - 1), float(y0 + ys.max() == height - 1)], dtype=np.float64)


def hand_mask(bgr: np.ndarray, cfg: TrackConfig) -> np.ndarray:
    """uint8 mask of grey pixels: low chroma, neither the dark case nor the white background."""
    hi = cv2.max(cv2.max(bgr[..., 0], bgr[..., 1]), bgr[..., 2])
    lo = cv2.min(cv2.min(bgr[..., 0], bgr[..., 1]), bgr[..., 2])
    grey = cv2.subtract(hi, lo) <= cfg.max_chroma
    return (grey & (hi >= cfg.min_value) & (hi <= cfg.max_value)).astype(np.uint8)


class HandTracker:
    """Feed the frames of one eye in time order: ``update(bgr) -> Sighting``."""

    name = "grey_blob"  # track.tracker

    def __init__(self, cfg: TrackConfig, centre_model=None):
        self.cfg = cfg
        self.centre_model = centre_model  # pipeline.perception.centre.CentreModel, or None: the centroid
        self.prev_gray: np.ndarray | None = None
        self.prev_pts: np.ndarray | None = None  # N x 1 x 2 float32
        self.prev_centre: np.ndarray | None = None
        self._lk = dict(winSize=(cfg.lk_window, cfg.lk_window), maxLevel=cfg.lk_levels,
                        criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01))

    def _lost(self, gray) -> Sighting:
        self.prev_gray, self.prev_pts, self.prev_centre = gray, None, None
        nan = float("nan")
        return Sighting(nan, nan, True, False, 0, 0, nan, nan, False)

    def _follow(self, gray, guess_shift, labels) -> np.ndarray:
        """Tracked points that pass the forward-backward check and land on a blob."""
        p0 = self.prev_pts
        guess = (p0 + guess_shift.astype(np.float32)).astype(np.float32)
        flags = cv2.OPTFLOW_USE_INITIAL_FLOW
        p1, st1, _ = cv2.calcOpticalFlowPyrLK(self.prev_gray, gray, p0, guess, flags=flags, **self._lk)
        back, st2, _ = cv2.calcOpticalFlowPyrLK(gray, self.prev_gray, p1, p0.copy(), flags=flags, **self._lk)
        fb = np.linalg.norm((back - p0).reshape(-1, 2), axis=1)
        ok = (st1.ravel() == 1) & (st2.ravel() == 1) & (fb < self.cfg.fb_threshold)
        pts = p1.reshape(-1, 2)
        h, w = gray.shape
        inside = (pts[:, 0] >= 0) & (pts[:, 0] <= w - 1) & (pts[:, 1] >= 0) & (pts[:, 1] <= h - 1)
        ok &= inside
        xi = np.clip(np.rint(pts[:, 0]).astype(int), 0, w - 1)
        yi = np.clip(np.rint(pts[:, 1]).astype(int), 0, h - 1)
        ok &= labels[yi, xi] > 0
        return pts[ok]

    def update(self, bgr: np.ndarray) -> Sighting:
        cfg = self.cfg
        gray = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        n, labels, stats, cents = cv2.connectedComponentsWithStats(hand_mask(bgr, cfg), connectivity=8)
        big = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= cfg.min_pixels]
        if not big:
            return self._lost(gray)
        keep = np.zeros(n, dtype=np.int32)
        keep[big] = np.arange(1, len(big) + 1)
        labels = keep[labels]  # small blobs -> 0, the rest renumbered 1..len(big)
        stats, cents = stats[big], cents[big]

        pts = np.empty((0, 2), np.float32)
        chosen = None
        if self.prev_pts is not None and len(self.prev_pts):
            # the blob nearest the last position gives LK its initial flow
            near = int(np.argmin(np.linalg.norm(cents - self.prev_centre, axis=1)))
            pts = self._follow(gray, cents[near] - self.prev_centre, labels)
            if len(pts):
                votes = np.bincount(labels[np.rint(pts[:, 1]).astype(int), np.rint(pts[:, 0]).astype(int)],
                                    minlength=len(big) + 1)
                chosen = int(np.argmax(votes[1:]))
                pts = pts[labels[np.rint(pts[:, 1]).astype(int), np.rint(pts[:, 0]).astype(int)] == chosen + 1]
        redetected = chosen is None
        if chosen is None:
            if self.prev_centre is not None:
                chosen = int(np.argmin(np.linalg.norm(cents - self.prev_centre, axis=1)))
            else:  # first frame or after a loss: the largest grey blob
                chosen = int(np.argmax(stats[:, cv2.CC_STAT_AREA]))

        # the window: the chosen blob's box plus a margin; other blobs inside it are hand parts
        # cut apart by the forearm or a finger gap
        x, y, w, h = stats[chosen, :4]
        m = cfg.window_margin
        H, W = gray.shape
        x0, y0, x1, y1 = max(x - m, 0), max(y - m, 0), min(x + w + m, W), min(y + h + m, H)
        members = [i for i in range(len(big))
                   if i == chosen or (x0 <= cents[i, 0] < x1 and y0 <= cents[i, 1] < y1)]
        region = np.isin(labels[y0:y1, x0:x1], np.array(members) + 1)
        ys, xs = np.nonzero(region)
        cx, cy = float(xs.mean() + x0), float(ys.mean() + y0)
        edge = bool(x0 + xs.min() == 0 or y0 + ys.min() == 0 or x0 + xs.max() == W - 1 or y0 + ys.max() == H - 1)

        if len(pts) < cfg.reseed_below:
            win_mask = np.zeros_like(gray)
            win_mask[y0:y1, x0:x1] = region.astype(np.uint8) * 255
            # corners sit on the blob's outline too; the mask keeps them on the hand
            fresh = cv2.goodFeaturesToTrack(gray, maxCorners=cfg.max_corners, qualityLevel=cfg.corner_quality,
                                            minDistance=cfg.corner_distance, mask=win_mask)
            if fresh is not None:
                pts = np.concatenate([pts, fresh.reshape(-1, 2)])[: cfg.max_corners]
        fx, fy = (float(pts[:, 0].mean()), float(pts[:, 1].mean())) if len(pts) else (float("nan"),) * 2

        self.prev_gray = gray
        self.prev_pts = pts.reshape(-1, 1, 2).astype(np.float32) if len(pts) else None
        self.prev_centre = np.array([cx, cy])
        # OpenCV puts pixel centres at whole numbers; the calibration (cx = 160 for 320 columns)
        # and the exact projection measure from the image's edge, where a centre is at i + 0.5
        shape = blob_shape(region, x0, y0, W, H)
        px, py = cx + 0.5, cy + 0.5
        if self.centre_model is not None:
            px, py = (float(a[0]) for a in self.centre_model.apply(np.array([px]), np.array([py]), shape[None]))
        return Sighting(px, py, False, edge, int(region.sum()), int(len(pts)),
                           fx + 0.5, fy + 0.5, redetected, shape, cx + 0.5, cy + 0.5)


def track_sequence(frames, cfg: TrackConfig, centre_model=None) -> list[Sighting]:
    """Track the hand over an iterable of BGR frames of one eye."""
    tracker = HandTracker(cfg, centre_model)
    return [tracker.update(f) for f in frames]
