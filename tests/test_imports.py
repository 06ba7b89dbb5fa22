"""The import graph of gaitlab/ (read with ast): one way, no cycles, few local imports.

Data flows config -> instantiate -> run -> records -> Parquet -> analysis, and so do the
imports: no module imports one that imports it back (directly or around a circle), and
nothing outside gaitlab/tasks/, gaitlab/cli.py and gaitlab/doctables.py (the docs' generated
pages, which run gaitlab commands) imports gaitlab.tasks. Imports inside
functions are kept for heavy optional libraries only.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "gaitlab"
#: What a function may import locally: libraries that are slow to import or optional
#: (gaitlab.kernel is the numba kernel and gaitlab.optim.compiled the optimisers' numba steps,
#: gaitlab.numba_cache imports numba, gaitlab.sim MuJoCo, gaitlab.plots matplotlib; cocoex
#: is optional, for objective=bbob, and the peer libraries of gaitlab.peers are in the peers
#: extra, cma and nevergrad taking over 2 s to import; pandas, about 0.8 s, by what reads or
#: writes tables, so that a sweep that only skips complete jobs never imports it: see
#: gaitlab.io).
HEAVY = (
    "pandas",
    "cocoex",
    "pygmo",
    "pymoo",
    "optuna",
    "nevergrad",
    "cma",
    "matplotlib",
    "mujoco",
    "numba",
    "gaitlab.kernel",
    "gaitlab.optim.compiled",
    "gaitlab.numba_cache",
    "gaitlab.sim",
    "gaitlab.plots",
    "gaitlab.cli",  # the console script imports it where a SIGINT can be caught
    "tqdm",
    "PIL",
)


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports(path: Path) -> list[tuple[str, bool, int]]:
    """(imported module, inside a function?, line) for each import of a file; names
    imported from a package are taken as its submodules when they are modules."""
    tree = ast.parse(path.read_text())
    local_lines = {
        node.lineno
        for func in ast.walk(tree)
        if isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef))
        for node in ast.walk(func)
        if isinstance(node, (ast.Import, ast.ImportFrom))
    }
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno in local_lines, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                target = sub if sub in MODULES else node.module
                found.append((target, node.lineno in local_lines, node.lineno))
    return found


def graph() -> dict[str, set[str]]:
    edges: dict[str, set[str]] = {}
    for name, path in MODULES.items():
        targets = set()
        for target, _, _ in imports(path):
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if target and target != name and target.startswith("gaitlab"):
                targets.add(target)
        edges[name] = targets
    return edges


def cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the graph as a list of modules, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_graph_sees_the_known_edges() -> None:
    edges = graph()
    assert "gaitlab.registry" in edges["gaitlab.config"]
    assert "gaitlab.tasks.common" in edges["gaitlab.tasks.optimize"]
    assert "gaitlab.layout" in edges["gaitlab.sweepdata"]


def test_no_import_cycles() -> None:
    found = cycle(graph())
    assert found is None, "import cycle: " + " -> ".join(found)


def test_cycle_finder_finds_a_cycle() -> None:
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b"}, "b": set()}) is None


def test_only_tasks_and_cli_import_tasks() -> None:
    # gaitlab.doctables stands beside the CLI: it runs gaitlab commands for the docs.
    allowed = ("gaitlab.tasks", "gaitlab.cli", "gaitlab.doctables")
    offenders = [
        f"{name} imports {target}"
        for name, targets in graph().items()
        if not name.startswith(allowed)
        for target in targets
        if target.startswith("gaitlab.tasks")
    ]
    assert not offenders, offenders


@pytest.mark.parametrize("name", sorted(MODULES))
def test_function_local_imports_only_for_heavy_libraries(name: str) -> None:
    local = [
        f"{name}:{line} imports {target}"
        for target, inside, line in imports(MODULES[name])
        if inside and not target.startswith(HEAVY)
    ]
    assert not local, local
