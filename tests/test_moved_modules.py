"""Module paths the docs named before a rename still import, for one release, as the very
module they moved to, and say where it went."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

MOVED = {
    "pacinglab.solver.whatif": "pacinglab.solver.sensitivity",
    "pacinglab.plans.protocols": "pacinglab.plans.lab_workouts",
}


@pytest.mark.parametrize(("old", "new"), MOVED.items())
def test_an_old_path_is_the_new_module_and_warns(old, new):
    code = (
        "import warnings, importlib\n"
        "warnings.simplefilter('error', DeprecationWarning)\n"
        f"importlib.import_module({new!r})\n"
        "try:\n"
        f"    importlib.import_module({old!r})\n"
        "except DeprecationWarning as warning:\n"
        "    print(warning)\n"
    )
    said = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert f"{old} has moved to {new}" in said
    assert importlib.import_module(old) is importlib.import_module(new)
