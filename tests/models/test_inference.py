import torch

from pipeline.models import build_model
from pipeline.models.inference import frozen


def test_frozen_model_gives_the_same_output_for_any_batch_size():
    model = build_model({"name": "mvae", "activation": "elu"}, seed=0).eval()
    fast = frozen(model)
    for n in (1, 7, 300):
        x = torch.rand(n, 28) * 2 - 1
        x[:, :8] = -2.0
        mean, log_var = fast(x)
        with torch.no_grad():
            ref = model(x)
        assert torch.allclose(mean, ref.mean, atol=1e-5) and torch.allclose(log_var, ref.log_var, atol=1e-5)
