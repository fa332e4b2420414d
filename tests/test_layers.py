"""The core packages import one way only: no loop between them, and nothing from the web or the
database, not even through the modules they import (docs: the layering in the README); and no
module of the service imports one that imports it back, at the top or inside a function."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import pacinglab

PACKAGE_DIR = Path(pacinglab.__file__).parent
CORE = ("physiology", "physics", "solver", "io", "analysis", "plans")
"""The core packages, each below the ones after it may use (the README's layout)."""

WEB_AND_DATABASE = ("fastapi", "starlette", "sqlalchemy", "alembic", "pydantic")


def _modules(package: str) -> list[Path]:
    return sorted((PACKAGE_DIR / package).rglob("*.py"))


def _imported(path: Path) -> set[str]:
    """Every module `path` imports, at the top or inside a function."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _module_name(path: Path) -> str:
    parts = ("pacinglab", *path.relative_to(PACKAGE_DIR).with_suffix("").parts)
    return ".".join(parts).removesuffix(".__init__")


def _is_type_checking(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and (
        (isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING")
        or (isinstance(node.test, ast.Attribute) and node.test.attr == "TYPE_CHECKING")
    )


def _runtime_imports(tree: ast.AST) -> list[tuple[str, tuple[str, ...]]]:
    """Each `import` and `from … import` that can run, at the top or inside a function (not
    those under `if TYPE_CHECKING:`, which never run): the module and the names taken."""
    found: list[tuple[str, tuple[str, ...]]] = []
    nodes = [tree]
    while nodes:
        node = nodes.pop()
        if _is_type_checking(node):
            assert isinstance(node, ast.If)
            nodes.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            found.extend((alias.name, ()) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.module, tuple(alias.name for alias in node.names)))
        nodes.extend(ast.iter_child_nodes(node))
    return found


def _module_graph(sources: dict[str, str]) -> dict[str, set[str]]:
    """Module → the modules of `sources` (name → source text) it makes Python import when it
    runs: `from a.b import c` imports `a.b.c` where that is a module, and importing `a.b.c`
    from outside the package `a.b` runs `a.b` (its `__init__`) too."""
    graph: dict[str, set[str]] = {}
    for name, source in sources.items():
        inside = {".".join(name.split(".")[:end]) for end in range(1, name.count(".") + 2)}
        targets = set()
        for module, taken in _runtime_imports(ast.parse(source)):
            modules = [f"{module}.{item}" for item in taken if f"{module}.{item}" in sources]
            if len(modules) < len(taken) or not taken:
                modules.append(module)
            for target in modules:
                parts = target.split(".")
                for end in range(1, len(parts) + 1):
                    outer = ".".join(parts[:end])
                    if outer in sources and (outer == target or outer not in inside):
                        targets.add(outer)
        graph[name] = targets - {name}
    return graph


def _service_sources() -> dict[str, str]:
    return {
        _module_name(path): path.read_text(encoding="utf-8")
        for path in sorted(PACKAGE_DIR.rglob("*.py"))
    }


def _package_graph() -> dict[str, set[str]]:
    """Core package → the other core packages its modules import."""
    graph = {}
    for package in CORE:
        used = set()
        for path in _modules(package):
            for name in _imported(path):
                parts = name.split(".")
                if parts[0] == "pacinglab" and len(parts) > 1 and parts[1] in CORE:
                    used.add(parts[1])
        graph[package] = used - {package}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A loop in the graph (its packages in order, the first repeated at the end), or None."""
    state: dict[str, str] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = "open"
        stack = [*path, node]
        for target in sorted(graph[node]):
            if state.get(target) == "open":
                return [*stack[stack.index(target) :], target]
            if target not in state:
                found = visit(target, stack)
                if found:
                    return found
        state[node] = "done"
        return None

    for start in sorted(graph):
        if start not in state:
            found = visit(start, [])
            if found:
                return found
    return None


def test_the_module_graph_counts_imports_in_functions_and_packages_run_on_the_way():
    sources = {
        "pacinglab.a": "from pacinglab.b import helper\n",
        "pacinglab.b": "def helper():\n    from pacinglab.c import thing\n",
        "pacinglab.c": "import typing\nif typing.TYPE_CHECKING:\n    import pacinglab.a\n",
        "pacinglab.d": "from pacinglab.e import f\n",
        "pacinglab.e": "from pacinglab.e.f import g\n",
        "pacinglab.e.f": "import pacinglab.d\n",
    }
    graph = _module_graph(sources)
    assert graph["pacinglab.a"] == {"pacinglab.b"}
    assert graph["pacinglab.b"] == {"pacinglab.c"}  # inside a function: it runs when called
    assert graph["pacinglab.c"] == set()  # under TYPE_CHECKING: it never runs
    assert graph["pacinglab.d"] == {"pacinglab.e", "pacinglab.e.f"}
    assert graph["pacinglab.e"] == {"pacinglab.e.f"}  # its own package is running already
    assert _cycle(graph) == ["pacinglab.d", "pacinglab.e", "pacinglab.e.f", "pacinglab.d"]


def test_no_module_imports_one_that_imports_it_back():
    """A loop of imports (`solver.solve` → `solver.warmup` → `solver.solve`, once) works only
    while each module of it is first imported from the right end: a module-level import
    moved, or a new entry point, and one of them finds the other half-made."""
    loop = _cycle(_module_graph(_service_sources()))
    assert loop is None, f"these modules import in a loop: {' → '.join(loop or ())}"


def test_the_cycle_finder_finds_a_loop_of_two_and_of_three():
    # the io ↔ physics loop this guards against, and a longer one
    assert _cycle({"io": {"physics"}, "physics": {"io"}}) == ["io", "physics", "io"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_core_package_imports_one_that_imports_it_back():
    graph = _package_graph()
    assert _cycle(graph) is None, f"the core packages import in a loop: {_cycle(graph)}"
    # io reads course files into physics courses; physics knows nothing of files
    assert "physics" in graph["io"]
    assert "io" not in graph["physics"]
    assert not graph["physiology"] & {"physics", "solver", "io", "analysis"}
    assert "analysis" not in graph["solver"]


def test_the_core_imports_nothing_of_the_web_or_the_database():
    offending = [
        f"{path.relative_to(PACKAGE_DIR)} imports {name}"
        for package in CORE
        for path in _modules(package)
        for name in _imported(path)
        if name.split(".")[0] in WEB_AND_DATABASE
    ]
    assert offending == []


def _reached(graph: dict[str, set[str]], start: str) -> dict[str, str | None]:
    """Every module `start` leads Python to import, each with the one that imported it."""
    came_from: dict[str, str | None] = {start: None}
    waiting = [start]
    while waiting:
        module = waiting.pop()
        for target in sorted(graph[module]):
            if target not in came_from:
                came_from[target] = module
                waiting.append(target)
    return came_from


def test_nothing_the_core_imports_imports_the_web_or_the_database():
    """Not through another module either (`solver.request` once took pydantic in through the
    athlete file's model), at the top or inside a function."""
    sources = _service_sources()
    graph = _module_graph(sources)
    offending = []
    for start in sorted(name for name in graph if name.partition(".")[2].split(".")[0] in CORE):
        came_from = _reached(graph, start)
        for module in came_from:
            used = {name.split(".")[0] for name, _ in _runtime_imports(ast.parse(sources[module]))}
            for package in sorted(used & set(WEB_AND_DATABASE)):
                chain = [module]
                while came_from[chain[-1]] is not None:
                    chain.append(came_from[chain[-1]])
                offending.append(f"{' → '.join(reversed(chain))} imports {package}")
    assert offending == []


@pytest.mark.parametrize("order", [CORE, CORE[::-1]], ids=["bottom-up", "top-down"])
def test_every_core_module_imports_in_a_fresh_interpreter_in_either_order(order):
    modules = [
        ".".join(("pacinglab", *path.relative_to(PACKAGE_DIR).with_suffix("").parts))
        for package in order
        for path in _modules(package)
    ]
    modules = [name.removesuffix(".__init__") for name in modules]
    code = (
        "import importlib, sys\n"
        "for name in sys.argv[1:]:\n"
        "    importlib.import_module(name)\n"
        f"print(sorted({{name.split('.')[0] for name in sys.modules}} & {set(WEB_AND_DATABASE)!r}))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, *modules], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]", f"importing the core loaded {done.stdout.strip()}"


def test_checking_a_solve_request_never_loads_numba():
    """The grids live apart from the kernels (`pacinglab.solver.grid`): the API's and the CLI's
    checks of a request, and a refusal of a bad one, load no Numba (a fresh interpreter)."""
    code = """
import sys
import numpy as np
from pacinglab.athlete_profile import parse_athlete
from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.solver.request import SolveRequest

course = Course(distance_m=np.arange(0.0, 2001.0, 100.0), elevation_m=np.zeros(21))
athlete = parse_athlete({"name": "S14", "cp_w": 242.0, "awc_j": 7841.0})
SolveRequest.from_options(course, athlete, {"preset": "fine", "v_nodes": 30}).validate()
try:
    SolveRequest.from_options(course, athlete, {"preset": "coarse"}).validate()
except InputError:
    pass
print("numba" in sys.modules)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
