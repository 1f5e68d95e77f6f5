"""train.input_dropout: the per-batch zeroing of the paper's vanilla-VAE and Droniou baselines,
and the comparison's params files."""

from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from pipeline import params as P
from pipeline.errors import ParamError
from pipeline.models import check_model_params
from pipeline.models.base import ModelOutput
from pipeline.training.loop import drop_inputs, fit
from tests.conftest import STUDY_PARAMS

COMPARISON = Path(__file__).resolve().parents[2] / "studies" / "icub2019" / "comparison"


def test_dropout_zeroes_present_values_only():
    g = torch.Generator().manual_seed(0)
    x = torch.rand(2000, 28) * 2 - 1
    x[:, :8] = -2.0
    out = drop_inputs(x, 0.3, g)
    assert (out[:, :8] == -2.0).all()  # flags untouched
    dropped = (out[:, 8:] == 0) & (x[:, 8:] != 0)
    assert abs(dropped.float().mean().item() - 0.3) < 0.01
    kept = ~dropped
    assert torch.equal(out[:, 8:][kept], x[:, 8:][kept])


class Recorder(torch.nn.Module):
    """A model with the face that remembers what the loop fed it."""
    name = "recorder"

    def __init__(self):
        super().__init__()
        self.w = torch.nn.Parameter(torch.zeros(28))
        self.seen = []

    def forward(self, x):
        if self.training:
            self.seen.append(x.clone())
        return ModelOutput(x * 0 + self.w, torch.zeros_like(x))

    def loss(self, out, target, kl_weight, nll_beta):
        loss = ((out.mean - target) ** 2).mean()
        return loss, {"recon": loss.detach(), "kl": loss.new_zeros(())}


@pytest.mark.parametrize("p", [0.0, 0.3])
def test_the_loop_applies_it_per_batch(p):
    x = np.random.default_rng(0).uniform(0.5, 1, (512, 28)).astype(np.float32)  # no exact zeros
    x[:100, 20:] = -2.0
    cfg = P.Train(epochs=2, batch_size=128, input_dropout=p)
    model = Recorder()
    fit(model, x, x, cfg, seed=0)
    seen = torch.cat(model.seen)
    assert (seen == -2.0).sum() == 2 * 100 * 8  # the flags reach the model as they are
    assert abs((seen == 0).float().mean().item() - p * (1 - 800 / (512 * 28))) < 0.01


def test_the_default_is_off_so_the_mvae_study_is_unchanged():
    assert P.Train().input_dropout == 0.0
    assert P.load(STUDY_PARAMS).train.input_dropout == 0.0


@pytest.mark.parametrize("value", [1.0, -0.1, "much"])
def test_a_wrong_dropout_is_named(tmp_path, value):
    d = yaml.safe_load(STUDY_PARAMS.read_text())
    d["train"]["input_dropout"] = value
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(d))
    with pytest.raises(ParamError) as e:
        P.load(path)
    assert e.value.key == "train.input_dropout"


@pytest.mark.parametrize("path", sorted(p for p in COMPARISON.glob("*.yaml") if p.name != "dvc.yaml"), ids=lambda p: p.stem)
def test_the_comparison_params_load(path):
    prm = P.load(path, check_model_params)
    assert list(prm.cases) == ["complete", "previous_only", "imitation", "vision_only"]
    assert len(prm.train.seeds) == 10 and prm.train.jobs == 2
    complete_only = prm.train_cases == ["complete"]
    assert complete_only or len(prm.train_cases) == 4
    # the four-case models see each sample 4 x 200 times; the complete-only ones converge by
    # 400 epochs (docs/comparison.md: measured against 800)
    assert prm.train.epochs == (400 if complete_only else 200)
