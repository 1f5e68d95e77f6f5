"""The paper's multimodal VAE (Appendix B and the authors' TensorFlow code).

Five modality encoders -> concatenation -> shared encoder -> 28-d latent (mean, log-variance)
-> shared decoder -> sliced into five modality decoders, each giving a mean and a
log-variance for every one of its dims. Input: the masked 28-vector (-2 = missing).

The five modality networks at one depth are computed as one block-diagonal linear layer:
the same function and the same parameters as five separate layers (off-diagonal weights are
held at zero: their gradient is masked), but one matrix product instead of five, which is what makes CPU training fast.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from pipeline import layout
from pipeline.models.base import Model, ModelConfig, ModelOutput, activation


@dataclass(frozen=True)
class MVAEConfig(ModelConfig):
    # per-modality sizes, in layout.MODALITIES order (q, v, p, s, u), as the authors': by the
    # modality's width d (8 or 2 columns), encoders 5d-2.5d (40-20, 10-5), decoders 5d-d (40-8, 10-2)
    encoder_hidden: dict = field(default_factory=lambda: layout.per_modality(lambda d: [5 * d, 5 * d // 2]))
    shared_encoder: list = field(default_factory=lambda: [100])
    latent: int = 28
    shared_decoder: list = field(default_factory=lambda: [100, 70])
    # the last shared-decoder layer is sliced into these widths, one per modality: 2.5d (20, 5)
    decoder_slices: dict = field(default_factory=lambda: layout.per_modality(lambda d: 5 * d // 2))
    decoder_hidden: dict = field(default_factory=lambda: layout.per_modality(lambda d: [5 * d, d]))
    activation: str = "relu"
    # the floor the authors add to the variance: log(exp(a) + 1e-4)
    variance_floor: float = 1e-4
    sample_latent: bool = True  # reparameterised sample while training (the authors' vae_mode)
    # "authors": uniform(+-sqrt(1 / (fan_in + fan_out))), zero biases, as the authors' code;
    # "torch": PyTorch's default Kaiming-uniform
    init: str = "authors"



class BlockLinear(nn.Module):
    """Independent linear maps from consecutive input blocks to consecutive output blocks."""

    def __init__(self, in_sizes: list[int], out_sizes: list[int], init: str):
        super().__init__()
        self.weight = nn.Parameter(torch.zeros(sum(out_sizes), sum(in_sizes)))
        self.bias = nn.Parameter(torch.zeros(sum(out_sizes)))
        mask = torch.zeros_like(self.weight)
        r = c = 0
        with torch.no_grad():
            for fi, fo in zip(in_sizes, out_sizes):
                block = torch.empty(fo, fi)
                bias = torch.zeros(fo)
                if init == "authors":
                    bound = (1.0 / (fi + fo)) ** 0.5
                    nn.init.uniform_(block, -bound, bound)
                else:  # PyTorch's nn.Linear default
                    nn.init.kaiming_uniform_(block, a=5 ** 0.5)
                    nn.init.uniform_(bias, -1 / fi ** 0.5, 1 / fi ** 0.5)
                self.weight[r:r + fo, c:c + fi] = block
                self.bias[r:r + fo] = bias
                mask[r:r + fo, c:c + fi] = 1
                r, c = r + fo, c + fi
        self.register_buffer("mask", mask)
        # off-block weights start at zero and get zero gradient, so Adam never moves them:
        # the forward pass is a plain dense product, with no mask to apply
        if len(in_sizes) > 1:
            self.weight.register_hook(lambda grad: grad * self.mask)

    def forward(self, x):
        return F.linear(x, self.weight, self.bias)


def _check_init(init: str) -> None:
    if init not in ("authors", "torch"):
        raise ValueError(f"init must be 'authors' or 'torch', not {init!r}")


class MVAE(Model):
    name = "mvae"
    config_class = MVAEConfig

    def __init__(self, config: MVAEConfig | None = None):
        super().__init__(config)
        c = self.config
        _check_init(c.init)
        act = activation(c.activation)
        mods = layout.MODALITIES
        dims = [layout.MODALITY_DIMS[m] for m in mods]
        for name in ("encoder_hidden", "decoder_hidden"):
            depths = {len(getattr(c, name)[m]) for m in mods}
            if len(depths) != 1:
                raise ValueError(f"{name}: every modality needs the same number of layers")
        if sum(c.decoder_slices[m] for m in mods) != c.shared_decoder[-1]:
            raise ValueError("decoder_slices must add up to the last shared_decoder layer")

        def block_stack(sizes_per_mod: list[list[int]]) -> nn.Sequential:
            layers: list[nn.Module] = []
            for i in range(len(sizes_per_mod[0]) - 1):
                layers += [BlockLinear([s[i] for s in sizes_per_mod], [s[i + 1] for s in sizes_per_mod], c.init), act()]
            return nn.Sequential(*layers)

        def dense_stack(sizes: list[int]) -> nn.Sequential:
            layers: list[nn.Module] = []
            for fi, fo in zip(sizes[:-1], sizes[1:]):
                layers += [BlockLinear([fi], [fo], c.init), act()]
            return nn.Sequential(*layers)

        self.encoders = block_stack([[d] + list(c.encoder_hidden[m]) for d, m in zip(dims, mods)])
        self.shared_encoder = dense_stack([sum(c.encoder_hidden[m][-1] for m in mods)] + list(c.shared_encoder))
        self.z_mean = BlockLinear([c.shared_encoder[-1]], [c.latent], c.init)
        self.z_var = BlockLinear([c.shared_encoder[-1]], [c.latent], c.init)
        self.shared_decoder = dense_stack([c.latent] + list(c.shared_decoder))
        self.decoders = block_stack([[c.decoder_slices[m]] + list(c.decoder_hidden[m]) for m in mods])
        last = [c.decoder_hidden[m][-1] for m in mods]
        self.x_mean = BlockLinear(last, dims, c.init)
        self.x_var = BlockLinear(last, dims, c.init)
        self.register_log_floor(c.variance_floor)

    def forward(self, x: torch.Tensor) -> ModelOutput:
        h = self.shared_encoder(self.encoders(x))
        z_mean, z_log_var = self.z_mean(h), self.floored_log_var(self.z_var(h))
        h = self.decoders(self.shared_decoder(self.latent(z_mean, z_log_var)))
        return ModelOutput(self.x_mean(h), self.floored_log_var(self.x_var(h)), z_mean, z_log_var)
