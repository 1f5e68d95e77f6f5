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
from pipeline.models.base import ModelConfig, ModelOutput
from pipeline.models.losses import mvae_loss
from pipeline.models.mvae import ACTIVATIONS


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


class VAE(nn.Module):
    name = "vae"

    def __init__(self, config: VAEConfig | None = None):
        super().__init__()
        self.config = c = config or VAEConfig()
        if c.activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, not {c.activation!r}")
        if not c.encoder or not c.decoder or c.latent < 1:
            raise ValueError("encoder and decoder need at least one layer, latent at least one unit")
        act = ACTIVATIONS[c.activation]
        self.encoder = mlp([layout.DIM, *c.encoder], act)
        self.z_mean = nn.Linear(c.encoder[-1], c.latent)
        self.z_var = nn.Linear(c.encoder[-1], c.latent)
        self.decoder = mlp([c.latent, *c.decoder], act)
        self.x_mean = nn.Linear(c.decoder[-1], layout.DIM)
        self.x_var = nn.Linear(c.decoder[-1], layout.DIM)
        self.register_buffer("log_floor", torch.log(torch.tensor(c.variance_floor)))

    def forward(self, x: torch.Tensor) -> ModelOutput:
        h = self.encoder(x)
        z_mean = self.z_mean(h)
        z_log_var = torch.logaddexp(self.z_var(h), self.log_floor)
        z = z_mean
        if self.training and self.config.sample_latent:
            z = z_mean + torch.randn_like(z_mean) * torch.exp(0.5 * z_log_var)
        h = self.decoder(z)
        return ModelOutput(self.x_mean(h), torch.logaddexp(self.x_var(h), self.log_floor), z_mean, z_log_var)

    def loss(self, out: ModelOutput, target: torch.Tensor, kl_weight: float, nll_beta: float):
        return mvae_loss(out, target, kl_weight, nll_beta)
