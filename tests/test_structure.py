"""The package's stages import one way (DEVELOPERS.md): model -> engine -> publish -> export -> check -> the
top level, and no two modules import each other, not even through imports deferred into a function."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "chaindyn_cli"
#: A stage may import the stages before it and itself. `errors` and the package's own __init__ (the version,
#: lazy public names) sit below every stage; every other top-level module (cli, pipeline, cache, writer,
#: identify) is above them all.
STAGE_ORDER = {"errors": 0, "": 0, "model": 1, "engine": 2, "publish": 3, "export": 4, "check": 5}
TOP = 6


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def rank(module: str) -> int:
    """The stage of a module of the package: chaindyn_cli.engine.dag -> engine's, chaindyn_cli -> 0."""
    first = module.split(".")[1] if "." in module else ""
    return STAGE_ORDER.get(first, TOP)


def imported_modules(path: Path) -> set[str]:
    """The package's modules that `path` imports anywhere (module level or inside a function)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.split(".")[0] == "chaindyn_cli"}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] != "chaindyn_cli":
                continue
            for alias in node.names:  # `from chaindyn_cli.model import budget` imports the module budget
                candidate = f"{node.module}.{alias.name}"
                is_module = (PACKAGE.parent / Path(*candidate.split("."))).with_suffix(".py").is_file()
                found.add(candidate if is_module else node.module)
    return found - {module_name(path)}


GRAPH = {module_name(path): imported_modules(path) for path in sorted(PACKAGE.rglob("*.py"))}


def test_the_graph_is_read() -> None:
    """The checks below see real edges: pipeline imports the model's budget, compare the meaning check."""
    assert "chaindyn_cli.model.budget" in GRAPH["chaindyn_cli.pipeline"]
    assert "chaindyn_cli.check.meaning" in GRAPH["chaindyn_cli.check.compare"]
    assert len(GRAPH) > 50


#: The package's __init__ names the public API lazily (its imports are for type checkers only), so importing
#: it for the version loads no stage.
FACADE = "chaindyn_cli"


@pytest.mark.parametrize("module", sorted(set(GRAPH) - {FACADE}))
def test_no_stage_imports_a_later_one(module: str) -> None:
    later = sorted(target for target in GRAPH[module] if rank(target) > rank(module))
    assert not later, f"{module} (stage {rank(module)}) imports later stages: {later}"


def test_no_import_cycles() -> None:
    """Tarjan's strongly connected components of the import graph: each must be one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        for target in sorted(GRAPH[module] & GRAPH.keys()):
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == module:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for module in sorted(GRAPH):
        if module not in index:
            visit(module)
    assert not cycles, f"modules that import each other: {cycles}"
