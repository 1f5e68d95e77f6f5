"""The tracker on synthetic frames whose true hand position is known."""

import cv2
import numpy as np
import pytest

from pipeline.perception.config import TrackConfig
from pipeline.perception.hand import HandTracker, hand_mask, track_sequence

W, H = 320, 240


def scene(cx: float, cy: float, angle: float = 0.0, occluder: bool = True) -> tuple[np.ndarray, tuple]:
    """White background, a cream keyboard, a red arm, and a grey textured 'hand' polygon
    centred at (cx, cy). Returns the image and the exact centroid of the visible grey pixels."""
    img = np.full((H, W, 3), 255, np.uint8)
    cv2.rectangle(img, (20, 150), (180, 230), (215, 227, 229), -1)  # keys (BGR cream)
    cv2.rectangle(img, (15, 145), (185, 235), (40, 35, 35), 3)  # dark case
    c, s = np.cos(angle), np.sin(angle)
    shape = np.array([[-12, -22], [10, -24], [14, 0], [8, 22], [-10, 20], [-15, 2]], float)
    pts = np.rint(shape @ np.array([[c, s], [-s, c]]) + [cx, cy]).astype(np.int32)
    hand = np.zeros((H, W), np.uint8)
    cv2.fillPoly(hand, [pts], 1)
    # shading facets: corners for the features, all grey
    yy, xx = np.mgrid[0:H, 0:W]
    shade = (150 + 40 * (((xx - int(cx)) // 6 + (yy - int(cy)) // 6) % 2)).astype(np.uint8)
    img[hand > 0] = shade[hand > 0][:, None]
    if occluder:  # the red forearm hides part of the hand's lower end
        cv2.rectangle(img, (int(cx) - 8, int(cy) + 14), (int(cx) + 30, H), (30, 30, 140), -1)
    visible = hand_mask(img, TrackConfig())
    ys, xs = np.nonzero(visible)
    return img, (xs.mean() + 0.5, ys.mean() + 0.5)  # pixel centres, measured from the edge


def test_hand_mask_keeps_grey_and_nothing_else():
    img, _ = scene(200, 100, occluder=False)
    m = hand_mask(img, TrackConfig())
    assert m[100, 200] == 1
    assert m[5, 5] == 0 and m[190, 100] == 0 and m[146, 100] == 0  # background, keys, case


def test_tracks_a_fast_moving_hand_to_the_visible_centroid():
    cfg = TrackConfig()
    t = np.arange(60)
    xs = 160 + 90 * np.sin(t * 0.35)  # up to ~30 px between frames, as at 4 Hz
    ys = 100 + 40 * np.cos(t * 0.5)
    frames, truth = [], []
    for i in range(len(t)):
        img, c = scene(xs[i], ys[i], angle=0.2 * np.sin(t[i] * 0.3))
        frames.append(img)
        truth.append(c)
    obs = track_sequence(frames, cfg)
    err = np.hypot([o.x for o in obs] - np.array(truth)[:, 0], [o.y for o in obs] - np.array(truth)[:, 1])
    assert not any(o.lost for o in obs)
    assert err.max() < 1e-6  # the centroid of the visible grey pixels, exactly
    assert np.mean([o.points for o in obs]) >= 5  # corners were followed, not only re-found
    assert sum(o.redetected for o in obs) <= 2  # LK kept the identity after the first frame
    assert all(np.isfinite([o.feature_x, o.feature_y]).all() for o in obs)


def test_lost_when_the_hand_leaves_and_found_again():
    cfg = TrackConfig()
    empty = np.full((H, W, 3), 255, np.uint8)
    a, _ = scene(100, 100)
    b, cb = scene(250, 60)
    obs = track_sequence([a, empty, empty, b], cfg)
    assert [o.lost for o in obs] == [False, True, True, False]
    assert np.isnan(obs[1].x) and np.isnan(obs[1].y)  # never zero, never stale
    assert obs[3].redetected and obs[3].x == pytest.approx(cb[0]) and obs[3].y == pytest.approx(cb[1])


def test_edge_flag_when_the_hand_is_cut_by_the_border():
    obs = HandTracker(TrackConfig()).update(scene(160, 5, occluder=False)[0])
    assert obs.edge and not obs.lost
    assert not HandTracker(TrackConfig()).update(scene(160, 100, occluder=False)[0]).edge


def test_follows_the_tracked_blob_not_a_bigger_distractor():
    cfg = TrackConfig()
    frames = []
    for i in range(6):
        img, _ = scene(80 + 8 * i, 90, occluder=False)
        if i >= 3:  # a larger grey object appears far away
            cv2.rectangle(img, (230, 20), (300, 120), (120, 120, 120), -1)
        frames.append(img)
    obs = track_sequence(frames, cfg)
    assert all(o.x < 150 for o in obs)
