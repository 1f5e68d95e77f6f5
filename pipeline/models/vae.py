"""The vanilla VAE of the paper's comparison (Section 4.6 and Appendix B): one dense network
over the whole 28-vector, 28-100-100, a 28-d latent (mean, log-variance), 100-100, and a mean
and a log-variance for each of the 28 outputs.

No modality structure: this is what the MVAE is compared against. Appendix B writes ReLU on
the output layers; a ReLU mean could not reach the negative half of the [-1, 1] range, and the
authors' code (vanilla_vae.py) has linear outputs, so the outputs are linear here too. The loss
is the MVAE's (per-modality NLL / D_m + KL weight x KL), so that only the architecture and the
training data differ between the two.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch import nn

from pipeline import layout
from pipeline.models.base import Model, ModelConfig, ModelOutput, activation


@dataclass(frozen=True)
class VAEConfig(ModelConfig):
    encoder: list = field(default_factory=lambda: [100, 100])
    latent: int = 28
    decoder: list = field(default_factory=lambda: [100, 100])
    activation: str = "relu"  # Appendix B; the authors' code: softplus
    variance_floor: float = 1e-4  # as the MVAE: log(exp(a) + floor)
    sample_latent: bool = True  # reparameterised sample while training



def mlp(sizes: list[int], act) -> nn.Sequential:
    layers: list[nn.Module] = []
    for fi, fo in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(fi, fo), act()]
    return nn.Sequential(*layers)


class VAE(Model):
    name = "vae"
    config_class = VAEConfig

    def __init__(self, config: VAEConfig | None = None):
        super().__init__(config)
        c = self.config
        act = activation(c.activation)
        if not c.encoder or not c.decoder or c.latent < 1:
            raise ValueError("encoder and decoder need at least one layer, latent at least one unit")
        self.encoder = mlp([layout.DIM, *c.encoder], act)
        self.z_mean = nn.Linear(c.encoder[-1], c.latent)
        self.z_var = nn.Linear(c.encoder[-1], c.latent)
        self.decoder = mlp([c.latent, *c.decoder], act)
        self.x_mean = nn.Linear(c.decoder[-1], layout.DIM)
        self.x_var = nn.Linear(c.decoder[-1], layout.DIM)
        self.register_log_floor(c.variance_floor)

    def forward(self, x: torch.Tensor) -> ModelOutput:
        h = self.encoder(x)
        z_mean = self.z_mean(h)
        z_log_var = self.floored_log_var(self.z_var(h))
        h = self.decoder(self.latent(z_mean, z_log_var))
        return ModelOutput(self.x_mean(h), self.floored_log_var(self.x_var(h)), z_mean, z_log_var)
