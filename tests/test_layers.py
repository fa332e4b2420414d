"""The core packages import one way only: no loop between them, and nothing from the web or the
database (docs: the layering in the README)."""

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


@pytest.mark.parametrize("order", [CORE, CORE[::-1]], ids=["bottom-up", "top-down"])
def test_every_core_module_imports_in_a_fresh_interpreter_in_either_order(order):
    modules = [
        ".".join(("pacinglab", *path.relative_to(PACKAGE_DIR).with_suffix("").parts))
        for package in order
        for path in _modules(package)
    ]
    modules = [name.removesuffix(".__init__") for name in modules]
    code = "import importlib, sys\nfor name in sys.argv[1:]:\n    importlib.import_module(name)\n"
    done = subprocess.run(
        [sys.executable, "-c", code, *modules], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr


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
