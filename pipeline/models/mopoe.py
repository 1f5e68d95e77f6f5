"""Mixture of products of experts (Sutter, Daunhawer and Vogt, ICLR 2021) behind the one model
face: q(z | X) = the uniform mixture, over every non-empty subset S of the present blocks, of
the product of experts of S (with the prior, as in poe.py).

Training: each sample draws one subset of its present blocks, uniformly, and is reconstructed
from that subset's product (an unbiased estimate of the mixture ELBO's reconstruction term,
which is the average over the subsets); the KL term is that subset's. Inference: the output is
the mixture itself, each subset's decoded Gaussian weighted equally: mean = average of the
means, variance = average of (variance + mean^2) - mean^2. Ten blocks give up to 1023 subsets
(the complete case); they are decoded in chunks.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import torch

from pipeline.models.base import Model, ModelOutput
from pipeline.models.experts import BLOCKS, Experts, ExpertsConfig, product_of_experts

_PAIRS_PER_CHUNK = 65536  # (row, subset) pairs decoded at once at inference


@dataclass(frozen=True)
class MoPoEConfig(ExpertsConfig):
    pass


def all_subsets(k: int) -> torch.Tensor:
    """2^k x k booleans, every subset of k experts (the empty one first)."""
    return torch.tensor(list(itertools.product([False, True], repeat=k)), dtype=torch.bool)


def sample_subsets(present: torch.Tensor, generator=None) -> torch.Tensor:
    """One uniformly drawn non-empty subset of each row's present experts (rows with none: none)."""
    chosen = present & (torch.rand(present.shape, generator=generator) < 0.5)
    empty = ~chosen.any(1) & present.any(1)
    while empty.any():  # rejection: uniform over the non-empty subsets
        redraw = present[empty] & (torch.rand(present[empty].shape, generator=generator) < 0.5)
        chosen[empty] = redraw
        empty = ~chosen.any(1) & present.any(1)
    return chosen


class MoPoE(Model):
    name = "mopoe"
    config_class = MoPoEConfig

    def __init__(self, config: MoPoEConfig | None = None):
        super().__init__(config)
        self.experts = Experts(self.config)
        self.register_buffer("subsets", all_subsets(len(BLOCKS)), persistent=False)

    def forward(self, x: torch.Tensor) -> ModelOutput:
        mu, log_var, present = self.experts.encode(x)
        if self.training:
            z_mean, z_log_var = product_of_experts(mu, log_var, sample_subsets(present))
            mean, out_log_var = self.experts.decode(self.latent(z_mean, z_log_var))
            return ModelOutput(mean, out_log_var, z_mean, z_log_var)
        return self._mixture(mu, log_var, present)

    def _mixture(self, mu, log_var, present) -> ModelOutput:
        n = len(mu)
        # subset s is usable for row r if it lies within r's present blocks and is non-empty
        # (a row with no block at all keeps the empty subset: the prior)
        inside = ~(self.subsets.unsqueeze(0) & ~present.unsqueeze(1)).any(-1)  # N x 2^K
        nonempty = self.subsets.any(1).unsqueeze(0)
        usable = inside & (nonempty | ~present.any(1, keepdim=True))
        rows, subs = usable.nonzero(as_tuple=True)
        weight = (1.0 / usable.sum(1).to(mu.dtype))[rows]
        mean = mu.new_zeros(n, self.experts.x_mean.bias.numel())
        second = torch.zeros_like(mean)
        z_mean = mu.new_zeros(n, mu.shape[-1])
        for i in range(0, len(rows), _PAIRS_PER_CHUNK):
            r, s, w = rows[i:i + _PAIRS_PER_CHUNK], subs[i:i + _PAIRS_PER_CHUNK], weight[i:i + _PAIRS_PER_CHUNK, None]
            zm, _ = product_of_experts(mu[r], log_var[r], self.subsets[s])
            m, lv = self.experts.decode(zm)
            mean.index_add_(0, r, w * m)
            second.index_add_(0, r, w * (torch.exp(lv) + m ** 2))
            z_mean.index_add_(0, r, w * zm)
        var = (second - mean ** 2).clamp_min(self.config.variance_floor)
        return ModelOutput(mean, torch.log(var), z_mean, None)
