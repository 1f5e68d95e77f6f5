import math

import pytest
import torch

from pipeline import layout
from pipeline.models.base import ModelOutput
from pipeline.models.losses import gaussian_nll, kl_standard_normal, mvae_loss


def test_gaussian_nll_matches_the_formula():
    # -log N(1; 0, e) = 0.5 * (1 / e + 1 + log(2 pi))
    v = gaussian_nll(torch.tensor(0.0), torch.tensor(1.0), torch.tensor(1.0))
    assert v.item() == pytest.approx(0.5 * (math.exp(-1) + 1 + math.log(2 * math.pi)))


def test_mvae_loss_against_a_value_computed_by_hand():
    # one row; mean 0 everywhere, log-variance 0 (variance 1); target 0 except touch = 1
    target = torch.zeros(1, 28)
    target[0, 16] = 1.0  # p_t
    out = ModelOutput(torch.zeros(1, 28), torch.zeros(1, 28), torch.tensor([[1.0, 0.0]]), torch.zeros(1, 2))
    c = 0.5 * math.log(2 * math.pi)  # NLL of an exact hit with unit variance
    # per modality: sum over dims / D_m. q, v, u: 8c/8 = c; s: 2c/2 = c; p: (2c + 0.5)/2
    recon = 4 * c + (2 * c + 0.5) / 2
    kl = 0.5 * 1.0  # KL(N((1, 0), I) || N(0, I)) = 0.5 * |mu|^2
    total, parts = mvae_loss(out, target, kl_weight=0.25)
    assert parts["recon"].item() == pytest.approx(recon)
    assert parts["kl"].item() == pytest.approx(kl)
    assert total.item() == pytest.approx(recon + 0.25 * kl)
    assert parts["nll_p"].item() == pytest.approx((2 * c + 0.5) / 2)


def test_beta_nll_weights_by_the_variance_but_not_its_gradient():
    target = torch.ones(4, 28)
    log_var = torch.full((4, 28), math.log(4.0), requires_grad=True)
    mean = torch.zeros(4, 28, requires_grad=True)
    out = ModelOutput(mean, log_var)
    plain, _ = mvae_loss(out, target, 0.0, nll_beta=0.0)
    weighted, _ = mvae_loss(out, target, 0.0, nll_beta=1.0)
    assert weighted.item() == pytest.approx(4.0 * plain.item(), rel=1e-5)
    (g_plain,) = torch.autograd.grad(plain, mean)
    (g_beta,) = torch.autograd.grad(weighted, mean)
    # with beta = 1 the mean's gradient is that of a squared error: variance-free
    assert torch.allclose(g_beta, 4.0 * g_plain)


def test_kl_is_zero_at_the_prior():
    assert kl_standard_normal(torch.zeros(3, 28), torch.zeros(3, 28)).item() == pytest.approx(0.0)


def test_every_modality_has_a_part():
    out = ModelOutput(torch.zeros(2, 28), torch.zeros(2, 28))
    _, parts = mvae_loss(out, torch.zeros(2, 28), 0.0)
    assert {k for k in parts if k.startswith("nll_")} == {f"nll_{m}" for m in layout.MODALITIES}
