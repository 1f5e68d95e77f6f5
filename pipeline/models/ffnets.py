"""Independent forward and inverse models (the paper's Section 4.6, Appendix B; the authors'
ff_forward_model.py, ff_inverse_model.py, test_ff_fm_im.py), behind the one model face.

- forward net: q_prev v_prev p_prev s_prev u_prev (14) -> 14 tanh -> q_t v_t p_t s_t (10, linear)
- inverse net: q v p s at t and t-1 (20) -> 100 tanh -> 100 tanh -> the motor command(s)
  (linear). The paper's table scores u_t; the authors' inverse net predicts u_prev, the command
  that took the arm from t-1 to t, which is what the forward net needs in the imitation chain.
  By default the inverse net predicts both (8 outputs): u_t is scored, u_prev feeds the chain.

One forward pass serves every case, so evaluation never asks which case it holds:
1. missing inputs are filled: with the -2 flag itself ("flag", what the authors' test code
   feeds), or with the training mean ("mean");
2. the inverse net gives u_t and u_prev from the 20 sensory inputs;
3. the forward net gives q_t v_t p_t s_t from the t-1 blocks, its u_prev the observed one where
   present, else the inverse net's (the paper's imitation chain: inverse feeds forward).
So previous_only reduces to the forward net, vision_only to the inverse net, imitation to the
chain. Output: q_t v_t p_t s_t from the forward net, u_t and u_prev from the inverse net, the
other t-1 blocks echoed where present (variance at the floor) and else the training mean with
variance ``fill_variance``. The networks' own variances are one learned constant per dim,
fitted by the Gaussian NLL of the detached residuals; the training mean is a learned constant
fitted by MSE to the targets. Neither pulls on the networks, which minimise plain MSE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch
from torch import nn

from pipeline import layout
from pipeline.layout import MISSING
from pipeline.models.base import Model, ModelConfig, ModelOutput
from pipeline.models.losses import residual_variance_nll

FORWARD_IN = ("q_prev", "v_prev", "p_prev", "s_prev", "u_prev")
FORWARD_OUT = ("q_t", "v_t", "p_t", "s_t")
INVERSE_IN = ("q_t", "q_prev", "v_t", "v_prev", "p_t", "p_prev", "s_t", "s_prev")


@dataclass(frozen=True)
class FFNetsConfig(ModelConfig):
    forward_hidden: list = field(default_factory=lambda: [14])
    inverse_hidden: list = field(default_factory=lambda: [100, 100])
    inverse_targets: list = field(default_factory=lambda: ["u_t", "u_prev"])
    missing_inputs: str = "flag"  # "flag": feed -2 as the authors did; "mean": the training mean
    fill_variance: float = 1.0  # variance of outputs neither net predicts (the training mean)
    variance_floor: float = 1e-4



def tanh_mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (fi, fo) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(fi, fo))
        if i < len(sizes) - 2:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


def _idx(blocks) -> torch.Tensor:
    return torch.tensor(layout.columns_of(blocks), dtype=torch.long)


class FFNets(Model):
    name = "ffnets"
    config_class = FFNetsConfig

    def __init__(self, config: FFNetsConfig | None = None):
        super().__init__(config)
        c = self.config
        if c.missing_inputs not in ("flag", "mean"):
            raise ValueError(f"missing_inputs must be 'flag' or 'mean', not {c.missing_inputs!r}")
        if "u_t" not in c.inverse_targets or not set(c.inverse_targets) <= {"u_t", "u_prev"}:
            raise ValueError("inverse_targets: u_t, optionally u_prev")
        if c.fill_variance <= 0:
            raise ValueError("fill_variance must be > 0")
        # inverse targets in column order (u_t before u_prev), whatever order the params list
        self.inverse_blocks = tuple(b for b in ("u_t", "u_prev") if b in c.inverse_targets)
        self.register_buffer("f_in", _idx(FORWARD_IN), persistent=False)
        self.register_buffer("f_out", _idx(FORWARD_OUT), persistent=False)
        self.register_buffer("i_in", _idx(INVERSE_IN), persistent=False)
        self.register_buffer("i_out", _idx(self.inverse_blocks), persistent=False)
        self.register_buffer("u_prev", _idx(["u_prev"]), persistent=False)
        self.forward_net = tanh_mlp([len(self.f_in), *c.forward_hidden, len(self.f_out)])
        self.inverse_net = tanh_mlp([len(self.i_in), *c.inverse_hidden, len(self.i_out)])
        self.data_mean = nn.Parameter(torch.zeros(layout.DIM))
        self.net_log_var = nn.Parameter(torch.zeros(layout.DIM))
        net = torch.zeros(layout.DIM, dtype=torch.bool)
        net[self.f_out] = True
        net[self.i_out] = True
        self.register_buffer("net_cols", net, persistent=False)
        self.log_floor = math.log(c.variance_floor)
        self.log_fill = math.log(c.fill_variance)

    def forward(self, x: torch.Tensor) -> ModelOutput:
        present = x != MISSING
        mean_fill = self.data_mean.detach().expand_as(x)
        filled = x if self.config.missing_inputs == "flag" else torch.where(present, x, mean_fill)
        u_hat = self.inverse_net(filled[:, self.i_in])
        fwd_in = filled.clone()
        if "u_prev" in self.inverse_blocks:
            u_prev_hat = u_hat[:, -len(self.u_prev):]
            fwd_in[:, self.u_prev] = torch.where(present[:, self.u_prev], x[:, self.u_prev], u_prev_hat)
        # columns: echo where present, else the training mean; then the nets' outputs on top
        mean = torch.where(present, x, mean_fill)
        mean = mean.index_copy(1, self.f_out, self.forward_net(fwd_in[:, self.f_in]))
        mean = mean.index_copy(1, self.i_out, u_hat)
        log_var = torch.where(present, torch.full_like(x, self.log_floor), torch.full_like(x, self.log_fill))
        log_var = torch.where(self.net_cols, torch.logaddexp(self.net_log_var, torch.tensor(self.log_floor)), log_var)
        return ModelOutput(mean, log_var)

    def loss(self, out: ModelOutput, target: torch.Tensor, kl_weight: float, nll_beta: float):
        """MSE of the forward net + MSE of the inverse net (the authors' two losses), plus the
        two constants' fits (disjoint parameters: they do not touch the networks)."""
        sq = (out.mean - target) ** 2
        fwd, inv = sq[:, self.f_out].mean(), sq[:, self.i_out].mean()
        var_nll = residual_variance_nll(sq, out.log_var)[:, self.net_cols].mean()
        mean_fit = ((self.data_mean - target) ** 2).mean()
        recon = fwd + inv
        return recon + var_nll + mean_fit, {"recon": recon.detach(), "kl": recon.new_zeros(()),
                                            "mse_forward": fwd.detach(), "mse_inverse": inv.detach()}
