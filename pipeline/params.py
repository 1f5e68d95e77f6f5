"""params.yaml: loaded once, validated, and turned into frozen configs.

A wrong key or value is a ParamError that names it (``train.lr: expected a number > 0``).
Sections: ``cases`` (the named masks), ``model``, ``train``, ``evaluate`` and, for the study,
``data``. Other sections (``babble`` ...) belong to their own stages and are passed through.
"""

from __future__ import annotations

import dataclasses
import os
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from pipeline import layout
from pipeline.errors import DataError, ParamError
from pipeline.io import read_text

_SOURCE = "params.yaml"


def load_yaml(path) -> dict:
    path = Path(path)
    try:
        data = yaml.safe_load(read_text(path, "params file (YAML)"))
    except DataError as exc:  # missing, a folder, unreadable, binary or not UTF-8
        raise ParamError("(file)", exc.problem, str(path)) from None
    except yaml.YAMLError as exc:
        raise ParamError("(file)", f"not valid YAML: {exc}", str(path)) from None
    if not isinstance(data, dict):
        raise ParamError("(file)", "expected a mapping of sections at the top level", str(path))
    return data


def from_dict(cls, data, prefix: str, source: str = _SOURCE):
    """Build dataclass ``cls`` from ``data``, rejecting unknown keys and wrong types."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ParamError(prefix, f"expected a mapping, got {type(data).__name__}", source)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ParamError(f"{prefix}.{unknown[0]}", f"unknown key; expected one of {sorted(fields)}", source)
    hints = typing.get_type_hints(cls)
    values = {}
    for name, f in fields.items():
        key = f"{prefix}.{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ParamError(key, "missing", source)
            continue
        values[name] = _coerce(hints[name], data[name], key, source)
    try:
        return cls(**values)
    except ParamError:
        raise
    except (TypeError, ValueError) as exc:
        raise ParamError(prefix, str(exc), source) from None


def _coerce(hint, value, key, source):
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        if value is None and type(None) in args:
            return None
        hint = next(a for a in args if a is not type(None))
        origin, args = typing.get_origin(hint), typing.get_args(hint)
    if dataclasses.is_dataclass(hint):
        return from_dict(hint, value, key, source)
    if hint is bool:
        if not isinstance(value, bool):
            raise ParamError(key, f"expected true or false, got {value!r}", source)
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParamError(key, f"expected an integer, got {value!r}", source)
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(key, f"expected a number, got {value!r}", source)
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ParamError(key, f"expected a string, got {value!r}", source)
        return value
    if origin in (list, tuple) or hint in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise ParamError(key, f"expected a list, got {value!r}", source)
        inner = args[0] if args else typing.Any
        return tuple(_coerce(inner, v, f"{key}[{i}]", source) if inner is not typing.Any else v
                     for i, v in enumerate(value))
    if origin is dict or hint is dict:
        if not isinstance(value, dict):
            raise ParamError(key, f"expected a mapping, got {value!r}", source)
        return dict(value)
    return value


def require(cond: bool, key: str, problem: str, source: str = _SOURCE) -> None:
    if not cond:
        raise ParamError(key, problem, source)


# --- sections ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    present: tuple[str, ...]  # block names, e.g. [q_prev, v_t, v_prev]
    train: bool = True  # part of the training augmentation

    @property
    def mask(self) -> np.ndarray:
        return layout.mask_of(self.present)


@dataclass(frozen=True)
class KLWeight:
    # constant: the weight is `start` throughout (the paper: 0).
    # linear: from `start` to `end` over the first `epochs` epochs, then `end` (the authors'
    # code: 1 -> 0 over 1000 epochs).
    schedule: str = "constant"
    start: float = 0.0
    end: float = 0.0
    epochs: int = 0

    def at(self, epoch: int) -> float:
        if self.schedule == "constant" or self.epochs <= 0:
            return self.start if self.schedule == "constant" else self.end
        frac = min(epoch / self.epochs, 1.0)
        return self.start + (self.end - self.start) * frac


@dataclass(frozen=True)
class Train:
    seeds: tuple[int, ...] = (0,)
    jobs: int = 1  # processes training at once
    # the trainings of one `train` run (seeds, and folds x seeds) go in `jobs` groups, each
    # group trained in one process as one batched graph (pipeline/training/batched.py); a model
    # that cannot be batched exactly (random draws in its forward pass) trains one seed per task
    batch_seeds: bool = True
    epochs: int = 500
    batch_size: int = 256
    lr: float = 2e-3
    lr_schedule: str = "cosine"  # cosine decay to 0 over the epochs, or constant
    nll_beta: float = 1.0  # 0: the paper's plain Gaussian NLL; see models/losses.py
    weight_decay: float = 0.0  # AdamW's decoupled weight decay; 0 is the paper's Adam
    input_noise: float = 0.0  # std of Gaussian noise on the present inputs (not the -2 flags), per batch
    input_noise_schedule: str = "constant"  # or "lr": the std follows the learning rate's decay to 0
    # per training case, a std that replaces input_noise for that case's rows ({} : none)
    input_noise_cases: dict = field(default_factory=dict)
    # denoising by zeroing: each present input value (never a -2 flag) set to 0 with this
    # probability, per batch (the paper's vanilla VAE and Droniou baselines: 0.3)
    input_dropout: float = 0.0
    kl: KLWeight = field(default_factory=KLWeight)
    eval_every: int = 50  # epochs between held-out scores in dvclive
    threads: int = 1  # torch threads per process


@dataclass(frozen=True)
class Evaluate:
    window: tuple[int, ...] = (100, 1100)  # rows scored on a sequential test file: [start, stop)


@dataclass(frozen=True)
class Validation:
    """How the training file is split when there is no test file: k folds of whole fragments
    (samples re-chained in time, pipeline/dataset/fragments.py) or of single samples."""

    folds: int = 5
    seeds_per_fold: int = 2  # the first seeds of train.seeds, trained on every fold
    by: str = "fragments"  # fragments | samples
    seed: int = 0  # which fragments go to which fold


@dataclass(frozen=True)
class Source:
    """Where the authors' files come from (the `fetch` stage, pipeline/dataset/fetch.py): their
    public repository at a pinned commit, each file with its sha256; folders searched first."""

    repository: str = "ImperialCollegeLondon/Zambelli2019_RAS_multimodal_VAE"
    commit: str = "4c74aaab1b96d1522206b26beeceb6420abba83f"  # the commit that added matlab/database/*.mat
    folder: str = "matlab/database"
    files: dict = field(default_factory=lambda: {
        "final_database_train.mat": "f8666bae1ffaab7ba3cf65bad20343a68e80d879e0ff9afe786734adc074b3a3"})
    local: tuple[str, ...] = ()  # folders (relative to the params file) searched before the download
    url: str = "https://github.com/{repository}/raw/{commit}/{folder}/{file}"
    timeout_s: float = 60.0


@dataclass(frozen=True)
class Data:
    train_mat: str
    test_mat: str | None = None  # a separate test file: train on all of train_mat, score this
    validation: Validation = field(default_factory=Validation)
    source: Source = field(default_factory=Source)


@dataclass(frozen=True)
class Params:
    cases: dict  # name -> Case
    model: dict  # name + the model's config
    train: Train
    evaluate: Evaluate
    data: Data | None
    raw: dict  # the whole file, for logging and checkpoints
    source: str

    @property
    def case_masks(self) -> dict[str, np.ndarray]:
        return {name: c.mask for name, c in self.cases.items()}

    @property
    def train_cases(self) -> list[str]:
        return [name for name, c in self.cases.items() if c.train]


def parse_cases(raw, source: str) -> dict[str, Case]:
    require(isinstance(raw, dict) and raw, "cases", "expected a mapping of case names to masks", source)
    cases = {}
    for name, spec in raw.items():
        case = from_dict(Case, spec, f"cases.{name}", source)
        for i, block in enumerate(case.present):
            require(block in layout.BLOCKS, f"cases.{name}.present[{i}]",
                    f"unknown block '{block}'; expected one of {list(layout.BLOCKS)}", source)
        require(len(case.present) > 0, f"cases.{name}.present", "a case needs at least one present block", source)
        cases[name] = case
    require(any(c.train for c in cases.values()), "cases", "no case has train: true", source)
    return cases


def inherited_data(section, path: str):
    """``data: {from: OTHER.yaml}`` takes the data section of another params file (the one place
    for the authors' paths and the validation protocol), its paths re-based to this file."""
    if not (isinstance(section, dict) and "from" in section):
        return section
    require(set(section) == {"from"}, "data", "with 'from', the data section holds nothing else", path)
    other = Path(path).parent / str(section["from"])
    require(other.is_file(), "data.from", f"no such params file: {other}", path)
    raw = load_yaml(str(other)).get("data")
    require(isinstance(raw, dict), "data.from", f"{other} has no data: section", path)
    out = dict(raw)
    for key in ("train_mat", "test_mat"):
        value = out.get(key)
        if isinstance(value, str) and not Path(value).is_absolute():
            out[key] = os.path.relpath(other.parent / value, Path(path).parent)
    return out


def load(path, check_model: typing.Callable[[dict, str], None] | None = None) -> Params:
    """The pipeline's params file, validated. ``check_model(model_section, path)`` validates the
    model section (pipeline.models.check_model_params: the registry knows its models, params
    knows none); without it the section is only required to be a mapping."""
    path = str(path)
    raw = load_yaml(path)
    cases = parse_cases(raw.get("cases"), path)
    model = raw.get("model") or {}
    require(isinstance(model, dict), "model", "expected a mapping", path)
    if check_model is not None:
        check_model(model, path)
    train = from_dict(Train, raw.get("train"), "train", path)
    t = train
    require(t.epochs > 0, "train.epochs", "expected an integer > 0", path)
    require(t.batch_size > 0, "train.batch_size", "expected an integer > 0", path)
    require(t.lr > 0, "train.lr", "expected a number > 0", path)
    require(t.lr_schedule in ("cosine", "constant"), "train.lr_schedule", "expected 'cosine' or 'constant'", path)
    require(t.input_noise >= 0, "train.input_noise", "expected a number >= 0", path)
    require(t.input_noise_schedule in ("constant", "lr"), "train.input_noise_schedule", "expected 'constant' or 'lr'", path)
    require(0 <= t.input_dropout < 1, "train.input_dropout", "expected a number in [0, 1)", path)
    for name, std in t.input_noise_cases.items():
        require(name in cases, f"train.input_noise_cases.{name}", f"unknown case; expected one of {list(cases)}", path)
        require(isinstance(std, (int, float)) and not isinstance(std, bool) and std >= 0,
                f"train.input_noise_cases.{name}", f"expected a number >= 0, got {std!r}", path)
    require(t.weight_decay >= 0, "train.weight_decay", "expected a number >= 0", path)
    require(0 <= t.nll_beta <= 1, "train.nll_beta", "expected a number in [0, 1]", path)
    require(len(t.seeds) > 0, "train.seeds", "expected a non-empty list of integers", path)
    require(len(set(t.seeds)) == len(t.seeds), "train.seeds", "seeds must be distinct", path)
    require(t.jobs >= 1, "train.jobs", "expected an integer >= 1", path)
    require(t.threads >= 1, "train.threads", "expected an integer >= 1", path)
    require(t.eval_every >= 1, "train.eval_every", "expected an integer >= 1", path)
    require(t.kl.schedule in ("constant", "linear"), "train.kl.schedule", "expected 'constant' or 'linear'", path)
    require(t.kl.start >= 0 and t.kl.end >= 0, "train.kl", "weights must be >= 0", path)
    ev = from_dict(Evaluate, raw.get("evaluate"), "evaluate", path)
    require(len(ev.window) == 2 and 0 <= ev.window[0] < ev.window[1], "evaluate.window",
            "expected [start, stop] with 0 <= start < stop", path)
    data = None
    if "data" in raw:
        data = from_dict(Data, inherited_data(raw["data"], path), "data", path)
        v = data.validation
        require(v.folds >= 2, "data.validation.folds", "expected an integer >= 2", path)
        require(v.by in ("fragments", "samples"), "data.validation.by", "expected 'fragments' or 'samples'", path)
        require(1 <= v.seeds_per_fold <= len(train.seeds), "data.validation.seeds_per_fold",
                f"expected an integer in [1, {len(train.seeds)}] (the number of train.seeds)", path)
        src = data.source
        require(len(src.commit) == 40 and all(c in "0123456789abcdef" for c in src.commit), "data.source.commit",
                "expected a full 40-digit commit hash (the files are pinned to it)", path)
        for name, digest in src.files.items():
            require(isinstance(digest, str) and len(digest) == 64, f"data.source.files.{name}",
                    "expected the file's sha256 (64 hex digits)", path)
    return Params(cases, model, train, ev, data, raw, path)
