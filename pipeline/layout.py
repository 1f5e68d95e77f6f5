"""The 28-vector layout (the paper's y_t): the one place that knows column numbers.

y_t = [q_t, q_{t-1}, v_t, v_{t-1}, p_t, p_{t-1}, s_t, s_{t-1}, u_t, u_{t-1}]

Every stage (datasets, models, metrics, tables, recordings) derives its column numbers,
channel names and modality slices from here. Channel names are "<block>.<channel>", where a
block is a signal at t (``q_t``) or at t-1 (``q_prev``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MISSING = -2.0  # flag for a missing value; outside the normalised range [-1, 1]

JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")
# the same joints in the iCub model (URDF); the recordings' /joint_states use these names
URDF_JOINTS: dict[str, str] = dict(zip(JOINTS, ("r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow")))
# the two eye cameras, and the side that names each eye's columns (x_L, lost.R ...)
EYES = ("left", "right")
SIDE: dict[str, str] = {"left": "L", "right": "R"}
EYE_SIDES = tuple(SIDE.values())  # L, R
EYE_VISION: dict[str, tuple[str, str]] = {s: (f"x_{s}", f"y_{s}") for s in EYE_SIDES}  # side -> its (x, y) channels
VISION = tuple(c for xy in EYE_VISION.values() for c in xy)  # x_L, y_L, x_R, y_R

# signal -> (channel names, physical unit)
SIGNALS: dict[str, tuple[tuple[str, ...], str]] = {
    "q": (JOINTS, "deg"),
    "v": (VISION, "px"),
    "p": (("touch",), "binary"),
    "s": (("sound",), "midi"),
    "u": (JOINTS, "deg/s"),
}
MODALITIES = tuple(SIGNALS)  # network order: q, v, p, s, u
TIMES = ("t", "prev")  # t and t-1


@dataclass(frozen=True)
class Block:
    """One signal at one time step, e.g. q_t (columns 0-3) or u_prev (24-27)."""

    name: str
    signal: str
    time: str
    start: int
    stop: int

    @property
    def slice(self) -> slice:
        return slice(self.start, self.stop)

    @property
    def columns(self) -> list[int]:
        return list(range(self.start, self.stop))


def _build_blocks() -> dict[str, Block]:
    blocks, col = {}, 0
    for sig in MODALITIES:
        width = len(SIGNALS[sig][0])
        for time in TIMES:
            name = f"{sig}_{time}"
            blocks[name] = Block(name, sig, time, col, col + width)
            col += width
    return blocks


BLOCKS: dict[str, Block] = _build_blocks()
DIM = max(b.stop for b in BLOCKS.values())  # 28

CHANNELS: tuple[str, ...] = tuple(
    f"{b.name}.{ch}" for b in BLOCKS.values() for ch in SIGNALS[b.signal][0]
)
UNITS: tuple[str, ...] = tuple(SIGNALS[b.signal][1] for b in BLOCKS.values() for _ in SIGNALS[b.signal][0])

# modality -> contiguous slice over its t and t-1 blocks (q 0-8, v 8-16, p 16-18, s 18-20, u 20-28)
MODALITY_SLICES: dict[str, slice] = {
    m: slice(BLOCKS[f"{m}_t"].start, BLOCKS[f"{m}_prev"].stop) for m in MODALITIES
}
MODALITY_DIMS: dict[str, int] = {m: s.stop - s.start for m, s in MODALITY_SLICES.items()}

assert DIM == 28 and len(CHANNELS) == DIM


def per_modality(size_of) -> dict:
    """{modality: size_of(its width)}, in MODALITIES order, where the width is the modality's
    number of columns (t and t-1: 8 for q, v and u, 2 for p and s). For a model's per-modality
    sizes that follow the modality's width, e.g. the MVAE's 5 units per column."""
    return {m: size_of(MODALITY_DIMS[m]) for m in MODALITIES}


def columns_of(block_names) -> list[int]:
    """Column numbers of a list of block names (``q_t``) or modality names (``q``)."""
    cols: list[int] = []
    for name in block_names:
        if name in BLOCKS:
            cols.extend(BLOCKS[name].columns)
        elif name in MODALITY_SLICES:
            s = MODALITY_SLICES[name]
            cols.extend(range(s.start, s.stop))
        else:
            raise KeyError(f"unknown block or modality '{name}'; expected one of "
                           f"{sorted(BLOCKS) + list(MODALITIES)}")
    return sorted(set(cols))


def mask_of(present_blocks) -> np.ndarray:
    """Boolean mask over the 28 columns: True where a block is present."""
    mask = np.zeros(DIM, dtype=bool)
    mask[columns_of(present_blocks)] = True
    return mask


def apply_mask(y: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Copy of complete rows ``y`` with the absent columns set to the MISSING flag."""
    out = np.array(y, dtype=np.float32, copy=True)
    out[..., ~mask] = MISSING
    return out


def channel_index(name: str) -> int:
    return CHANNELS.index(name)


def eye_px(d) -> np.ndarray:
    """The Euclidean distance per eye, N x 2 (L, R), of rows of v differences (x_L, y_L, x_R, y_R)
    in px: the pixel scores of the prediction, the imitation and their figures."""
    d = np.atleast_2d(d)
    return np.stack([np.hypot(d[:, 0], d[:, 1]), np.hypot(d[:, 2], d[:, 3])], 1)


def eye_px_mean(d) -> np.ndarray:
    """Per row, the mean over the two eyes of ``eye_px``."""
    e = eye_px(d)
    return (e[:, 0] + e[:, 1]) / 2


def shift_to_prev(y: np.ndarray) -> np.ndarray:
    """Rows with every signal's t part moved into its t-1 slots and the t slots set MISSING:
    a reconstruction of y_t fed back as the observation of t-1 (prediction, paper 3.3)."""
    y = np.asarray(y, dtype=np.float32)
    out = np.full_like(y, MISSING)
    for sig in MODALITIES:
        out[..., BLOCKS[f"{sig}_prev"].slice] = y[..., BLOCKS[f"{sig}_t"].slice]
    return out
