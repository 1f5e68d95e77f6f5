"""`comparison-params`: the params files of the models of the comparison on the simulated data,
written from each model's recipe and the pipeline's params.

A recipe is the model's params file of the real-data comparison
(``studies/icub2019/comparison/<model>.yaml``; for the MVAE the pipeline's own ``params.yaml``):
its ``cases``, ``model``, ``train`` and ``evaluate`` sections are the model. The simulated data
are the pipeline's: the written file takes the ``dataset`` section of ``--params`` with
``dataset.cases`` set to the recipe's training cases, so that every model of the comparison is
scored on the pipeline's own test split. The ``comparison`` section (of ``--comparison``, by
default ``--params``) sets the schedule: which seeds, how many at once, and a scale on the
recipe's epochs, so that the main pipeline can run a cheap version of the study.

    python -m pipeline comparison-params --params params.yaml --out-dir data/comparison/params \\
        --recipe vae=studies/icub2019/comparison/vae.yaml --dataset complete=complete

writes ``vae.yaml`` (the model's params) and ``complete.yaml`` (the pipeline's params with only
the complete case training: the params of the `dataset` stage that builds that training table).
"""

from __future__ import annotations

import copy
import tempfile
import logging
from dataclasses import asdict, dataclass
from pathlib import Path

import yaml

from pipeline import params as P
from pipeline.io import check_output_dir, transaction, write_text

log = logging.getLogger(__name__)
SECTION = "comparison"


@dataclass(frozen=True)
class ComparisonConfig:
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9)  # replaces the recipe's train.seeds
    jobs: int = 2  # seeds trained at once (train.jobs)
    epochs_scale: float = 1.0  # train.epochs = max(1, round(recipe's epochs x this))
    eval_every: int | None = None  # train.eval_every; null: the scaled epochs (held-out scores at the end only)


def config_from(raw: dict, source: str) -> ComparisonConfig:
    cfg = P.from_dict(ComparisonConfig, raw.get(SECTION), SECTION, source)
    P.require(len(cfg.seeds) > 0, f"{SECTION}.seeds", "expected a non-empty list of integers", source)
    P.require(len(set(cfg.seeds)) == len(cfg.seeds), f"{SECTION}.seeds", "seeds must be distinct", source)
    P.require(cfg.jobs >= 1, f"{SECTION}.jobs", "expected an integer >= 1", source)
    P.require(cfg.epochs_scale > 0, f"{SECTION}.epochs_scale", "expected a number > 0", source)
    P.require(cfg.eval_every is None or cfg.eval_every >= 1, f"{SECTION}.eval_every",
              "expected an integer >= 1 or null", source)
    return cfg


def add_arguments(parser) -> None:
    parser.add_argument("--params", default="params.yaml", help="the pipeline's params: dataset: and cases:")
    parser.add_argument("--comparison", help="file with the comparison: section (default: --params)")
    parser.add_argument("--recipe", action="append", default=[], metavar="LABEL=PARAMS_YAML",
                        help="a model's params file (cases, model, train, evaluate) -> <out-dir>/LABEL.yaml (repeat)")
    parser.add_argument("--dataset", action="append", default=[], metavar="NAME=CASE[,CASE...]",
                        help="the pipeline's params with only these training cases -> <out-dir>/NAME.yaml (repeat)")
    parser.add_argument("--out-dir", required=True, help="folder of the params files written")


def scaled_train(train: dict, cfg: ComparisonConfig) -> dict:
    out = copy.deepcopy(train)
    epochs = max(1, round(int(train.get("epochs", P.Train.epochs)) * cfg.epochs_scale))
    out.update(seeds=list(cfg.seeds), jobs=min(cfg.jobs, len(cfg.seeds)), epochs=epochs,
               eval_every=cfg.eval_every or epochs)
    return out


def model_params(recipe: dict, recipe_path: str, pipeline: dict, pipeline_path: str,
                 cfg: ComparisonConfig) -> dict:
    """The params of one model on the simulated data (a plain dict, ready for YAML)."""
    for section in ("cases", "model", "train"):
        P.require(isinstance(recipe.get(section), dict), section, "the recipe needs this section", recipe_path)
    cases = P.parse_cases(recipe["cases"], recipe_path)
    known = P.parse_cases(pipeline.get("cases"), pipeline_path)
    for name, case in cases.items():
        P.require(name in known and known[name].present == case.present, f"cases.{name}",
                  f"the recipe's case must be the pipeline's ({pipeline_path}) by name and blocks", recipe_path)
    train_cases = [name for name, c in cases.items() if c.train]
    dataset = dict(pipeline.get("dataset") or {}, cases=train_cases)
    out = {
        "cases": copy.deepcopy(recipe["cases"]),
        "model": copy.deepcopy(recipe["model"]),
        "train": scaled_train(recipe["train"], cfg),
        "evaluate": copy.deepcopy(recipe.get("evaluate") or {}),
        "dataset": dataset,
        "recipe": {"from": recipe_path, "dataset_from": pipeline_path, **_plain(asdict(cfg)),
                   "recipe_epochs": recipe["train"].get("epochs"), "recipe_seeds": recipe["train"].get("seeds")},
    }
    return out


def dataset_params(pipeline: dict, pipeline_path: str, train_cases: list[str]) -> dict:
    """The pipeline's params with only ``train_cases`` training (for `dataset`)."""
    cases = P.parse_cases(pipeline.get("cases"), pipeline_path)
    for name in train_cases:
        P.require(name in cases, "--dataset", f"unknown case '{name}'; expected one of {list(cases)}", pipeline_path)
    P.require(len(train_cases) > 0, "--dataset", "expected at least one case", pipeline_path)
    out = copy.deepcopy(pipeline)
    for name, spec in out["cases"].items():
        spec["train"] = name in train_cases
    out["dataset"] = dict(out.get("dataset") or {}, cases=list(train_cases))
    return out


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def check(path) -> None:
    from pipeline.dataset.build import config_from as dataset_config
    from pipeline.models import check_model_params

    dataset_config(P.load(path, check_model_params))


def _pairs(items: list[str], option: str, source: str) -> list[tuple[str, str]]:
    out = []
    for item in items:
        name, sep, value = item.partition("=")
        P.require(bool(sep and name and value), option, f"expected NAME=VALUE, got {item!r}", source)
        P.require(name.replace("_", "").replace("-", "").isalnum(), option,
                  f"the name {name!r} becomes a file name: letters, digits, _ and - only", source)
        out.append((name, value))
    return out


def run(args) -> int:
    pipeline = P.load_yaml(args.params)
    where = args.comparison or args.params
    recipes = _pairs(args.recipe, "--recipe", args.params)
    datasets = _pairs(args.dataset, "--dataset", args.params)
    names = [n for n, _ in recipes + datasets]
    P.require(len(names) > 0, "--recipe", "expected at least one --recipe or --dataset", args.params)
    P.require(len(set(names)) == len(names), "--recipe/--dataset", f"each name once: {names}", args.params)
    texts = {}
    if recipes:
        cfg = config_from(P.load_yaml(where), where)
        log.info("comparison params (%s): %s", where, cfg)
    for label, path in recipes:
        out = model_params(P.load_yaml(path), path, pipeline, args.params, cfg)
        texts[label] = (f"# Written by `comparison-params`: the model of {path}, the dataset of {args.params}, "
                        f"the schedule of {where} (comparison:). Do not edit.\n", out)
    for name, spec in datasets:
        cases = [c.strip() for c in spec.split(",") if c.strip()]
        texts[name] = (f"# Written by `comparison-params`: {args.params} with training cases {cases}. Do not edit.\n",
                       dataset_params(pipeline, args.params, cases))
    # every file checked before any is written: it must load as train, evaluate and dataset load
    # it, and an error names the recipe (or params file) it came from, not a temporary file
    rendered = {}
    for name, (head, out) in texts.items():
        rendered[name] = head + yaml.safe_dump(_plain(out), sort_keys=False, default_flow_style=None)
        with tempfile.TemporaryDirectory() as folder:
            tmp = Path(folder) / f"{name}.yaml"
            tmp.write_text(rendered[name])
            try:
                check(tmp)
            except P.ParamError as exc:
                raise P.ParamError(exc.key, exc.problem, dict(recipes).get(name, args.params)) from None
    check_output_dir(args.out_dir)
    with transaction():  # all or nothing
        for name in texts:
            write_text(Path(args.out_dir) / f"{name}.yaml", rendered[name])
    for name, (head, out) in texts.items():
        dest = Path(args.out_dir) / f"{name}.yaml"
        log.info("wrote %s (train: %s)", dest, {k: out["train"].get(k) for k in ("seeds", "epochs")}
                 if name in dict(recipes) else f"cases {out['dataset']['cases']}")
    return 0
