"""Model registry: every model is chosen by name in params.yaml (``model.name``) and has the
same face (masked 28-vector in, ModelOutput out; base.py). A checkpoint holds the name, the
config and the weights, and loads with ``torch.load(..., weights_only=True)``.

The registry is built when this package is first imported: every module of the package is
imported, and every subclass of ``base.Model`` they define is registered under its ``name``
(with its ``config_class``). A new model is one new module here; params.yaml then names it.
The MVAE, the paper's comparison (Section 4.6: vae, droniou, ffnets) and two product-of-experts
models beyond it (poe, mopoe)."""

from __future__ import annotations

import importlib
import json
import pkgutil
from pathlib import Path

import torch

from pipeline.errors import DataError, ParamError
from pipeline.models.base import Model


def _registry() -> dict[str, type[Model]]:
    """name -> model class, of every Model subclass defined by this package's modules."""
    for info in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{info.name}")
    found: dict[str, type[Model]] = {}
    todo = list(Model.__subclasses__())
    while todo:
        cls = todo.pop()
        todo.extend(cls.__subclasses__())
        if "name" not in cls.__dict__:  # an abstract intermediate base
            continue
        if cls.name in found and found[cls.name] is not cls:
            raise TypeError(f"two model classes named {cls.name!r}: {found[cls.name].__qualname__} "
                            f"and {cls.__qualname__}")
        found[cls.name] = cls
    return dict(sorted(found.items()))


MODELS: dict[str, type[Model]] = _registry()


def _split(model_params: dict, source: str):
    from pipeline.params import from_dict

    name = model_params.get("name")
    if name not in MODELS:
        raise ParamError("model.name", f"expected one of {sorted(MODELS)}, got {name!r}", source)
    cls = MODELS[name]
    config = from_dict(cls.config_class, {k: v for k, v in model_params.items() if k != "name"}, "model", source)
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
    """(the model in eval mode, the payload). The payload is checked by keys, the config by the
    model's config class, and every tensor's shape against the model built from that config,
    before any weight is loaded: a wrong checkpoint is a DataError naming what is wrong."""
    from pipeline.io import check_input

    path = check_input(path, "checkpoint (.pt)")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        import pickle

        why = ("it holds objects other than tensors and plain data, or is not a torch.save file"
               if isinstance(exc, pickle.UnpicklingError) else
               f"{type(exc).__name__}: {str(exc).splitlines()[0][:200] if str(exc) else 'damaged or empty'}")
        raise DataError(path, f"not a readable checkpoint ({why})") from None
    model = model_from_payload(path, payload)
    model.eval()
    return model, payload


def model_from_payload(path, payload) -> torch.nn.Module:
    """The model a checkpoint payload describes, its weights loaded (see load_checkpoint)."""
    if not isinstance(payload, dict):
        raise DataError(path, f"not a checkpoint: holds a {type(payload).__name__}, expected a mapping with keys "
                              f"{list(CHECKPOINT_KEYS)}")
    missing = [k for k in CHECKPOINT_KEYS if k not in payload]
    if missing:
        raise DataError(path, f"not a complete checkpoint: no key '{missing[0]}' (expected {list(CHECKPOINT_KEYS)})",
                        column=missing[0])
    if payload["model"] not in MODELS:
        raise DataError(path, f"a checkpoint of model {payload['model']!r}, expected one of {sorted(MODELS)}",
                        column="model")
    if not isinstance(payload["config"], dict):
        raise DataError(path, f"the checkpoint's config is a {type(payload['config']).__name__}, expected a mapping",
                        column="config")
    state = payload["state_dict"]
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise DataError(path, "the checkpoint's state_dict is not a mapping of names to tensors", column="state_dict")
    cls = MODELS[payload["model"]]
    config_cls = cls.config_class
    from pipeline.params import from_dict

    try:
        from_dict(config_cls, payload["config"], "config", str(path))  # keys and types, as params.yaml's
        model = cls(config_cls.from_dict(payload["config"]))
    except (ParamError, TypeError, ValueError, KeyError) as exc:  # KeyError: a part of a nested option missing
        problem = exc.problem if isinstance(exc, ParamError) else (f"no key {exc}" if isinstance(exc, KeyError) else str(exc))
        where = f"'{exc.key}': " if isinstance(exc, ParamError) else ""
        raise DataError(path, f"the checkpoint's config does not build a {payload['model']} model: {where}{problem}",
                        column="config") from None
    expected = model.state_dict()
    unknown = sorted(set(state) - set(expected))
    absent = sorted(set(expected) - set(state))
    if absent or unknown:
        name = absent[0] if absent else unknown[0]
        what = "is missing" if absent else "is not a tensor of this model"
        raise DataError(path, f"the checkpoint's weights do not fit its config: tensor '{name}' {what} "
                              f"({len(absent)} missing, {len(unknown)} unexpected)", column=name)
    for name, tensor in expected.items():
        if tuple(state[name].shape) != tuple(tensor.shape):
            raise DataError(path, f"the checkpoint's weights do not fit its config: tensor '{name}' has shape "
                                  f"{tuple(state[name].shape)}, the config's model has {tuple(tensor.shape)}", column=name)
        if state[name].dtype != tensor.dtype:
            raise DataError(path, f"tensor '{name}' is {state[name].dtype}, expected {tensor.dtype}", column=name)
    model.load_state_dict(state)
    return model


CHECKPOINT_KEYS = ("model", "config", "state_dict")


def checkpoints(where) -> list[Path]:
    """The checkpoints of ``where``: a folder's ``*.pt`` files (``seed_<n>.pt``, in seed order),
    or one ``.pt`` file. None found is a DataError naming the path."""
    where = Path(where)
    if where.is_dir():
        found = sorted(where.glob("*.pt"), key=lambda p: (len(p.stem), p.stem))
        if not found:
            raise DataError(where, "no checkpoint (*.pt) in this folder (the train stage writes seed_<n>.pt)")
        return found
    if not where.exists():
        raise DataError(where, "no such checkpoint or folder of checkpoints")
    return [where]
