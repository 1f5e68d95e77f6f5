"""The one face every model has: masked 28-vector in, mean and log-variance of the complete
28-vector out (plus the latent's mean and log-variance where the model has one).

A model is a subclass of ``Model`` (an ``nn.Module``) with:
- the class attributes ``name`` (its ``model.name`` in params.yaml, and its key in
  ``pipeline.models.MODELS``) and ``config_class`` (a ModelConfig dataclass with ``to_dict`` /
  ``from_dict``, enough to rebuild it from a checkpoint); a subclass without them is a TypeError;
- ``forward(x: N x 28, -2 = missing) -> ModelOutput``;
- ``loss(out, target, kl_weight, nll_beta) -> (scalar, dict of logged parts)``, where the
  target is the complete 28-vector (a model may ignore the arguments it has no use for); the
  default is the MVAE's loss (losses.py).
Training, evaluation, prediction and control use nothing else (the latter three through
``pipeline.models.inference.NumpyModel``)."""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from dataclasses import asdict
from typing import ClassVar, NamedTuple

import torch
from torch import nn

from pipeline.models.losses import mvae_loss

ACTIVATIONS = {"relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU, "tanh": nn.Tanh}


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


class Model(nn.Module, ABC):
    """Base of every model: checks ``name`` and ``config_class`` when a subclass is defined,
    keeps the config, and holds what several models share (the latent's sample, the variance
    floor, the activation by name, the MVAE's loss). It creates no parameter and draws no
    random number, so a model's initial weights are its own layers' draws, in their order."""

    name: ClassVar[str]
    config_class: ClassVar[type]

    def __init_subclass__(cls, abstract: bool = False, **kwargs):
        super().__init_subclass__(**kwargs)
        if abstract:  # an intermediate base, never built by name
            return
        name = cls.__dict__.get("name")
        if not isinstance(name, str) or not name:
            raise TypeError(f"model class {cls.__qualname__} needs its own class attribute `name`, a non-empty "
                            f"string (its model.name in params.yaml), got {name!r}")
        config_class = cls.__dict__.get("config_class")
        if not (isinstance(config_class, type) and issubclass(config_class, ModelConfig)
                and dataclasses.is_dataclass(config_class)):
            raise TypeError(f"model class {cls.__qualname__} needs its own class attribute `config_class`, a "
                            f"ModelConfig dataclass, got {config_class!r}")

    def __init__(self, config=None):
        super().__init__()
        self.config = config if config is not None else self.config_class()

    @abstractmethod
    def forward(self, x: torch.Tensor) -> ModelOutput:
        ...

    def loss(self, out: ModelOutput, target: torch.Tensor, kl_weight: float, nll_beta: float):
        """(total, parts for logging): what the training loop minimises; the MVAE's by default."""
        return mvae_loss(out, target, kl_weight, nll_beta)

    def latent(self, z_mean: torch.Tensor, z_log_var: torch.Tensor) -> torch.Tensor:
        """z: the reparameterised sample while training with ``config.sample_latent`` (the
        authors' vae_mode), else the mean."""
        if self.training and self.config.sample_latent:
            return z_mean + torch.randn_like(z_mean) * torch.exp(0.5 * z_log_var)
        return z_mean

    def register_log_floor(self, variance_floor: float) -> None:
        """The buffer ``log_floor`` = log(variance_floor), for floored_log_var."""
        self.register_buffer("log_floor", torch.log(torch.tensor(variance_floor)))

    def floored_log_var(self, a: torch.Tensor) -> torch.Tensor:
        """log(exp(a) + floor): the floor the authors add to the variance."""
        return torch.logaddexp(a, self.log_floor)


def activation(name: str) -> type[nn.Module]:
    """The activation layer class of a config's ``activation``; an unknown name is a ValueError."""
    if name not in ACTIVATIONS:
        raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, not {name!r}")
    return ACTIVATIONS[name]
