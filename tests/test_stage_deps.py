"""Every DVC stage's deps cover every project module its command imports.

For each stage of every dvc.yaml (as DVC itself resolves them: foreach, vars), each
``python -m pipeline <command>`` in its cmd is mapped to its module through
``pipeline.cli.COMMANDS``; the module's import closure is followed through every ``import``
statement of the project (at module level and inside functions, where stages import lazily).
A file is covered when it, or a folder above it, is one of the stage's deps. The dispatcher
itself (``pipeline/__main__.py``, ``pipeline/cli.py``) is not a dep: it only picks the module.
Empty ``__init__.py`` files hold no code and are not required.
"""

from __future__ import annotations

import shlex
from functools import cache
from pathlib import Path

import pytest

from pipeline.cli import COMMANDS
from tests.project_imports import PACKAGE, ROOT, imported_names, module_file

DVC_FILES = sorted(p.relative_to(ROOT) for p in ROOT.glob("**/dvc.yaml")
                   if ".venv" not in p.parts and ".dvc" not in p.parts)


@cache
def closure(module: str) -> frozenset[Path]:
    """Project files executed when ``module`` is imported and its functions run."""
    seen: set[Path] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        parts = name.split(".")
        # importing a.b.c runs a/__init__.py and a/b/__init__.py first
        for i in range(1, len(parts) + 1):
            f = module_file(".".join(parts[:i]))
            if f is None or f in seen:
                continue
            seen.add(f)
            todo.extend(imported_names(f))
    return frozenset(f for f in seen if not (f.name == "__init__.py" and f.stat().st_size == 0))


def commands_of(cmd) -> list[str]:
    """The `python -m pipeline <command>` commands of a stage's cmd (a string or a list)."""
    out = []
    for line in [cmd] if isinstance(cmd, str) else cmd:
        words = shlex.split(line)
        for i in range(len(words) - 3):
            if words[i].startswith("python") and words[i + 1:i + 3] == ["-m", PACKAGE]:
                out.append(words[i + 3])
    return out


# the DVC projects of the repository: the main one and the studies that are their own project
# (`dvc init --subdir`), whose stages the main project does not list
PROJECTS = sorted(p.parent.parent for p in ROOT.glob("**/.dvc/config") if ".venv" not in p.parts)


def stages():
    from dvc.repo import Repo

    found = []
    for project in PROJECTS:
        with Repo(str(project)) as repo:
            for stage in repo.index.stages:
                if not getattr(stage, "cmd", None):
                    continue
                deps = [Path(d.fs_path).resolve() for d in stage.deps]
                found.append((f"{Path(stage.path).relative_to(ROOT)}:{stage.addressing.split(':')[-1]}",
                              stage.cmd, deps))
    return found


STAGES = stages()


def test_every_dvc_file_is_read():
    read = {name.split(":")[0] for name, _, _ in STAGES}
    assert {str(p) for p in DVC_FILES} <= read
    assert len(STAGES) > 20
    assert ROOT in PROJECTS and len(PROJECTS) > 1


def test_closure_follows_lazy_imports(tmp_path):
    # pipeline.perception.track imports `observed` inside run(): the closure has it
    files = {str(f.relative_to(ROOT)) for f in closure("pipeline.perception.track")}
    assert "pipeline/perception/observed.py" in files
    assert "pipeline/layout.py" in files or "pipeline/io.py" in files


@pytest.mark.parametrize("name,cmd,deps", STAGES, ids=[s[0] for s in STAGES])
def test_deps_cover_imports(name, cmd, deps):
    commands = commands_of(cmd)
    for c in commands:
        assert c in COMMANDS, f"{name}: `python -m pipeline {c}` is not a command of pipeline/cli.py"
    missing = set()
    for c in commands:
        for f in closure(COMMANDS[c][0]):
            if not any(f == d or d in f.parents for d in deps):
                missing.add(str(f.relative_to(ROOT)))
    assert not missing, f"{name}: deps miss {sorted(missing)}"
