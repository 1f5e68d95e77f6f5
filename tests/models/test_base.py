"""The model base class: a model class must say its params name and its config class."""

from dataclasses import dataclass

import pytest
import torch

from pipeline.models import MODELS, build_model
from pipeline.models.base import Model, ModelConfig, ModelOutput
from pipeline.models.droniou import DroniouConfig
from pipeline.models.experts import ExpertsConfig
from pipeline.models.mvae import MVAE, MVAEConfig


@dataclass(frozen=True)
class TinyConfig(ModelConfig):
    width: int = 3


def _forward(self, x):
    return ModelOutput(x, x)


@pytest.mark.parametrize("attrs, missing", [
    ({"config_class": TinyConfig}, "Bad needs its own class attribute `name`"),
    ({"name": "", "config_class": TinyConfig}, "`name`"),
    ({"name": "bad"}, "Bad needs its own class attribute `config_class`"),
    ({"name": "bad", "config_class": dict}, "`config_class`, a ModelConfig dataclass"),  # not a ModelConfig
    ({"name": "bad", "config_class": ModelConfig}, "`config_class`"),  # not a dataclass
])
def test_a_model_class_without_name_or_config_class_is_refused(attrs, missing):
    with pytest.raises(TypeError, match=missing):
        type("Bad", (Model,), {**attrs, "forward": _forward})


def test_a_subclass_does_not_inherit_its_parents_name():
    with pytest.raises(TypeError, match="`name`"):
        class Renamed(MVAE):
            config_class = MVAEConfig


def test_an_abstract_intermediate_base_needs_neither_and_is_not_registered():
    class Shared(Model, abstract=True):
        def forward(self, x):
            return ModelOutput(x, x)

    class Tiny(Shared):
        name = "tiny"
        config_class = TinyConfig

    assert Tiny().config == TinyConfig() and Tiny(TinyConfig(width=5)).config.width == 5
    assert "tiny" not in MODELS  # the registry holds the package's models only


def test_the_registry_is_built_from_the_subclasses_names_and_config_classes():
    assert sorted(MODELS) == ["droniou", "ffnets", "mopoe", "mvae", "poe", "vae"]
    for name, cls in MODELS.items():
        assert issubclass(cls, Model) and cls.name == name
        assert isinstance(build_model({"name": name}, seed=0).config, cls.config_class)


def test_the_latent_is_the_mean_unless_sampling_while_training():
    model = build_model({"name": "mvae", "sample_latent": True}, seed=0)
    mean, log_var = torch.zeros(4, 28), torch.zeros(4, 28)
    model.eval()
    assert torch.equal(model.latent(mean, log_var), mean)
    model.train()
    torch.manual_seed(0)
    z = model.latent(mean, log_var)
    torch.manual_seed(0)
    assert torch.equal(z, torch.randn(4, 28)) and not torch.equal(z, mean)


def test_per_modality_defaults_are_the_authors_sizes():
    """The defaults are written by the modality's width (layout.per_modality); these are their values."""
    c = MVAEConfig()
    assert c.encoder_hidden == {"q": [40, 20], "v": [40, 20], "p": [10, 5], "s": [10, 5], "u": [40, 20]}
    assert c.decoder_slices == {"q": 20, "v": 20, "p": 5, "s": 5, "u": 20}
    assert c.decoder_hidden == {"q": [40, 8], "v": [40, 8], "p": [10, 2], "s": [10, 2], "u": [40, 8]}
    e = ExpertsConfig()
    assert e.encoder_hidden == c.encoder_hidden
    assert e.decoder_hidden == {"q": [64, 40], "v": [64, 40], "p": [32, 10], "s": [32, 10], "u": [64, 40]}
    d = DroniouConfig()
    assert d.models == {"q": 40, "v": 40, "p": 10, "s": 10, "u": 40}
    assert d.factors == {"q": 20, "v": 20, "p": 5, "s": 5, "u": 20}
    assert list(c.encoder_hidden) == list(e.decoder_hidden) == list(d.models) == ["q", "v", "p", "s", "u"]
