"""The one face every model has: masked 28-vector in, mean and log-variance of the complete
28-vector out (plus the latent's mean and log-variance where the model has one).

A model is an ``nn.Module`` with:
- ``name`` (its key in ``pipeline.models.MODELS``) and ``config`` (a dataclass with
  ``to_dict`` / ``from_dict``, enough to rebuild it from a checkpoint);
- ``forward(x: N x 28, -2 = missing) -> ModelOutput``;
- ``loss(out, target, kl_weight, nll_beta) -> (scalar, dict of logged parts)``, where the
  target is the complete 28-vector (a model may ignore the arguments it has no use for).
Training, evaluation, prediction and control use nothing else."""

from __future__ import annotations

from dataclasses import asdict
from typing import NamedTuple

import torch


class ModelConfig:
    """Mixin for a model's config dataclass: a plain dict for checkpoints, and back."""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict):
        return cls(**d)


class ModelOutput(NamedTuple):
    mean: torch.Tensor  # N x 28
    log_var: torch.Tensor  # N x 28
    z_mean: torch.Tensor | None = None
    z_log_var: torch.Tensor | None = None
