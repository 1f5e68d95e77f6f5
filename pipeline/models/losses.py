"""The MVAE's loss: per-modality Gaussian NLL of the complete target, weighted by 1/D_m and
summed, plus a KL weight times KL(q(z|x) || N(0, I)). Averaged over the batch. And the fit
of a learned output variance to detached residuals, for the models trained on squared error."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch

from pipeline import layout

if TYPE_CHECKING:  # base.py imports this module
    from pipeline.models.base import ModelOutput


def gaussian_nll(mean, log_var, target):
    """Elementwise -log N(target; mean, exp(log_var))."""
    return 0.5 * ((target - mean) ** 2 * torch.exp(-log_var) + log_var + math.log(2 * math.pi))


def modality_nll(out: ModelOutput, target: torch.Tensor, nll_beta: float = 0.0) -> dict[str, torch.Tensor]:
    """Batch mean of sum_dims NLL / D_m, per modality.

    ``nll_beta`` > 0 is the beta-NLL of Seitzer et al. (ICLR 2022): each element's NLL is
    weighted by stop_gradient(variance ** beta). At 0 it is the plain NLL of the paper; at 1
    the mean gets the gradient of the squared error, so that the model cannot buy down the
    loss of hard samples by inflating their variance instead of fitting them."""
    nll = gaussian_nll(out.mean, out.log_var, target)
    if nll_beta:
        nll = nll * torch.exp(nll_beta * out.log_var.detach())
    return {m: nll[:, s].sum(1).mean() / layout.MODALITY_DIMS[m]
            for m, s in layout.MODALITY_SLICES.items()}


def kl_standard_normal(z_mean, z_log_var):
    """Batch mean of KL(N(mean, exp(log_var)) || N(0, I)), summed over latent dims."""
    return (-0.5 * (1 + z_log_var - z_mean ** 2 - torch.exp(z_log_var)).sum(1)).mean()


def mvae_loss(out: ModelOutput, target: torch.Tensor, kl_weight: float, nll_beta: float = 0.0):
    """Total loss and its parts (for logging)."""
    parts = modality_nll(out, target, nll_beta)
    recon = sum(parts.values())
    kl = kl_standard_normal(out.z_mean, out.z_log_var) if out.z_mean is not None else recon.new_zeros(())
    total = recon + kl_weight * kl if kl_weight else recon
    return total, {"recon": recon.detach(), "kl": kl.detach(), **{f"nll_{m}": v.detach() for m, v in parts.items()}}


def residual_variance_nll(sq: torch.Tensor, log_var: torch.Tensor) -> torch.Tensor:
    """Elementwise Gaussian NLL (without its constant) of the squared residuals ``sq``, detached:
    it fits ``log_var`` to the residuals and never pulls on the mean."""
    return 0.5 * (sq.detach() * torch.exp(-log_var) + log_var)
