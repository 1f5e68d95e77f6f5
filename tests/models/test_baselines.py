"""Every comparison model behind the one face: shapes, finite variances, a loss that falls,
a checkpoint that loads with weights_only."""

import math

import numpy as np
import pytest
import torch

from pipeline import layout
from pipeline.models import MODELS, build_model, load_checkpoint, save_checkpoint
from pipeline.models.base import ModelOutput

BASELINES = ["vae", "droniou", "ffnets", "poe", "mopoe"]
CASES = {"complete": ["q_t", "q_prev", "v_t", "v_prev", "p_t", "p_prev", "s_t", "s_prev", "u_t", "u_prev"],
         "previous_only": ["q_prev", "v_prev", "p_prev", "s_prev", "u_prev"],
         "imitation": ["q_prev", "v_t", "v_prev"], "vision_only": ["v_t", "v_prev"]}


def batch(n=64, seed=0):
    """Complete targets with a little structure, inputs masked by the four cases in turn."""
    g = np.random.default_rng(seed)
    base = g.uniform(-1, 1, (n, 4))
    y = np.tanh(np.concatenate([base @ g.normal(size=(4, 28)) * 0.5], axis=1)).astype(np.float32)
    masks = [layout.mask_of(CASES[c]) for c in CASES]
    x = np.stack([layout.apply_mask(y[i], masks[i % 4]) for i in range(n)])
    return torch.tensor(x), torch.tensor(y)


@pytest.mark.parametrize("name", BASELINES)
def test_registered_with_its_name(name):
    cls = MODELS[name]
    assert cls.name == name and isinstance(cls(), cls) and isinstance(cls().config, cls.config_class)


@pytest.mark.parametrize("name", BASELINES)
def test_output_is_the_complete_vector_with_finite_variance(name):
    model = build_model({"name": name}, seed=0)
    x, _ = batch()
    for mode in (model.train, model.eval):
        mode()
        with torch.no_grad():
            out = model(x)
        assert isinstance(out, ModelOutput)
        assert out.mean.shape == (64, layout.DIM) and out.log_var.shape == (64, layout.DIM)
        assert torch.isfinite(out.mean).all() and torch.isfinite(out.log_var).all()


@pytest.mark.parametrize("name", BASELINES)
def test_loss_is_finite_and_falls(name):
    torch.manual_seed(0)
    model = build_model({"name": name}, seed=0)
    x, y = batch()
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    losses = []
    model.train()
    for _ in range(40):
        loss, parts = model.loss(model(x), y, 0.0, 1.0)
        assert math.isfinite(loss.item()) and {"recon", "kl"} <= set(parts)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert np.mean(losses[-5:]) < np.mean(losses[:5])


@pytest.mark.parametrize("name", BASELINES)
def test_checkpoint_round_trip(tmp_path, name):
    extra = {"missing_inputs": "mean"} if name == "ffnets" else {}
    model = build_model({"name": name, **extra}, seed=3).eval()
    save_checkpoint(tmp_path / "m.pt", model, {"seed": 3})
    payload = torch.load(tmp_path / "m.pt", map_location="cpu", weights_only=True)
    assert payload["model"] == name
    loaded, _ = load_checkpoint(tmp_path / "m.pt")
    x, _ = batch(16)
    with torch.no_grad():
        a, b = model(x), loaded(x)
    assert type(loaded) is type(model) and loaded.config == model.config
    assert torch.allclose(a.mean, b.mean) and torch.allclose(a.log_var, b.log_var)


def test_vae_has_the_papers_layer_sizes():
    model = build_model({"name": "vae"}, seed=0)
    sizes = [(m.in_features, m.out_features) for m in model.modules() if isinstance(m, torch.nn.Linear)]
    assert sizes == [(28, 100), (100, 100), (100, 28), (100, 28), (28, 100), (100, 100), (100, 28), (100, 28)]


def test_ffnets_sizes_and_the_cases_each_net_serves():
    model = build_model({"name": "ffnets"}, seed=0).eval()
    fwd = [(m.in_features, m.out_features) for m in model.forward_net if isinstance(m, torch.nn.Linear)]
    inv = [(m.in_features, m.out_features) for m in model.inverse_net if isinstance(m, torch.nn.Linear)]
    assert fwd == [(14, 14), (14, 10)] and inv == [(20, 100), (100, 100), (100, 8)]
    x, y = batch(8)
    prev = torch.tensor(layout.apply_mask(y.numpy(), layout.mask_of(CASES["previous_only"])))
    t_cols = layout.columns_of(["q_t", "v_t", "p_t", "s_t"])
    prev_cols = layout.columns_of(["q_prev", "v_prev", "p_prev", "s_prev", "u_prev"])
    with torch.no_grad():
        out = model(prev)
        direct = model.forward_net(y[:, prev_cols])
    # previous_only: the t part is the forward net on the observed t-1 blocks
    assert torch.allclose(out.mean[:, t_cols], direct, atol=1e-6)
    # vision_only: u_t is the inverse net on the flags and vision, whatever u_t's own input was
    vis = torch.tensor(layout.apply_mask(y.numpy(), layout.mask_of(CASES["vision_only"])))
    with torch.no_grad():
        u = model(vis).mean[:, layout.columns_of(["u_t"])]
        expected = model.inverse_net(vis[:, layout.columns_of(["q", "v", "p", "s"])])[:, :4]
    assert torch.allclose(u, expected, atol=1e-6)


def test_ffnets_imitation_feeds_the_inverse_model_into_the_forward_model():
    model = build_model({"name": "ffnets"}, seed=0).eval()
    _, y = batch(8)
    imi = torch.tensor(layout.apply_mask(y.numpy(), layout.mask_of(CASES["imitation"])))
    with torch.no_grad():
        out = model(imi)
        u_prev = model.inverse_net(imi[:, layout.columns_of(["q", "v", "p", "s"])])[:, 4:]
        fwd_in = imi[:, layout.columns_of(["q_prev", "v_prev", "p_prev", "s_prev", "u_prev"])].clone()
        fwd_in[:, -4:] = u_prev
        expected = model.forward_net(fwd_in)
    assert torch.allclose(out.mean[:, layout.columns_of(["q_t", "v_t", "p_t", "s_t"])], expected, atol=1e-6)
    assert torch.allclose(out.mean[:, layout.columns_of(["u_prev"])], u_prev, atol=1e-6)
