"""The hand-centre model: from the blob the tracker sees to a fixed point of the hand.

The tracker's blob centroid is the centre of the hand's *visible* pixels. That point moves
over the hand with its orientation (the forearm's cuff hides the wrist end, the fingers turn
towards or away from the eye) and when the image border cuts the hand off, so it is not a
fixed point of the hand. The model estimates the projection of a fixed point, the hand
mesh's centroid, as the blob centroid plus an offset that is a function of the blob's own
shape (``hand.SHAPE_FIELDS``: size, second and third central moments, the bounding box about
the centroid, which borders it touches) and of where it is in the image: per eye, a ridge
regression on those features and their pairwise products.

It is fitted on the robot's own babbling (``fit``), where the label is the projection of the
hand's centroid through the robot's forward kinematics and its calibrated eyes (what the
robot knows of its own body: in the simulator the capture's ``/ground_truth/hand`` u, v,
which are exactly that), on a calibration part of the capture; the rest of the capture is
held out and scored. It is then applied unchanged, in the same tracker, to every other
capture (other agents, the imitation loop): nothing of those captures is ever fitted.

No step goes through BLAS or LAPACK (numpy's ``@``, ``dot``, ``linalg.solve``): OpenBLAS picks
its kernels by CPU, and kernels of other widths add the products in another order, so the
coefficients' last bits, hence v's, changed with the machine (``OPENBLAS_CORETYPE=Haswell``,
``SkylakeX`` and ``Sandybridge`` gave three frames tables). The products and the solve below
(``products``, ``solve_spd``) are elementwise IEEE operations and numpy's own sums over a fixed
axis, whose order depends on the arrays' shapes alone: the same bits on every CPU
(tests/perception/test_blas_independence.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.perception.hand import SHAPE_FIELDS

FORMAT = "pipeline.perception.centre/1"
IMAGE = (320.0, 240.0)  # px, the eyes' image size (the features are centred on it)
_I = {k: i for i, k in enumerate(SHAPE_FIELDS)}


def products(a, b) -> np.ndarray:
    """``a @ b.T`` for a (p x n) and b (q x n) in a fixed order, without BLAS: entry (i, j) is
    numpy's pairwise sum along a row of the products a[i] * b[j], whose order depends on n
    alone (not on the CPU's vector width, as a BLAS kernel's does)."""
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    out = np.empty((len(a), len(b)))
    if len(a) <= len(b):  # loop over the shorter side; each entry is the same row sum either way
        for i in range(len(a)):
            out[i] = (a[i] * b).sum(axis=1)
    else:
        for j in range(len(b)):
            out[:, j] = (a * b[j]).sum(axis=1)
    return out


def solve_spd(a, b) -> np.ndarray:
    """x with a x = b for a symmetric positive definite a (k x k) and b (k x m): Cholesky
    (a's lower triangle) and two triangular solves in a fixed order, without LAPACK. A
    ValueError when a is not positive definite (a pivot below 1e-12 of its diagonal entry:
    collinear columns without a ridge)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    k = len(a)
    low = np.zeros((k, k))
    for j in range(k):
        pivot = a[j, j] - (low[j, :j] * low[j, :j]).sum()
        if not pivot > 1e-12 * abs(a[j, j]):
            raise ValueError(f"the normal equations are singular (column {j} is a combination of the others)")
        low[j, j] = np.sqrt(pivot)
        low[j + 1:, j] = (a[j + 1:, j] - (low[j + 1:, :j] * low[j, :j]).sum(axis=1)) / low[j, j]
    y = np.zeros(b.shape)
    for i in range(k):
        y[i] = (b[i] - (low[i, :i, None] * y[:i]).sum(axis=0)) / low[i, i]
    x = np.zeros(b.shape)
    for i in range(k - 1, -1, -1):
        x[i] = (y[i] - (low[i + 1:, i, None] * x[i + 1:]).sum(axis=0)) / low[i, i]
    return x


def base_features(x, y, shape) -> np.ndarray:
    """N x k scale-free description of each blob (and where it is): the model's inputs."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    sh = np.asarray(shape, float).reshape(len(x), len(SHAPE_FIELDS))
    area = np.maximum(sh[:, _I["area"]], 1.0)
    s = np.sqrt(area)  # px, the blob's size
    cols = [(x - IMAGE[0] / 2) / IMAGE[0], (y - IMAGE[1] / 2) / IMAGE[1], s / 30.0]
    for k in ("mu20", "mu11", "mu02"):
        cols.append(sh[:, _I[k]] / area / s ** 2)
    for k in ("mu30", "mu21", "mu12", "mu03"):
        cols.append(sh[:, _I[k]] / area / s ** 3)
    for k in ("box_left", "box_top", "box_right", "box_bottom"):
        cols.append(sh[:, _I[k]] / s)
    for k in ("border_left", "border_top", "border_right", "border_bottom"):
        cols.append(sh[:, _I[k]])
    return np.stack(cols, axis=1)


def design(x, y, shape, degree: int, lo=None, hi=None) -> np.ndarray:
    """The regression's design matrix: 1, the base features (clipped to [lo, hi], the
    calibration's range, when given: no extrapolation), and (degree 2) their products."""
    f = base_features(x, y, shape)
    if lo is not None:
        f = np.clip(f, lo, hi)
    cols = [np.ones((len(f), 1)), f]
    if degree >= 2:
        i, j = np.triu_indices(f.shape[1])
        cols.append(f[:, i] * f[:, j])
    return np.concatenate(cols, axis=1)


@dataclass(frozen=True)
class CentreModel:
    """Per-eye offsets (px) from the blob centroid to the hand centre, as a function of the blob."""

    degree: int
    mean: np.ndarray  # design columns' mean and scale over the calibration frames
    scale: np.ndarray
    coef: np.ndarray  # k x 2: (dx, dy) px
    lo: np.ndarray  # the base features' range over the calibration frames: inputs are clipped to it
    hi: np.ndarray
    max_offset_px: float  # the largest offset in the calibration frames: an estimate never moves farther
    fitted_on: dict  # frames, residuals: what the fit saw

    def apply(self, x, y, shape) -> tuple[np.ndarray, np.ndarray]:
        """The estimated hand centre (px) for blob centroids (x, y) of the given shapes;
        NaN stays NaN."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        sh = np.asarray(shape, float).reshape(len(x), len(SHAPE_FIELDS))
        ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(sh).all(1)
        ox, oy = np.full(len(x), np.nan), np.full(len(x), np.nan)
        if ok.any():
            d = (design(x[ok], y[ok], sh[ok], self.degree, self.lo, self.hi) - self.mean) / self.scale
            off = products(self.coef.T, d).T  # d @ coef, without BLAS
            norm = np.linalg.norm(off, axis=1)
            off *= np.minimum(1.0, self.max_offset_px / np.maximum(norm, 1e-12))[:, None]
            ox[ok], oy[ok] = x[ok] + off[:, 0], y[ok] + off[:, 1]
        return ox, oy

    def to_dict(self) -> dict:
        return {"format": FORMAT, "degree": self.degree, "shape_fields": list(SHAPE_FIELDS),
                "mean": self.mean.tolist(), "scale": self.scale.tolist(), "coef": self.coef.tolist(),
                "lo": self.lo.tolist(), "hi": self.hi.tolist(), "max_offset_px": self.max_offset_px,
                "fitted_on": self.fitted_on}

    @classmethod
    def from_dict(cls, d: dict) -> "CentreModel":
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise ValueError(f"not a hand-centre model (expected format {FORMAT!r})")
        if list(d.get("shape_fields", [])) != list(SHAPE_FIELDS):
            raise ValueError("hand-centre model made for other blob shape fields")
        coef = np.asarray(d["coef"], float)
        mean, scale = np.asarray(d["mean"], float), np.asarray(d["scale"], float)
        lo, hi = np.asarray(d["lo"], float), np.asarray(d["hi"], float)
        if (coef.ndim != 2 or coef.shape[1] != 2 or mean.shape != (coef.shape[0],) or scale.shape != mean.shape
                or lo.shape != hi.shape or lo.ndim != 1):
            raise ValueError("hand-centre model: coefficient shapes do not agree")
        return cls(int(d["degree"]), mean, scale, coef, lo, hi, float(d["max_offset_px"]), dict(d.get("fitted_on", {})))


def fit(x, y, shape, u, v, degree: int = 2, ridge: float = 1.0, huber_px: float = 3.0,
        iterations: int = 5) -> CentreModel:
    """Fit the offset (u - x, v - y) on calibration frames (all finite). Ridge on standardised
    columns (the intercept unpenalised), re-weighted a few times with Huber weights so that the
    few frames where the blob is something else than the hand (a finger cut off by the border)
    do not pull the fit."""
    x, y, u, v = (np.asarray(a, float) for a in (x, y, u, v))
    base = base_features(x, y, shape)
    lo, hi = base.min(0), base.max(0)
    d = design(x, y, shape, degree)
    mean = d.mean(0)
    mean[0] = 0.0
    scale = d.std(0)
    scale[0] = 1.0
    scale[scale < 1e-9] = 1.0
    z = (d - mean) / scale
    target = np.stack([u - x, v - y], axis=1)
    penalty = ridge * np.eye(z.shape[1])
    penalty[0, 0] = 0.0
    w = np.ones(len(z))
    zt = np.ascontiguousarray(z.T)
    for _ in range(iterations):  # z.T W z + penalty, z.T W target, z @ coef: fixed order, no BLAS
        zwt = zt * w
        coef = solve_spd(products(zt, zwt) + penalty, products(zwt, target.T))
        r = np.linalg.norm(target - products(coef.T, z).T, axis=1)
        w = np.where(r <= huber_px, 1.0, huber_px / np.maximum(r, 1e-9))
    res = np.linalg.norm(target - products(coef.T, z).T, axis=1)
    return CentreModel(degree, mean, scale, coef, lo, hi, float(np.linalg.norm(target, axis=1).max()),
                       {"frames": int(len(z)), "median_px": float(np.median(res)),
                        "p95_px": float(np.percentile(res, 95)), "ridge": ridge, "huber_px": huber_px})


class EyeModels:
    """One CentreModel per eye: {"left": ..., "right": ...}, serialisable as a dict."""

    def __init__(self, models: dict):
        self.models = dict(models)

    def __getitem__(self, eye: str) -> CentreModel:
        return self.models[eye]

    def to_dict(self) -> dict:
        return {eye: m.to_dict() for eye, m in self.models.items()}

    @classmethod
    def from_dict(cls, d: dict) -> "EyeModels":
        if not isinstance(d, dict) or set(d) != {"left", "right"}:
            raise ValueError("expected a hand-centre model per eye ('left', 'right')")
        return cls({eye: CentreModel.from_dict(m) for eye, m in d.items()})


def from_frames_meta(meta: dict, point: str, path="frames.parquet") -> "EyeModels | None":
    """The babbling tracker's hand-centre model from a frames table's metadata (None when its
    tracked point is not ``centre`` or no model was fitted): the same tracker in the loop."""
    from pipeline.errors import DataError

    raw = meta.get("hand_centre_model")
    if point != "centre" or raw is None:
        return None
    try:
        return EyeModels.from_dict(raw)
    except (ValueError, KeyError, TypeError) as exc:
        raise DataError(path, f"metadata 'hand_centre_model' is not a hand-centre model per eye ({exc})",
                        column="hand_centre_model") from None
