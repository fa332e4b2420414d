"""Mutation testing of the science with mutmut 3: which small changes to the code no test notices.

Not part of `make test`: a run takes 20-40 minutes on two shared cores. It copies the package
and the tests into a scratch folder (`build/mutation`), lets mutmut mutate the code named in
`MUTATE` there, runs `TESTS` against every mutant that they reach, and prints the counts and every
surviving mutant (`mutmut show NAME` in the scratch folder shows its diff). docs/mutation.md
records the last run and what became of each survivor.

Two adjustments make the run possible and change nothing the tests see:

- `NUMBA_DISABLE_JIT=1`: a Numba kernel runs as plain Python, so a mutant needs no compiling.
- mutmut leaves decorated functions alone, and with the JIT off `@njit(...)` returns the
  function unchanged, so the scratch copy drops those decorator lines and the kernels are
  mutated like any other function.

mutmut mutates inside functions only: module-level constants (`MODE_SINGULAR_SPEED_FRACTION`
and the like) are not mutated. `pacinglab/solver/solve.py:classify_modes` names one function of
a file; the solver's DP itself is too slow without the JIT to run per mutant.

Run: .venv/bin/python benchmarks/mutation.py [--max-children 2] [--time-limit-s 1500]
then, if the time limit stopped it, `--resume`; after adding tests, `--retest` tests the
survivors (and the mutants no test reached) again, with the tests and `TESTS` as they are now;
`--only PATTERN` (repeatable) limits any of the three to some functions, e.g.
`--only 'pacinglab.physiology.recovery.*'`; on a fresh run it also limits the files mutated to
those the patterns reach, and where none of them holds a Numba kernel the tests run with the
JIT on (much faster for tests that simulate rides). `--scratch DIR` runs in another folder than
build/mutation, so that two groups can be run side by side. (mutmut is in requirements.lock.)
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

MUTATE = [
    "pacinglab/physiology/",
    "pacinglab/physics/dynamics.py",
    "pacinglab/analysis/compare.py",
    "pacinglab/analysis/reasons.py",
    "pacinglab/analysis/traces.py",
    "pacinglab/solver/solve.py:classify_modes",
]
"""What is mutated: a folder, a file, or `file:function,function` (paths under backend/)."""

TESTS = [
    "tests/test_wbal.py",
    "tests/test_recovery.py",
    "tests/test_three_minute_test.py",
    "tests/test_energy_power.py",
    "tests/test_power_curve.py",
    "tests/test_dynamics.py",
    "tests/test_parameters.py",
    "tests/test_compare.py",
    "tests/test_compare_course.py",
    "tests/test_modes.py",
]
"""The tests run against the mutants (mutmut picks, per mutant, those that reach its function)."""

ROOT = Path(__file__).resolve().parent.parent
SCRATCH = ROOT / "build" / "mutation"
"""The default scratch folder; `--scratch` names another, so that two groups can be run side
by side (each run keeps its results in its own folder)."""
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc")
NJIT_LINE = re.compile(r"^\s*@(numba\.)?njit\b.*$")


def _targets() -> list[tuple[str, list[str] | None]]:
    """(path under backend/, functions or None for all) for every entry of MUTATE."""
    targets = []
    for entry in MUTATE:
        path, _, functions = entry.partition(":")
        targets.append((path, functions.split(",") if functions else None))
    return targets


def _reached(module: str, patterns: list[str]) -> bool:
    """Whether some `--only` pattern can name a mutant of `module` (all do when there are none)."""
    return not patterns or any(
        fnmatch.fnmatchcase(f"{module}.x_", pattern)
        or fnmatch.fnmatchcase(f"{module}.xǁ", pattern)
        or pattern.startswith(f"{module}.")
        for pattern in patterns
    )


def _module(path: str) -> str:
    return path.removesuffix(".py").removesuffix("/").replace("/", ".")


def _name_patterns() -> list[str]:
    """mutmut's mutant names (`module.x_function__mutmut_3`, `module.xǁClassǁmethod__mutmut_1`)
    that belong to MUTATE."""
    patterns = []
    for path, functions in _targets():
        module = _module(path)
        if functions is None:
            patterns.append(f"{module}.*")
        else:
            patterns += [f"{module}.x_{name}__mutmut_*" for name in functions]
    return patterns


def _prepare_scratch(scratch: Path, patterns: list[str]) -> bool:
    """The package under src/ (where mutmut imports mutants from), the tests, a setup.cfg.

    Only the files of MUTATE that `patterns` reach are mutated. Returns whether a Numba kernel
    is among them (its `@njit` lines dropped), in which case the tests must run without the JIT.
    """
    shutil.rmtree(scratch, ignore_errors=True)
    (scratch / "src").mkdir(parents=True)
    shutil.copytree(ROOT / "backend" / "pacinglab", scratch / "src" / "pacinglab", ignore=IGNORE)
    shutil.copytree(ROOT / "tests", scratch / "tests", ignore=IGNORE)
    only_mutate = []
    kernels = False
    for path, _ in _targets():
        target = scratch / "src" / path
        files = sorted(target.rglob("*.py")) if target.is_dir() else [target]
        for file in files:
            if not _reached(_module(str(file.relative_to(scratch / "src"))), patterns):
                continue
            lines = file.read_text().splitlines(keepends=True)
            kept = [line for line in lines if not NJIT_LINE.match(line)]
            kernels = kernels or len(kept) < len(lines)
            file.write_text("".join(kept))
            only_mutate.append(str(file.relative_to(scratch)))
    _write_config(scratch, only_mutate)
    (scratch / "jit").write_text("off" if kernels else "on")
    return kernels


def _write_config(scratch: Path, only_mutate: list[str]) -> None:
    """mutmut's setup.cfg: what it mutates and the tests it runs (`TESTS`, as they are now)."""
    config = [
        "[mutmut]",
        "source_paths=src/pacinglab",
        "only_mutate=\n" + "\n".join(f"    {path}" for path in only_mutate),
        "pytest_add_cli_args=\n    -p\n    no:cacheprovider\n    -x",
        "pytest_add_cli_args_test_selection=\n" + "\n".join(f"    {test}" for test in TESTS),
        "disable_mutation_types=string",
        "timeout_multiplier=5.0",
        "timeout_constant=10.0",
        "",
    ]
    (scratch / "setup.cfg").write_text("\n".join(config))


def _only_mutate(scratch: Path) -> list[str]:
    """The files the last fresh run in `scratch` mutated, from its setup.cfg."""
    text = (scratch / "setup.cfg").read_text().split("only_mutate=")[1].split("pytest_add")[0]
    return text.split()


def _statuses(scratch: Path) -> dict[str, str]:
    """Every mutant of MUTATE with its status (killed, survived, timeout, no tests, ...), read
    from the results mutmut keeps beside each mutated file."""
    from mutmut.stats import status_by_exit_code

    patterns = _name_patterns()
    statuses = {}
    for meta in sorted((scratch / "mutants").rglob("*.py.meta")):
        for name, code in json.loads(meta.read_text())["exit_code_by_key"].items():
            if any(fnmatch.fnmatchcase(name, pattern) for pattern in patterns):
                statuses[name] = status_by_exit_code[code]
    return statuses


def _environment(scratch: Path) -> dict[str, str]:
    """Without PYTHONPATH (the tests import the scratch copy); the JIT off where a kernel is
    mutated."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}
    if (scratch / "jit").read_text().strip() == "off":
        env["NUMBA_DISABLE_JIT"] = "1"
    return env


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-children", type=int, default=2, help="mutants tested at once")
    parser.add_argument(
        "--time-limit-s", type=float, default=1500.0, help="stop the run after this long"
    )
    again = parser.add_mutually_exclusive_group()
    again.add_argument(
        "--resume", action="store_true", help="test the mutants a stopped run did not reach"
    )
    again.add_argument(
        "--retest",
        action="store_true",
        help="copy the tests in again and test the last run's survivors against them",
    )
    parser.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="PATTERN",
        help="only the mutants whose names match (fnmatch); on a fresh run, mutmut's patterns, "
        "and only the files they reach are mutated",
    )
    parser.add_argument(
        "--scratch",
        type=Path,
        default=SCRATCH,
        help="the scratch folder of the run (default build/mutation)",
    )
    args = parser.parse_args(argv)
    scratch = args.scratch.resolve()
    if args.resume or args.retest:
        wanted = (
            {"not checked"} if args.resume else {"survived", "timeout", "suspicious", "no tests"}
        )
        names = sorted(
            name
            for name, status in _statuses(scratch).items()
            if status in wanted
            and (not args.only or any(fnmatch.fnmatchcase(name, p) for p in args.only))
        )
        if args.retest:
            for folder in (scratch / "tests", scratch / "mutants" / "tests"):
                shutil.rmtree(folder)
                shutil.copytree(ROOT / "tests", folder, ignore=IGNORE)
            _write_config(scratch, _only_mutate(scratch))
            shutil.copy(scratch / "setup.cfg", scratch / "mutants" / "setup.cfg")
    else:
        _prepare_scratch(scratch, args.only)
        names = args.only or _name_patterns()
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", str(args.max_children)]
    print(f"in {scratch}: mutmut run on {len(names)} mutants or patterns", flush=True)
    try:
        if names:
            subprocess.run(
                command + names, cwd=scratch, env=_environment(scratch), timeout=args.time_limit_s
            )
    except subprocess.TimeoutExpired:
        print(f"stopped after {args.time_limit_s:.0f} s; go on with --resume")
    statuses = _statuses(scratch)
    counts = Counter(statuses.values())
    print("mutants:", len(statuses), dict(sorted(counts.items())))
    for name, status in sorted(statuses.items()):
        if status not in ("killed", "not checked"):
            print(f"{status}: {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
