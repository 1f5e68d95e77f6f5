"""The one face every model has: masked 28-vector in, mean and log-variance of the complete
28-vector out (plus the latent's mean and log-variance where the model has one)."""

from __future__ import annotations

from typing import NamedTuple

import torch


class ModelOutput(NamedTuple):
    mean: torch.Tensor  # N x 28
    log_var: torch.Tensor  # N x 28
    z_mean: torch.Tensor | None = None
    z_log_var: torch.Tensor | None = None
