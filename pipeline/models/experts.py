"""What the product-of-experts models (poe.py, mopoe.py) share: one Gaussian expert per block,
the product of experts, and one decoder per modality.

The expert's unit is the block (q_t, q_prev, ... u_prev: ten of them), not the modality: the
paper's cases give half a modality (previous_only has q_prev but not q_t), and a block is always
entirely present or entirely missing. Presence comes from the -2 flags, per sample; a missing
block's values are replaced by 0 before its encoder sees them and its expert is left out of the
product by selection (not by a multiplication by 0), so that nothing of it reaches the output.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from pipeline import layout
from pipeline.layout import MISSING
from pipeline.models.base import ModelConfig, activation
from pipeline.models.mvae import BlockLinear

BLOCKS = tuple(layout.BLOCKS.values())  # column order


@dataclass(frozen=True)
class ExpertsConfig(ModelConfig):
    # hidden sizes of each block's encoder, by signal (q_t and q_prev share the sizes, not weights):
    # the MVAE's, by the modality's width d (8 or 2 columns): 5d-2.5d (40-20, 10-5)
    encoder_hidden: dict = field(default_factory=lambda: layout.per_modality(lambda d: [5 * d, 5 * d // 2]))
    latent: int = 28
    # one decoder per modality (q, v, p, s, u), each from the whole latent: 64-40 for the wide
    # modalities (q, v, u), 32-10 for the narrow ones (p, s)
    decoder_hidden: dict = field(default_factory=lambda: layout.per_modality(
        lambda d: [64, 5 * d] if d > 2 else [32, 5 * d]))
    activation: str = "elu"
    variance_floor: float = 1e-4
    sample_latent: bool = False  # reparameterised sample of the joint posterior while training



def _membership() -> torch.Tensor:
    """28 x 10: column c belongs to block b."""
    m = torch.zeros(layout.DIM, len(BLOCKS))
    for i, b in enumerate(BLOCKS):
        m[b.slice, i] = 1.0
    return m


def block_presence(x: torch.Tensor, membership: torch.Tensor | None = None) -> torch.Tensor:
    """N x 10 booleans: which blocks a row has (all of a block's columns differ from -2)."""
    membership = _membership() if membership is None else membership
    return ((x == MISSING).to(x.dtype) @ membership) == 0


def product_of_experts(mu: torch.Tensor, log_var: torch.Tensor, use: torch.Tensor):
    """The prior N(0, I) times the experts ``use`` (N x K bool) of mu, log_var (N x K x L):
    precisions add, the mean is the precision-weighted mean. Returns (mean, log_var), N x L."""
    use = use.unsqueeze(-1)
    precision = torch.where(use, torch.exp(-log_var), torch.zeros_like(log_var))
    weighted = torch.where(use, precision * mu, torch.zeros_like(mu))
    total = 1.0 + precision.sum(1)  # the prior's precision is 1 and its mean 0
    return weighted.sum(1) / total, -torch.log(total)


class Experts(nn.Module):
    """Block encoders -> (mu, log_var) per block, and per-modality decoders from z."""

    def __init__(self, c: ExpertsConfig):
        super().__init__()
        act = activation(c.activation)
        for key in ("encoder_hidden", "decoder_hidden"):
            sizes = getattr(c, key)
            if set(sizes) != set(layout.MODALITIES) or len({len(v) for v in sizes.values()}) != 1:
                raise ValueError(f"{key}: one list per modality {list(layout.MODALITIES)}, all of one depth")
        self.latent = c.latent
        enc = [[b.stop - b.start, *c.encoder_hidden[b.signal]] for b in BLOCKS]
        layers: list[nn.Module] = []
        for i in range(len(enc[0]) - 1):
            layers += [BlockLinear([e[i] for e in enc], [e[i + 1] for e in enc], "torch"), act()]
        self.encoders = nn.Sequential(*layers)
        self.heads = BlockLinear([e[-1] for e in enc], [2 * c.latent] * len(BLOCKS), "torch")
        mods = layout.MODALITIES
        dec = [list(c.decoder_hidden[m]) for m in mods]
        layers = [nn.Linear(c.latent, sum(d[0] for d in dec)), act()]  # each decoder sees all of z
        for i in range(len(dec[0]) - 1):
            layers += [BlockLinear([d[i] for d in dec], [d[i + 1] for d in dec], "torch"), act()]
        self.decoders = nn.Sequential(*layers)
        dims = [layout.MODALITY_DIMS[m] for m in mods]
        self.x_mean = BlockLinear([d[-1] for d in dec], dims, "torch")
        self.x_var = BlockLinear([d[-1] for d in dec], dims, "torch")
        self.register_buffer("log_floor", torch.log(torch.tensor(c.variance_floor)))
        self.register_buffer("membership", _membership(), persistent=False)

    def encode(self, x: torch.Tensor):
        """(mu, log_var) N x 10 x L and presence N x 10."""
        present = block_presence(x, self.membership)
        cols = (present.to(x.dtype) @ self.membership.T) > 0
        h = self.heads(self.encoders(torch.where(cols, x, torch.zeros_like(x))))
        h = h.view(len(x), len(BLOCKS), 2, self.latent)
        return h[:, :, 0], self._log_var(h[:, :, 1]), present

    def _log_var(self, a):
        # log(exp(a) + floor), as the MVAE's, written with softplus (cheaper than logaddexp here)
        return F.softplus(a - self.log_floor) + self.log_floor

    def decode(self, z: torch.Tensor):
        h = self.decoders(z)
        return self.x_mean(h), self._log_var(self.x_var(h))
