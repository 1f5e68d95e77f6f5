"""Imports flow one way: down the pipeline's order, never back up, never in a cycle.

The units are the package's subpackages and top-level modules (``pipeline.capture``,
``pipeline.io`` ...). Every ``import`` of every module (at module level and inside functions,
read with ``ast``: nothing is imported) gives an edge from the importing unit to the imported
one; a unit may import only units before it in ORDER.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

from tests.project_imports import PACKAGE, ROOT, imports_with_lines

# The order the data flows in, bottom first. At the bottom, what every stage shares: errors,
# the paper's numbers, the 28-column layout, file I/O, provenance, worker processes, output
# checks, params and the MSE% scores (training logs them, evaluation reports them). `dataset`
# sits below the stages that capture and track because it holds the tables' formats
# (frames.parquet's columns, the parquet tables, the normalisation) that they write and
# capture's statistics read back. Then the stages in their order: simulate, capture (babble,
# observe), perceive (track), models, train, evaluate, control (imitate), report, the model
# comparison's params, the headline, and the dispatcher.
ORDER = (
    "errors", "paper", "layout", "io", "provenance", "workers", "outputs", "params", "metrics", "seeds",
    "dataset", "simulation", "capture", "perception", "models", "training", "evaluation", "control",
    "report", "comparison", "headline", "experiments", "cli", "__main__",
)

Graph = dict[str, dict[str, list[str]]]  # unit -> imported unit -> where ("file:line")


def unit_of(name: str) -> str | None:
    """The unit of a dotted module name of the package (``pipeline.capture.config`` -> ``capture``)."""
    parts = name.split(".")
    return parts[1] if parts[0] == PACKAGE and len(parts) > 1 else None


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def package_graph(root: Path = ROOT / PACKAGE) -> Graph:
    """The unit-level import graph of every module under ``root``."""
    graph: Graph = defaultdict(lambda: defaultdict(list))
    for path in sorted(root.rglob("*.py")):
        src = unit_of(module_name(path))
        for name, line in imports_with_lines(path):
            dst = unit_of(name)
            where = f"{path.relative_to(ROOT)}:{line}"
            if src and dst and dst != src and where not in graph[src][dst]:
                graph[src][dst].append(where)
    return graph


def cycles(graph: Graph) -> list[list[str]]:
    """The strongly connected components of more than one unit (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(set(graph) | {w for deps in graph.values() for w in deps}):
        if v not in index:
            visit(v)
    return found


def upward(graph: Graph, order) -> list[str]:
    """Each import of a unit at or after the importer's place in ``order``, with where it is."""
    rank = {u: i for i, u in enumerate(order)}
    return [f"{src} -> {dst} ({', '.join(where)})"
            for src, deps in sorted(graph.items()) for dst, where in sorted(deps.items())
            if rank[dst] >= rank[src]]


def units(root: Path = ROOT / PACKAGE) -> set[str]:
    return {p.stem if p.is_file() else p.name for p in root.iterdir()
            if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").exists()}


GRAPH = package_graph()


def test_every_unit_has_its_place_in_the_order():
    assert len(ORDER) == len(set(ORDER))
    assert units() == set(ORDER), f"not in ORDER: {sorted(units() - set(ORDER))}; gone: {sorted(set(ORDER) - units())}"


def test_the_graph_is_read_from_every_kind_of_import():
    # module level (evaluate -> models), inside a function (report.stage -> models)
    assert any("pipeline/evaluation/evaluate.py" in w for w in GRAPH["evaluation"]["models"])
    assert "models" in GRAPH["report"]
    assert any("pipeline/report/stage.py" in w for w in GRAPH["report"]["models"])


def test_no_cycle_between_units():
    assert cycles(GRAPH) == []


def test_no_import_runs_back_up_the_order():
    assert upward(GRAPH, ORDER) == []


def test_the_checks_find_a_cycle_and_an_upward_import():
    tiny = {"a": {"b": ["a.py:1"]}, "b": {"c": ["b.py:2"]}, "c": {"a": ["c.py:3"]}, "d": {"a": ["d.py:4"]}}
    assert cycles(tiny) == [["a", "b", "c"]]
    assert upward(tiny, ("a", "b", "c", "d")) == ["a -> b (a.py:1)", "b -> c (b.py:2)"]
    clean = {"b": {"a": ["b.py:1"]}, "c": {"a": ["c.py:1"], "b": ["c.py:2"]}}
    assert cycles(clean) == [] and upward(clean, ("a", "b", "c")) == []


def test_the_graph_of_a_synthetic_package(tmp_path, monkeypatch):
    import tests.test_imports as T
    import tests.project_imports as PI

    pkg = tmp_path / PACKAGE
    (pkg / "low").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "low" / "__init__.py").write_text("")
    (pkg / "low" / "x.py").write_text("def f():\n    from pipeline.high import y\n")  # lazy, and upward
    (pkg / "high.py").write_text("from pipeline.low import x\nfrom . import low\n")
    monkeypatch.setattr(PI, "ROOT", tmp_path)
    monkeypatch.setattr(T, "ROOT", tmp_path)
    graph = T.package_graph(pkg)
    assert {k: sorted(v) for k, v in graph.items()} == {"low": ["high"], "high": ["low"]}
    assert cycles(graph) == [["high", "low"]]
    assert upward(graph, ("low", "high")) == ["low -> high (pipeline/low/x.py:2)"]
