"""Shared test fixtures."""

import json
import logging
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from pacinglab.cli import main
from pacinglab.logs import SERVICE_LOGGERS

from support.subjects import SHARED_DATA, TABLE_II

SLOW_FOLDERS = ("browser", "faults")
"""Test folders marked `slow`: a real browser, and processes killed and restarted."""
SLOW_MODULES = (
    "test_fuzz_api.py",
    "test_fuzz_readers.py",
    "test_solver.py",
    "test_insights.py",
    "test_wheel_install.py",
    "test_cli_operator.py",
    "test_login_throttle.py",
    "test_logs.py",
    "test_solver_target_time.py",
    "test_solver_constraints.py",
    "test_solver_start.py",
    "test_finish_band.py",
    "test_speed_limits_once.py",
    "test_plan_segments.py",
    "test_descents.py",
    "test_validation.py",
    "test_virtual_elevation.py",
    "test_fig10.py",
    "test_replay.py",
    "test_layers.py",
    "test_warmup.py",
)
"""Test modules marked `slow`: the fuzzers; those against the shooting NLP reference; the
wheel built, installed in a new environment and served from it; those that start `pacinglab
serve` and talk to it over the network (the operator commands, the login throttle behind a
proxy, the service's log lines); the solver's accuracy sweeps, dozens of DP solves each
(targets, caps, start states, the finish band, corner limits, segmented plans); the analyses
of whole simulated rides (validation, virtual elevation, Fig. 10, replay); and those that
import the package in fresh interpreters (the layering, the compiled kernels' cache)."""
SLOW_FIXTURES = ("shared_data",)
"""A test that takes one of these fixtures is marked `slow`: it reads the real third-party
files in ../shared/data (rides, courses and lab tests of whole hours)."""
SLOW_PARAMETERS = ("postgresql",)
"""A test run with one of these parameters is marked `slow`: `make check` runs the database
tests on SQLite, `make test` on SQLite and on PostgreSQL."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark `slow` what `make check` leaves to `make test`: `SLOW_FOLDERS`, `SLOW_MODULES`,
    tests taking a fixture of `SLOW_FIXTURES` and runs with a parameter of `SLOW_PARAMETERS`."""
    slow = pytest.mark.slow
    for item in items:
        path = Path(str(item.fspath))
        callspec = getattr(item, "callspec", None)
        parameters = set(callspec.id.split("-")) if callspec is not None else set()
        if (
            path.name in SLOW_MODULES
            or any(part in SLOW_FOLDERS for part in path.parts)
            or any(name in getattr(item, "fixturenames", ()) for name in SLOW_FIXTURES)
            or parameters & set(SLOW_PARAMETERS)
        ):
            item.add_marker(slow)


@contextmanager
def logging_as_it_was() -> Iterator[None]:
    """The root logger's handlers and the levels of the service's loggers put back at the end:
    `configure_logging` (every `pacinglab` command runs it) sets them for the whole process,
    and pytest's own handlers sit on the root logger."""
    names = ("", *SERVICE_LOGGERS, "uvicorn.error", "uvicorn.access")
    handlers = logging.getLogger().handlers[:]
    levels = {name: logging.getLogger(name).level for name in names}
    try:
        yield
    finally:
        logging.getLogger().handlers[:] = handlers
        for name, level in levels.items():
            logging.getLogger(name).setLevel(level)


@pytest.fixture
def restored_logging() -> Iterator[None]:
    """For a test that configures logging: as it was, afterwards."""
    with logging_as_it_was():
        yield


@pytest.fixture
def shared_data() -> Path:
    """The folder of real third-party files; tests that need it skip when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real data folder {SHARED_DATA} is absent (it sits beside the project)")
    return SHARED_DATA


@pytest.fixture
def athlete(tmp_path: Path) -> Path:
    """An athlete.json of Table II subject 14 riding at 62 kg, in tmp_path."""
    path = tmp_path / "athlete.json"
    path.write_text(json.dumps({**TABLE_II[14], "mass_kg": 62.0}))
    return path


@pytest.fixture
def cli(capsys):
    """Run `pacinglab` in-process: cli(*argv) -> (exit code, stdout, stderr); the logging it
    configures is undone after each run."""

    def run(*argv):
        try:
            with logging_as_it_was():
                code = main([str(a) for a in argv])
        except SystemExit as exit_:  # argparse exits for --help, --version and usage errors
            code = exit_.code
        captured = capsys.readouterr()
        return code, captured.out, captured.err

    return run
