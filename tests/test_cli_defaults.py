"""`python -m pipeline <command>` typed alone does what dvc.yaml's stage does: every option
dvc.yaml passes is the command's default, so that the README's stage table (the bare
commands) is the pipeline, and a command typed by hand reads and writes the stage's files."""

from __future__ import annotations

import argparse
import importlib
import re
import shlex

import pytest
import yaml

from pipeline.cli import COMMANDS
from tests.conftest import ROOT

STAGES = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
# options whose default depends on what the command is given (track: the babbling or an
# observation), or that another pipeline's stage of the same command leaves out (evaluate
# in the real-data study: no normalisation)
DEPENDS = {"track": {"frames", "metrics"}, "babbling_stats": {"frames"}, "evaluate": {"normalisation"}}


def parsed(cmd: str):
    argv = shlex.split(" ".join(cmd.split()))
    assert argv[:3] == ["python", "-m", "pipeline"], cmd
    sub, rest = argv[3], argv[4:]
    parser = argparse.ArgumentParser()
    importlib.import_module(COMMANDS[sub][0]).add_arguments(parser)
    if sub == "record":
        parser = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[rest[0]]
        sub, rest = f"record {rest[0]}", rest[1:]
    return sub, parser.parse_args(rest), parser.parse_args([])


@pytest.mark.parametrize("name", [n for n, s in STAGES.items() if "foreach" not in s])
def test_the_stage_runs_its_commands_defaults(name):
    _, given, default = parsed(STAGES[name]["cmd"])
    differ = {k: (getattr(default, k), v) for k, v in vars(given).items()
              if getattr(default, k) != v and k not in DEPENDS.get(name, set())}
    assert not differ, f"dvc.yaml:{name} passes options that are not the command's defaults: {differ}"


def test_the_readme_stage_table_names_each_stage_and_its_command():
    text = (ROOT / "README.md").read_text()
    table = text[text.index("| stage | command | writes |"):].split("\n\n")[0]
    rows = [r for r in table.splitlines()[2:] if r.startswith("|")]
    named = {}
    for r in rows:
        stages, command = [c.strip() for c in r.split("|")[1:3]]
        for st in re.findall(r"[a-z_@]+", stages):
            named[st] = command.strip("`")
    for name, st in STAGES.items():
        sub, _, _ = parsed(st["cmd"] if "foreach" not in st else st["do"]["cmd"].replace("${item}", "x"))
        key = name if name in named else next((k for k in named if name.startswith(k.rstrip("_*"))), None)
        assert key is not None, f"README's stage table has no row for dvc.yaml:{name}"
        assert named[key].startswith(f"python -m pipeline {sub}"), \
            f"README: stage {name} runs `python -m pipeline {sub}`, the table says `{named[key]}`"
