"""The service's log (`pacinglab.logs`): real records through the configured handler, read
back from standard error in both formats; the level and format from PACINGLAB_LOG_LEVEL and
PACINGLAB_LOG_FORMAT, a bad value refused naming the variable; and `pacinglab serve` in a child
process writing its own loggers' lines in the chosen format."""

from __future__ import annotations

import json
import logging
import re
import subprocess
import sys
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from pacinglab.cli.operate import log_settings
from pacinglab.logs import configure_logging, job_context

from support.servers import SERVER_START_S, environment, interrupt

TEXT_LINE = re.compile(r"(?P<time>\S+) (?P<level>[A-Z]+) (?P<logger>\S+) (?:job=(?P<job>\S+) )?")
"""A text line: time, level, logger, the job where there is one, then the message to its end."""


def text_records(err: str) -> list[dict[str, str | None]]:
    """The records of text lines, as the JSON format names their fields."""
    records = []
    for line in err.splitlines():
        match = TEXT_LINE.match(line)
        assert match is not None, f"not a log line: {line!r}"
        records.append({**match.groupdict(), "message": line[match.end() :]})
    return records


def logged_at(text: str, before: datetime, after: datetime) -> datetime:
    """The time of a record, checked to be UTC, to the millisecond, and between the two
    readings of the clock around the call that logged it."""
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z", text), text
    moment = datetime.fromisoformat(text)
    assert moment.utcoffset() == timedelta(0)
    # the record keeps its time to the millisecond, the clock readings to the microsecond
    assert before - timedelta(milliseconds=1) <= moment <= after
    return moment


def log_two_records() -> tuple[datetime, datetime]:
    """An INFO record inside job solve 42 and a WARNING after it, with the clock around them."""
    before = datetime.now(UTC)
    with job_context("solve", 42):
        logging.getLogger("pacinglab.jobs.reaper").info("enqueued again %s", "[('solve', 42)]")
    logging.getLogger("pacinglab.blobs").warning("a plain %s, no job", "warning")
    return before, datetime.now(UTC)


def test_a_text_line_reads_back_as_time_level_logger_job_and_message(
    restored_logging, capsys
) -> None:
    configure_logging("info", "text")
    before, after = log_two_records()
    inside, outside = text_records(capsys.readouterr().err)
    logged_at(inside["time"], before, after)
    assert inside == {
        "time": inside["time"],
        "level": "INFO",
        "logger": "pacinglab.jobs.reaper",
        "job": "solve:42",
        "message": "enqueued again [('solve', 42)]",
    }
    # outside the job's block the record has no job: the context variable was reset
    assert outside["job"] is None
    assert (outside["level"], outside["logger"]) == ("WARNING", "pacinglab.blobs")
    assert outside["message"] == "a plain warning, no job"
    assert logged_at(outside["time"], before, after) >= logged_at(inside["time"], before, after)


def test_a_json_line_is_one_object_with_time_level_logger_message_and_its_job(
    restored_logging, capsys
) -> None:
    configure_logging("info", "json")
    before, after = log_two_records()
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2  # one object per line
    inside, outside = (json.loads(line) for line in lines)
    logged_at(inside["time"], before, after)
    assert inside == {
        "time": inside["time"],
        "level": "INFO",
        "logger": "pacinglab.jobs.reaper",
        "message": "enqueued again [('solve', 42)]",
        "job": "solve:42",
    }
    assert set(outside) == {"time", "level", "logger", "message"}  # no job outside one
    assert outside["message"] == "a plain warning, no job"


def test_a_traceback_stays_inside_its_json_line(restored_logging, capsys) -> None:
    configure_logging("info", "json")
    try:
        {}["missing"]
    except KeyError:
        logging.getLogger("pacinglab.jobs.runner").exception("solve %d failed", 7)
    (line,) = capsys.readouterr().err.splitlines()
    record = json.loads(line)
    assert record["message"] == "solve 7 failed" and record["level"] == "ERROR"
    assert record["exception"].endswith("KeyError: 'missing'")


def test_log_level_warning_hides_info_of_the_service_and_other_libraries_log_from_warning(
    restored_logging, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PACINGLAB_LOG_LEVEL", "Warning")  # read in any case
    settings = log_settings()
    assert (settings.log_level, settings.log_format) == ("warning", "text")
    configure_logging(settings.log_level, settings.log_format)
    logging.getLogger("pacinglab.jobs.reaper").info("hidden at warning")
    logging.getLogger("uvicorn.error").info("hidden as well")
    logging.getLogger("pacinglab.jobs.reaper").warning("shown at warning")
    assert [r["message"] for r in text_records(capsys.readouterr().err)] == ["shown at warning"]

    # at the default level the service's info is shown, another library's is not: SQLAlchemy
    # and Alembic log every query and migration step at INFO
    configure_logging("info", "text")
    logging.getLogger("sqlalchemy.engine").info("SELECT 1")
    logging.getLogger("alembic.runtime.migration").warning("a migration's warning")
    logging.getLogger("pacinglab.blobs").info("removed a file")
    shown = [(r["logger"], r["message"]) for r in text_records(capsys.readouterr().err)]
    assert shown == [
        ("alembic.runtime.migration", "a migration's warning"),
        ("pacinglab.blobs", "removed a file"),
    ]


def test_configuring_again_replaces_the_handler_rather_than_doubling_the_lines(
    restored_logging, capsys
) -> None:
    configure_logging("info", "text")
    configure_logging("debug", "json")
    logging.getLogger("pacinglab").debug("once")
    (line,) = capsys.readouterr().err.splitlines()
    assert json.loads(line)["message"] == "once"


@pytest.mark.parametrize(
    ("variable", "value", "expected"),
    [
        (
            "PACINGLAB_LOG_FORMAT",
            "xml",
            "pacinglab: PACINGLAB_LOG_FORMAT: 'xml' is not a log format; use text, json",
        ),
        (
            "PACINGLAB_LOG_LEVEL",
            "loud",
            "pacinglab: PACINGLAB_LOG_LEVEL: 'loud' is not a log level; "
            "use critical, error, warning, info, debug",
        ),
    ],
)
def test_a_bad_log_setting_is_refused_in_one_line_before_the_command_runs(
    cli, monkeypatch: pytest.MonkeyPatch, tmp_path: Path, variable: str, value: str, expected: str
) -> None:
    data_dir = tmp_path / "data"
    monkeypatch.setenv("PACINGLAB_DATA_DIR", str(data_dir))
    monkeypatch.delenv("PACINGLAB_DATABASE_URL", raising=False)
    monkeypatch.setenv(variable, value)
    code, out, err = cli("db", "upgrade")
    assert code == 2
    assert err.strip() == expected and out == ""
    assert not data_dir.exists()  # refused before the migration made the database


def test_serve_writes_its_loggers_lines_as_json_at_the_level_of_its_flag(tmp_path: Path) -> None:
    """A file in the blob folder that no upload lists is removed at start (`BlobStore.sweep`)
    and logged at INFO by `pacinglab.blobs`. Under uvicorn's own logging config that line was
    never written (only uvicorn's loggers had a handler); here it is, a JSON object like every
    other line of the server's standard error, uvicorn's included. PACINGLAB_LOG_LEVEL says
    warning, and `--log-level info` wins over it."""
    pytest.importorskip("pacinglab.api.app")
    data_dir = tmp_path / "data"
    stray = data_dir / "blobs" / "ab" / ("ab" + "c" * 62)
    stray.parent.mkdir(parents=True)
    stray.write_bytes(b"an upload that never committed")
    env = environment(
        PACINGLAB_DATA_DIR=str(data_dir),
        PACINGLAB_BLOB_SWEEP_AFTER_S="0",
        PACINGLAB_LOG_FORMAT="json",
        PACINGLAB_LOG_LEVEL="warning",
    )
    log = tmp_path / "stderr.log"
    command = [sys.executable, "-m", "pacinglab.cli", "serve", "--port", "0", "--log-level", "info"]
    with log.open("w") as stream:
        server = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=stream, env=env)
    try:
        deadline = time.monotonic() + SERVER_START_S
        while "Application startup complete." not in log.read_text():
            assert server.poll() is None, log.read_text()
            assert time.monotonic() < deadline, f"no start-up in the log:\n{log.read_text()}"
            time.sleep(0.05)
    finally:
        code = interrupt(server)
    assert code == 0, log.read_text()
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert {"uvicorn.error", "pacinglab.blobs"} <= {record["logger"] for record in records}
    removed = [record for record in records if record["logger"] == "pacinglab.blobs"]
    assert [(record["level"], record["message"]) for record in removed] == [
        ("INFO", f"removed {stray}, a file of an upload that never committed")
    ]
    assert not stray.exists()
