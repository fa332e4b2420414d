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
)
"""Test modules marked `slow`: the fuzzers, those against the shooting NLP reference, and the
wheel built, installed in a new environment and served from it."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark `slow` what `make check` leaves to `make test` (`SLOW_FOLDERS`, `SLOW_MODULES`)."""
    slow = pytest.mark.slow
    for item in items:
        path = Path(str(item.fspath))
        if path.name in SLOW_MODULES or any(part in SLOW_FOLDERS for part in path.parts):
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
