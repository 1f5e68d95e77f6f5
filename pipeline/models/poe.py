"""Product-of-experts MVAE (Wu and Goodman, NeurIPS 2018) behind the one model face.

q(z | present blocks) = N(0, I) x prod over present blocks of N(mu_b, var_b): precisions add,
a missing block contributes no expert (see experts.py). One decoder per modality reconstructs
the complete 28-vector from z. Trained like the MVAE, on the four cases (the target is always
the complete vector), so the sub-sampled ELBO of Wu and Goodman is replaced by the paper's
augmentation, which gives the same thing: the decoders learn from every subset of experts the
cases contain. Loss: the MVAE's (per-modality NLL / D_m + KL weight x KL of the joint posterior).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from pipeline.models.base import Model, ModelOutput
from pipeline.models.experts import Experts, ExpertsConfig, product_of_experts


@dataclass(frozen=True)
class PoEConfig(ExpertsConfig):
    pass


class PoE(Model):
    name = "poe"
    config_class = PoEConfig

    def __init__(self, config: PoEConfig | None = None):
        super().__init__(config)
        self.experts = Experts(self.config)

    def forward(self, x: torch.Tensor) -> ModelOutput:
        mu, log_var, present = self.experts.encode(x)
        z_mean, z_log_var = product_of_experts(mu, log_var, present)
        mean, out_log_var = self.experts.decode(self.latent(z_mean, z_log_var))
        return ModelOutput(mean, out_log_var, z_mean, z_log_var)
