"""PoE and MoPoE: a missing block contributes no expert, and the product is the formula's."""

import itertools

import pytest
import torch

from pipeline import layout
from pipeline.models import build_model
from pipeline.models.experts import BLOCKS, block_presence, product_of_experts
from pipeline.models.mopoe import all_subsets, sample_subsets


def rows(n=12, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.rand(n, layout.DIM, generator=g) * 2 - 1


def mask(x, blocks):
    return torch.tensor(layout.apply_mask(x.numpy(), layout.mask_of(blocks)))


def test_presence_comes_from_the_flags_per_sample():
    x = rows(2)
    x[0, layout.BLOCKS["q_t"].slice] = -2.0
    x[1, layout.BLOCKS["s_prev"].slice] = -2.0
    present = block_presence(x)
    names = [b.name for b in BLOCKS]
    assert present.shape == (2, 10)
    assert not present[0, names.index("q_t")] and present[0].sum() == 9
    assert not present[1, names.index("s_prev")] and present[1].sum() == 9


@pytest.mark.parametrize("name", ["poe", "mopoe"])
@pytest.mark.parametrize("present", [["v_t", "v_prev"], ["q_prev", "v_t", "v_prev"],
                                     ["q_prev", "v_prev", "p_prev", "s_prev", "u_prev"]])
def test_a_missing_block_changes_nothing(name, present):
    """Its values are never read: any values in a missing block's columns, flagged by -2 in at
    least one column, give the same output as the flags."""
    model = build_model({"name": name}, seed=0).eval()
    x = mask(rows(), present)
    other = x.clone()
    missing = [b for b in BLOCKS if b.name not in present]
    for b in missing:  # garbage in all but the first column, which keeps the flag
        other[:, b.start + 1:b.stop] = torch.randn(len(x), b.stop - b.start - 1) * 100
    with torch.no_grad():
        a, b_ = model(x), model(other)
    assert torch.equal(a.mean, b_.mean) and torch.equal(a.log_var, b_.log_var)


def test_poe_of_one_expert_and_the_prior_is_the_formula():
    mu = torch.tensor([[[0.5, -2.0], [9.0, 9.0]]])  # 1 row, 2 experts, latent 2
    log_var = torch.log(torch.tensor([[[0.25, 4.0], [0.01, 0.01]]]))
    use = torch.tensor([[True, False]])
    mean, lv = product_of_experts(mu, log_var, use)
    # prior N(0, 1) x N(mu, s2): precision 1 + 1/s2, mean (mu/s2) / (1 + 1/s2)
    s2 = torch.tensor([0.25, 4.0])
    assert torch.allclose(lv.exp()[0], 1 / (1 + 1 / s2))
    assert torch.allclose(mean[0], torch.tensor([0.5, -2.0]) / s2 / (1 + 1 / s2))


def test_poe_of_no_expert_is_the_prior():
    mean, lv = product_of_experts(torch.randn(3, 10, 4), torch.randn(3, 10, 4), torch.zeros(3, 10, dtype=torch.bool))
    assert torch.equal(mean, torch.zeros(3, 4)) and torch.equal(lv, torch.zeros(3, 4))


def test_poe_model_latent_is_the_product_of_its_present_experts():
    model = build_model({"name": "poe"}, seed=0).eval()
    x = mask(rows(4), ["v_t"])
    with torch.no_grad():
        mu, log_var, present = model.experts.encode(x)
        out = model(x)
    k = [b.name for b in BLOCKS].index("v_t")
    assert present.sum(1).tolist() == [1, 1, 1, 1] and present[:, k].all()
    prec = 1 + torch.exp(-log_var[:, k])
    assert torch.allclose(out.z_log_var, -torch.log(prec), atol=1e-6)
    assert torch.allclose(out.z_mean, torch.exp(-log_var[:, k]) * mu[:, k] / prec, atol=1e-6)


def test_mopoe_mixture_is_the_average_over_the_subsets_of_the_present_blocks():
    model = build_model({"name": "mopoe"}, seed=0).eval()
    x = mask(rows(3), ["q_prev", "v_t", "v_prev"])
    names = [b.name for b in BLOCKS]
    with torch.no_grad():
        out = model(x)
        mu, log_var, present = model.experts.encode(x)
        means = []
        for r in range(1, 4):
            for subset in itertools.combinations(["q_prev", "v_t", "v_prev"], r):
                use = torch.zeros(3, 10, dtype=torch.bool)
                use[:, [names.index(s) for s in subset]] = True
                z, _ = product_of_experts(mu, log_var, use)
                means.append(model.experts.decode(z)[0])
    assert len(means) == 7
    assert torch.allclose(out.mean, torch.stack(means).mean(0), atol=1e-5)


def test_mopoe_samples_uniform_nonempty_subsets_of_the_present_blocks():
    torch.manual_seed(0)
    present = torch.zeros(30000, 10, dtype=torch.bool)
    present[:, [2, 3]] = True
    chosen = sample_subsets(present)
    assert not (chosen & ~present).any() and chosen.any(1).all()
    counts = torch.unique(chosen[:, 2].long() + 2 * chosen[:, 3].long(), return_counts=True)[1].float()
    assert torch.allclose(counts / counts.sum(), torch.full((3,), 1 / 3), atol=0.02)
    assert all_subsets(10).shape == (1024, 10) and not all_subsets(10)[0].any()
