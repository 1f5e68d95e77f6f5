import numpy as np
import torch

from pipeline.models import build_model
from pipeline.models.inference import NumpyModel


def rows(n: int) -> np.ndarray:
    x = np.random.default_rng(n).uniform(-1, 1, (n, 28)).astype(np.float32)
    x[:, :8] = -2.0
    return x


def test_frozen_model_gives_the_same_output_for_any_batch_size():
    model = build_model({"name": "mvae", "activation": "elu"}, seed=0).eval()
    fast = NumpyModel(model, frozen=True)
    for n in (1, 7, 300):
        x = rows(n)
        mean, log_var = fast(x)
        with torch.no_grad():
            ref = model(torch.from_numpy(x))
        assert mean.dtype == np.float32 and mean.shape == (n, 28) and log_var.shape == (n, 28)
        assert np.allclose(mean, ref.mean.numpy(), atol=1e-5) and np.allclose(log_var, ref.log_var.numpy(), atol=1e-5)


def test_eager_adapter_is_the_models_eval_output_and_keeps_its_training_mode():
    model = build_model({"name": "mvae", "sample_latent": True}, seed=0)
    model.train()
    x = rows(9)
    mean, log_var = NumpyModel(model)(x.astype(np.float64))  # any float input: run as float32
    assert model.training  # given back as it was
    model.eval()
    with torch.no_grad():
        ref = model(torch.from_numpy(x))
    assert np.array_equal(mean, ref.mean.numpy()) and np.array_equal(log_var, ref.log_var.numpy())
    assert np.array_equal(NumpyModel(model).mean(x), mean) and not model.training
