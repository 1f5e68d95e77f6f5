"""The project's import statements, read with ``ast`` (never imported): which modules of the
package a file may load, at module level and inside functions (stages import lazily).
Shared by tests/test_stage_deps.py (each stage's deps) and tests/test_imports.py (the order)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "pipeline"


def module_file(name: str) -> Path | None:
    """The file of a dotted module name of the project, or None (not ours, or not a module)."""
    if name != PACKAGE and not name.startswith(PACKAGE + "."):
        return None
    base = ROOT.joinpath(*name.split("."))
    if (base / "__init__.py").exists():
        return base / "__init__.py"
    if base.with_suffix(".py").exists():
        return base.with_suffix(".py")
    return None


def _package_of(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts if path.name == "__init__.py" else parts[:-1])


def imported_names(path: Path) -> set[str]:
    """Dotted names of every module an ``import`` anywhere in ``path`` may load."""
    return {name for name, _ in imports_with_lines(path)}


def imports_with_lines(path: Path) -> list[tuple[str, int]]:
    """(dotted name, line) of every module an ``import`` anywhere in ``path`` may load."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package_of(path).split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.append((mod, node.lineno))
            found += [(f"{mod}.{a.name}", node.lineno) for a in node.names]  # `from pkg import submodule`
    return found
