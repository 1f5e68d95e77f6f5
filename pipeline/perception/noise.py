"""The tracker's measurement noise: white Gaussian noise on the reported hand position.

The rendered images are noiseless, so the tracked hand is as smooth as the simulated hand;
the real robot's tracker is not (its one-step constant-velocity error implies about 1.2-1.4 px
of white noise per image axis, docs/simulation.md). ``track.noise_px`` adds that noise to the
position the tracker reports, after the hand-centre model: every frame of a stream draws its
own offset (lost frames too, so that the draws do not depend on which frames are lost), the
same offset for the tracked point and the features' mean. Each stream (a recording's eye, or
a closed-loop run's eye) has its own generator, seeded by ``track.noise_seed`` and the stream's
name. ``noise_px: 0`` draws nothing and adds nothing.
"""

from __future__ import annotations

import zlib

import numpy as np


class TrackerNoise:
    def __init__(self, sigma_px: float, seed: int, stream: str):
        self.sigma = float(sigma_px)
        self.rng = np.random.default_rng([int(seed), zlib.crc32(stream.encode())]) if self.sigma > 0 else None

    def offsets(self, n: int) -> np.ndarray:
        """(n, 2) offsets in px (x, y), the next n frames' draws; zeros when sigma is 0."""
        if self.rng is None:
            return np.zeros((n, 2))
        return self.sigma * self.rng.standard_normal((n, 2))


def add_to_eyes(eyes: dict, sigma_px: float, seed: int, recording: str) -> None:
    """Add the noise to every eye's tracked point (``x``, ``y``) and features' mean (``fx``,
    ``fy``) in place; the blob centroid (``bx``, ``by``) stays as measured."""
    for eye, tracked in eyes.items():
        d = TrackerNoise(sigma_px, seed, f"{recording}/{eye}").offsets(len(tracked["x"]))
        for (kx, ky) in (("x", "y"), ("fx", "fy")):
            tracked[kx] = tracked[kx] + d[:, 0]
            tracked[ky] = tracked[ky] + d[:, 1]
