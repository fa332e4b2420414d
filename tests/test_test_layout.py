"""No test module imports another test module or a conftest: what tests share lives in
`tests/support`, and fixtures reach their tests through pytest."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS_DIR = Path(__file__).resolve().parent


def _is_test_module(path: Path) -> bool:
    return path.name.startswith("test_") or path.name == "conftest.py"


def _module_files(root: Path, dotted: list[str]) -> list[Path]:
    """The files of `root` that the module path `dotted` names (a module or a package)."""
    if not dotted:
        return []
    if dotted[0] == "tests":  # `tests.api.x`, where the checkout itself is on the path
        dotted = dotted[1:]
    candidates = [root.joinpath(*dotted).with_suffix(".py"), root.joinpath(*dotted, "__init__.py")]
    return [path for path in candidates if dotted and path.is_file()]


def _imported_files(root: Path, path: Path, node: ast.Import | ast.ImportFrom) -> list[Path]:
    """The files of `root` that one import statement of `path` loads (`root` is on the path,
    as pytest puts it for the tests' rootdir conftest)."""
    if isinstance(node, ast.Import):
        return [f for alias in node.names for f in _module_files(root, alias.name.split("."))]
    package = list(path.relative_to(root).parent.parts)
    base = package[: len(package) - node.level + 1] if node.level else []
    module = [*base, *(node.module.split(".") if node.module else [])]
    names = [[*module, alias.name] for alias in node.names]  # `from api import test_x`
    return [f for dotted in (module, *names) for f in _module_files(root, dotted)]


def imports_of_test_modules(root: Path) -> list[str]:
    """`file:line imports name` for each import, in any module under `root`, of a test module
    (`test_*.py`) or a conftest."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import | ast.ImportFrom):
                for target in _imported_files(root, path, node):
                    if _is_test_module(target):
                        where = path.relative_to(root)
                        found.append(f"{where}:{node.lineno} imports {target.relative_to(root)}")
    return found


def test_no_test_module_imports_another_test_module_or_a_conftest():
    assert imports_of_test_modules(TESTS_DIR) == []


def test_the_finder_finds_each_way_of_importing_a_test_module(tmp_path: Path):
    # a tree as tests/ is: a rootdir conftest, a package of tests with its own, and support
    root = tmp_path / "tests"
    root.mkdir()
    (root / "conftest.py").write_text("TABLE = {}\n")
    (root / "test_a.py").write_text("RIDER = 1\n")
    (root / "api").mkdir()
    (root / "api" / "__init__.py").write_text("")
    (root / "api" / "conftest.py").write_text("LIMIT = 1\n")
    (root / "api" / "test_b.py").write_text("def helper(): ...\n")
    (root / "support").mkdir()
    (root / "support" / "__init__.py").write_text("")
    (root / "support" / "writers.py").write_text("def write(): ...\n")
    (root / "test_uses.py").write_text(
        "from conftest import TABLE\n"
        "from test_a import RIDER\n"
        "import test_a\n"
        "from api.test_b import helper\n"
        "from api import test_b\n"
        "from tests.api.test_b import helper\n"
        "from support.writers import write\n"
        "import numpy\n"
    )
    (root / "api" / "test_c.py").write_text(
        "from .conftest import LIMIT\nfrom .test_b import helper\nfrom ..support import writers\n"
    )
    (root / "support" / "servers.py").write_text(
        "def later():\n    from api.conftest import LIMIT\n"
    )
    assert imports_of_test_modules(root) == [
        "api/test_c.py:1 imports api/conftest.py",
        "api/test_c.py:2 imports api/test_b.py",
        "support/servers.py:2 imports api/conftest.py",
        "test_uses.py:1 imports conftest.py",
        "test_uses.py:2 imports test_a.py",
        "test_uses.py:3 imports test_a.py",
        "test_uses.py:4 imports api/test_b.py",
        "test_uses.py:5 imports api/test_b.py",
        "test_uses.py:6 imports api/test_b.py",
    ]
