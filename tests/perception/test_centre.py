"""The hand-centre model on synthetic blobs: it recovers a known offset, never extrapolates,
round-trips through its dict, and the held-out mask cuts each block's end."""

import numpy as np
import pytest

from pipeline.perception import centre
from pipeline.perception.hand import SHAPE_FIELDS, blob_shape
from pipeline.perception.track import held_out


def synthetic(n, seed=0):
    """Blobs of random size and elongation; the 'hand centre' sits along the blob's long axis
    by a share of its size, and a blob cut by the top border has its centre above it."""
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(40, 280, n), rng.uniform(30, 210, n)
    shape = np.zeros((n, len(SHAPE_FIELDS)))
    area = rng.uniform(300, 3000, n)
    s = np.sqrt(area)
    i = {k: j for j, k in enumerate(SHAPE_FIELDS)}
    shape[:, i["area"]] = area
    shape[:, i["mu20"]] = area * s ** 2 * rng.uniform(0.05, 0.2, n)
    shape[:, i["mu02"]] = area * s ** 2 * rng.uniform(0.05, 0.2, n)
    for k in ("box_left", "box_top"):
        shape[:, i[k]] = -s * rng.uniform(0.4, 0.8, n)
    for k in ("box_right", "box_bottom"):
        shape[:, i[k]] = s * rng.uniform(0.4, 0.8, n)
    top = rng.random(n) < 0.2
    shape[:, i["border_top"]] = top
    u = x + 0.3 * s * (shape[:, i["mu20"]] / area / s ** 2 - 0.12) * 10
    v = y - 4.0 * top - 0.1 * shape[:, i["box_top"]]
    return x, y, shape, u, v


def test_fit_recovers_a_known_offset_on_held_out_blobs():
    x, y, sh, u, v = synthetic(2000)
    m = centre.fit(x[:1500], y[:1500], sh[:1500], u[:1500], v[:1500], degree=2, ridge=0.1)
    ex, ey = m.apply(x[1500:], y[1500:], sh[1500:])
    err = np.hypot(ex - u[1500:], ey - v[1500:])
    before = np.hypot(x[1500:] - u[1500:], y[1500:] - v[1500:])
    assert np.median(before) > 2.0 and np.median(err) < 0.3 * np.median(before)


def test_no_extrapolation_and_nan_stays_nan():
    x, y, sh, u, v = synthetic(500)
    m = centre.fit(x, y, sh, u, v, degree=2)
    far = sh[:3].copy()
    far[:, 1] *= 1e4  # a blob shaped like nothing calibrated
    ex, ey = m.apply(np.r_[x[:3], np.nan], np.r_[y[:3], 1.0], np.vstack([far, sh[:1]]))
    assert np.isnan(ex[3]) and np.isnan(ey[3])
    assert np.all(np.hypot(ex[:3] - x[:3], ey[:3] - y[:3]) <= m.max_offset_px + 1e-9)


def test_round_trip_and_bad_dicts():
    x, y, sh, u, v = synthetic(300)
    m = centre.fit(x, y, sh, u, v, degree=1)
    back = centre.EyeModels.from_dict(centre.EyeModels({"left": m, "right": m}).to_dict())
    a, b = m.apply(x, y, sh), back["right"].apply(x, y, sh)
    assert np.allclose(a, b)
    with pytest.raises(ValueError):
        centre.CentreModel.from_dict({"format": "other"})
    with pytest.raises(ValueError):
        centre.EyeModels.from_dict({"left": m.to_dict()})


def test_blob_shape_of_a_rectangle_cut_by_the_border():
    region = np.zeros((20, 30), bool)
    region[0:10, 5:25] = True  # 10 x 20 px, touching the window's top, which is the image's
    sh = blob_shape(region, 0, 0, 320, 240)
    f = dict(zip(SHAPE_FIELDS, sh))
    assert f["area"] == 200 and f["border_top"] == 1 and f["border_left"] == 0
    assert f["box_left"] == pytest.approx(-10) and f["box_right"] == pytest.approx(10)
    assert f["mu20"] / 200 == pytest.approx((20 ** 2 - 1) / 12) and f["mu11"] == pytest.approx(0)


def test_held_out_is_the_end_of_each_block():
    mask = held_out(100, 5, 0.2)
    assert mask.sum() == 20
    assert all(mask[b * 20 + 16: b * 20 + 20].all() and not mask[b * 20: b * 20 + 16].any() for b in range(5))


def test_fixed_order_products_and_solve_agree_with_blas_and_lapack():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(7, 300)), rng.normal(size=(40, 300))
    assert np.allclose(centre.products(a, b), a @ b.T, rtol=1e-12, atol=1e-12)
    assert np.allclose(centre.products(b, a), b @ a.T, rtol=1e-12, atol=1e-12)
    m = b.T @ b  # 300 x 300 of rank 40: singular
    with pytest.raises(ValueError, match="singular"):
        centre.solve_spd(m, np.ones((300, 2)))
    spd = b @ b.T + np.eye(40)
    rhs = rng.normal(size=(40, 2))
    assert np.allclose(centre.solve_spd(spd, rhs), np.linalg.solve(spd, rhs), rtol=1e-10, atol=1e-12)


def test_fit_without_a_ridge_on_collinear_features_is_an_error_not_garbage():
    x, y, sh, u, v = synthetic(300)  # mu11, mu30 ... are 0 on every blob: constant columns
    with pytest.raises(ValueError, match="singular"):
        centre.fit(x, y, sh, u, v, degree=1, ridge=0.0)
    assert np.isfinite(centre.fit(x, y, sh, u, v, degree=1, ridge=1e-3).coef).all()
