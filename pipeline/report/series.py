"""Model outputs the recordings and figures both draw, computed once."""

from __future__ import annotations

import numpy as np

from pipeline import layout
from pipeline.dataset.normalisation import Normalisation


def reconstruct_cases(model, rows: np.ndarray, masks: dict[str, np.ndarray], norm: Normalisation):
    """case -> (mean, std), N x 28 in physical units, from the latent mean (no sampling).
    ``rows``: complete rows on the [-1, 1] scale; each case's mask hides the absent blocks."""
    from pipeline.models.inference import NumpyModel

    fn, out = NumpyModel(model), {}
    for case, mask in masks.items():
        mean, log_var = fn(layout.apply_mask(rows, mask))
        out[case] = (norm.denormalise(mean), np.exp(0.5 * log_var.astype(np.float64)) * norm.half_range)
    return out
