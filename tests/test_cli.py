"""`python -m pipeline <command> --help`: every option has a help text and shows its default;
`train` and `evaluate` default to the main pipeline's paths (dvc.yaml), like every stage."""

from __future__ import annotations

import argparse
import importlib

import pytest

from pipeline.cli import COMMANDS, main


def parser_of(name: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=f"python -m pipeline {name}",
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    importlib.import_module(COMMANDS[name][0]).add_arguments(parser)
    return parser


def options(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from options(sub)
        elif not isinstance(action, argparse._HelpAction):
            yield parser.prog, action


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_option_has_help(name):
    missing = [f"{prog} {'/'.join(a.option_strings) or a.dest}" for prog, a in options(parser_of(name))
               if not a.help or a.help == argparse.SUPPRESS]
    assert not missing, f"no help text: {missing}"


def test_help_shows_defaults(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--help"])
    assert exit_.value.code == 0
    out = " ".join(capsys.readouterr().out.split())  # unwrapped
    assert "complete test table (default: data/processed/test.parquet)" in out


def test_train_and_evaluate_default_to_the_main_pipeline():
    train = parser_of("train").parse_args([])
    # train scores its curves on the validation split and never reads the test split
    assert (train.params, train.train, train.validation, train.out_dir, train.live_dir) == (
        "params.yaml", "data/processed/train.parquet", "data/processed/validation.parquet", "models/mvae", "dvclive")
    assert not hasattr(train, "test")
    ev = parser_of("evaluate").parse_args([])
    assert (ev.params, ev.test, ev.models, ev.metrics, ev.table) == (
        "params.yaml", "data/processed/test.parquet", "models/mvae",
        "reports/metrics/reconstruction.json", "reports/tables/reconstruction.md")


def test_the_help_says_each_default_once(capsys):
    from pipeline.cli import main

    for command in ("track", "train", "summarise"):
        try:
            main([command, "--help"])
        except SystemExit as exc:
            assert exc.code == 0
        out = capsys.readouterr().out
        assert "(default: None)" not in out and "default ...) (default" not in " ".join(out.split())
        assert "(default:" in out  # the others still say theirs
