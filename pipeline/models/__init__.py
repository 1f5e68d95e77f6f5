"""Model registry: every model is chosen by name in params.yaml (``model.name``) and has the
same face (masked 28-vector in, ModelOutput out). A checkpoint holds the name, the config and
the weights, and loads with ``torch.load(..., weights_only=True)``."""

from __future__ import annotations

import json
from pathlib import Path

import torch

from pipeline.errors import DataError, ParamError
from pipeline.models.droniou import Droniou, DroniouConfig
from pipeline.models.ffnets import FFNets, FFNetsConfig
from pipeline.models.mopoe import MoPoE, MoPoEConfig
from pipeline.models.mvae import MVAE, MVAEConfig
from pipeline.models.poe import PoE, PoEConfig
from pipeline.models.vae import VAE, VAEConfig

# name -> (model class, config class)
MODELS = {
    "mvae": (MVAE, MVAEConfig),
    # the paper's comparison (Section 4.6) and two product-of-experts models beyond it
    "vae": (VAE, VAEConfig),
    "droniou": (Droniou, DroniouConfig),
    "ffnets": (FFNets, FFNetsConfig),
    "poe": (PoE, PoEConfig),
    "mopoe": (MoPoE, MoPoEConfig),
}


def _split(model_params: dict, source: str):
    from pipeline.params import from_dict

    name = model_params.get("name")
    if name not in MODELS:
        raise ParamError("model.name", f"expected one of {sorted(MODELS)}, got {name!r}", source)
    cls, config_cls = MODELS[name]
    config = from_dict(config_cls, {k: v for k, v in model_params.items() if k != "name"}, "model", source)
    return cls, config


def check_model_params(model_params: dict, source: str = "params.yaml") -> None:
    cls, config = _split(model_params, source)
    try:
        cls(config)
    except ValueError as exc:
        raise ParamError("model", str(exc), source) from None


def build_model(model_params: dict, source: str = "params.yaml", seed: int | None = None) -> torch.nn.Module:
    """The model of ``model_params``; with ``seed``, its initial weights depend on nothing else."""
    cls, config = _split(model_params, source)
    if seed is not None:
        torch.manual_seed(seed)
    return cls(config)


def _plain(obj):
    """JSON round trip: tuples to lists, so that weights_only loading accepts the config."""
    return json.loads(json.dumps(obj))


def save_checkpoint(path, model: torch.nn.Module, extra: dict) -> None:
    from pipeline.io import atomic_path

    state = {k: v for k, v in model.state_dict().items()}
    payload = {"model": model.name, "config": _plain(model.config.to_dict()), "state_dict": state,
               **_plain(extra)}
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


def load_checkpoint(path) -> tuple[torch.nn.Module, dict]:
    path = Path(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise DataError(path, "no such checkpoint") from None
    except Exception as exc:
        raise DataError(path, f"not a readable checkpoint ({exc})") from None
    if not isinstance(payload, dict) or payload.get("model") not in MODELS:
        raise DataError(path, f"not a checkpoint of one of the models {sorted(MODELS)}")
    cls, config_cls = MODELS[payload["model"]]
    model = cls(config_cls.from_dict(payload["config"]))
    model.load_state_dict(payload["state_dict"])
    model.eval()
    return model, payload
