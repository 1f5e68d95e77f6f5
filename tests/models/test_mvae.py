import pytest
import torch

from pipeline.models import build_model, load_checkpoint, save_checkpoint
from pipeline.models.mvae import MVAE, MVAEConfig


def test_shapes_of_the_one_face():
    model = MVAE()
    out = model(torch.zeros(5, 28))
    assert out.mean.shape == (5, 28) and out.log_var.shape == (5, 28)
    assert out.z_mean.shape == (5, 28) and out.z_log_var.shape == (5, 28)


def test_the_architecture_of_appendix_b():
    m = MVAE()
    # modality encoders 8-40-20 (q, v, u) and 2-10-5 (p, s), as one block-diagonal layer
    assert m.encoders[0].weight.shape == (40 + 40 + 10 + 10 + 40, 28)
    assert m.encoders[2].weight.shape == (20 + 20 + 5 + 5 + 20, 140)
    assert m.shared_encoder[0].weight.shape == (100, 70)
    assert m.z_mean.weight.shape == (28, 100)
    assert [l.weight.shape for l in m.shared_decoder if hasattr(l, "weight")] == [(100, 28), (70, 100)]
    assert m.x_mean.weight.shape == (28, 8 + 8 + 2 + 2 + 8)


def test_modalities_do_not_mix_before_the_shared_layers():
    m = MVAE(MVAEConfig(init="torch"))
    x = torch.zeros(1, 28)
    h0 = m.encoders(x)
    x2 = x.clone()
    x2[0, 16] = 1.0  # touch only
    diff = (m.encoders(x2) - h0).abs()[0]
    # encoders' outputs: q 0-20, v 20-40, p 40-45, s 45-50, u 50-70
    assert diff[:40].max() == 0 and diff[45:].max() == 0 and diff[40:45].max() > 0


def test_off_block_weights_stay_zero_while_training():
    m = MVAE(MVAEConfig(activation="elu"))
    opt = torch.optim.Adam(m.parameters(), lr=1e-2)
    for _ in range(5):
        loss = m(torch.randn(16, 28)).mean.pow(2).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
    for layer in (m.encoders[0], m.decoders[0], m.x_mean):
        assert (layer.weight * (1 - layer.mask)).abs().max() == 0


def test_latent_is_the_mean_at_evaluation():
    m = MVAE(MVAEConfig(sample_latent=True)).eval()
    x = torch.randn(4, 28)
    assert torch.equal(m(x).mean, m(x).mean)


def test_variance_has_the_authors_floor():
    m = MVAE()
    with torch.no_grad():
        m.x_var.bias.fill_(-50.0)
    assert torch.exp(m(torch.zeros(2, 28)).log_var).min() >= 1e-4 * 0.999


def test_checkpoint_round_trip_with_weights_only(tmp_path):
    model = build_model({"name": "mvae", "activation": "elu"})
    path = tmp_path / "m.pt"
    save_checkpoint(path, model, {"seed": 3, "params": {"train": {"seeds": (1, 2)}}})
    payload = torch.load(path, weights_only=True)
    assert payload["model"] == "mvae" and payload["seed"] == 3
    loaded, _ = load_checkpoint(path)
    x = torch.randn(3, 28)
    assert torch.allclose(loaded(x).mean, model.eval()(x).mean)
    assert loaded.config.activation == "elu"


def test_bad_config_is_rejected():
    with pytest.raises(ValueError, match="activation"):
        MVAE(MVAEConfig(activation="swish"))
    with pytest.raises(ValueError, match="decoder_slices"):
        MVAE(MVAEConfig(decoder_slices={"q": 20, "v": 20, "p": 5, "s": 5, "u": 21}))
