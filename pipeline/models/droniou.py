"""The multimodal network of Droniou, Ivaldi and Sigaud (RAS 71, 2015), as the paper's
comparison uses it (Section 4.6, Appendix B): five modalities, a param layer of 100, one class.

Per modality m (x_m its slice of the 28-vector):
  h_m = tanh(x_m W_m + b_m)                               modality autoencoder's hidden layer
  class = softmax(sum_m r_m (h_m C_m) + b_c + noise)      one class: always 1
  f_m = (class F_m) * (h_m G_m)                           gated factors
  param = softplus(sum_m s_m (f_m P_m) + b_p)             the shared layer (100)
  h'_m = tanh(((class F_m) * (param P_m^T)) G_m^T + b_m)  back down the gated path
  x'_m = tanh(h'_m W_m^T + b'_m)                          tied weights, as the original
While training, r_m and s_m are uniform random weights normalised over the modalities (the
original's trick to make each modality able to carry the code alone) and the class gets Gaussian
noise; at inference every modality weighs 1/5 and there is no noise. Missing values enter as the
-2 flag, as in the authors' reimplementation (comparison_exp/droniou.py).

The network has no output variance; ModelOutput.log_var is one learned constant per dim, fitted
by the Gaussian NLL of the (detached) residuals, so that it never pulls on the mean. The loss on
the mean is the original's: squared error summed over each modality's dims, summed over
modalities. The original trains in three phases (autoencoders, then the gated layers, then all);
our loop trains everything from the start (the third phase), since a model's loss does not see
the epoch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from pipeline import layout
from pipeline.models.base import Model, ModelConfig, ModelOutput
from pipeline.models.losses import residual_variance_nll


@dataclass(frozen=True)
class DroniouConfig(ModelConfig):
    # sizes per modality (q, v, p, s, u), chosen to match the MVAE's modality layers: by the
    # modality's width d (8 or 2 columns), 5d (40, 10) and 2.5d (20, 5)
    models: dict = field(default_factory=lambda: layout.per_modality(lambda d: 5 * d))
    factors: dict = field(default_factory=lambda: layout.per_modality(lambda d: 5 * d // 2))
    params: int = 100
    classes: int = 1
    softmax_noise: float = 1.0  # std of the class layer's training noise (the original's 1.0)
    init_std: float = 0.1  # truncated normal, as the authors' port
    variance_floor: float = 1e-4



def _param(*shape, std: float) -> nn.Parameter:
    return nn.Parameter(nn.init.trunc_normal_(torch.empty(*shape), std=std, a=-2 * std, b=2 * std))


class Droniou(Model):
    name = "droniou"
    config_class = DroniouConfig

    def __init__(self, config: DroniouConfig | None = None):
        super().__init__(config)
        c = self.config
        mods = layout.MODALITIES
        for key in ("models", "factors"):
            if set(getattr(c, key)) != set(mods):
                raise ValueError(f"{key}: expected one size per modality {list(mods)}")
        if c.params < 1 or c.classes < 1:
            raise ValueError("params and classes must be >= 1")
        std = c.init_std
        dims = {m: layout.MODALITY_DIMS[m] for m in mods}
        self.w_model = nn.ParameterList([_param(dims[m], c.models[m], std=std) for m in mods])
        self.w_class = nn.ParameterList([_param(c.models[m], c.classes, std=std) for m in mods])
        self.w_model_factor = nn.ParameterList([_param(c.models[m], c.factors[m], std=std) for m in mods])
        self.w_class_factor = nn.ParameterList([_param(c.classes, c.factors[m], std=std) for m in mods])
        self.w_factor_param = nn.ParameterList([_param(c.factors[m], c.params, std=std) for m in mods])
        self.b_model = nn.ParameterList([nn.Parameter(torch.zeros(c.models[m])) for m in mods])
        self.b_modality = nn.ParameterList([nn.Parameter(torch.zeros(dims[m])) for m in mods])
        self.b_class = nn.Parameter(torch.zeros(c.classes))
        self.b_param = nn.Parameter(torch.zeros(c.params))
        self.out_log_var = nn.Parameter(torch.zeros(layout.DIM))
        self.register_log_floor(c.variance_floor)

    def _weights(self, n: int, width: int, like: torch.Tensor) -> list:
        """Per-modality weights: random and normalised while training, 1/M at inference."""
        k = len(layout.MODALITIES)
        if not self.training:
            return [1.0 / k] * k
        r = torch.rand(k, n, width, dtype=like.dtype)
        r = r / r.sum(0, keepdim=True)
        return list(r)

    def forward(self, x: torch.Tensor) -> ModelOutput:
        c, n = self.config, len(x)
        xs = [x[:, layout.MODALITY_SLICES[m]] for m in layout.MODALITIES]
        h = [torch.tanh(xi @ w + b) for xi, w, b in zip(xs, self.w_model, self.b_model)]
        r = self._weights(n, c.classes, x)
        logits = sum(ri * (hi @ wc) for ri, hi, wc in zip(r, h, self.w_class)) + self.b_class
        if self.training and c.softmax_noise:
            logits = logits + c.softmax_noise * torch.randn_like(logits)
        cls = torch.softmax(logits, dim=1)
        f_class = [cls @ w for w in self.w_class_factor]
        factors = [fc * (hi @ w) for fc, hi, w in zip(f_class, h, self.w_model_factor)]
        s = self._weights(n, c.params, x)
        param = F.softplus(sum(si * (fi @ w) for si, fi, w in zip(s, factors, self.w_factor_param)) + self.b_param)
        outs = []
        for fc, wfp, wmf, wm, bm, bx in zip(f_class, self.w_factor_param, self.w_model_factor,
                                            self.w_model, self.b_model, self.b_modality):
            back = torch.tanh((fc * (param @ wfp.T)) @ wmf.T + bm)
            outs.append(torch.tanh(back @ wm.T + bx))
        mean = torch.cat(outs, dim=1)
        log_var = self.floored_log_var(self.out_log_var).expand_as(mean)
        return ModelOutput(mean, log_var)

    def loss(self, out: ModelOutput, target: torch.Tensor, kl_weight: float, nll_beta: float):
        """Sum over modalities of the squared error summed over the modality's dims (batch
        mean), plus the NLL that fits the constant output variance to the residuals."""
        sq = (out.mean - target) ** 2
        parts = {m: sq[:, s].sum(1).mean() for m, s in layout.MODALITY_SLICES.items()}
        recon = sum(parts.values())
        var_nll = residual_variance_nll(sq, out.log_var).mean()
        return recon + var_nll, {"recon": recon.detach(), "kl": recon.new_zeros(()),
                                 **{f"sse_{m}": v.detach() for m, v in parts.items()}}
