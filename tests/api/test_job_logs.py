"""Each job's log: a line when it starts, with its attempt, and one when it ends, with how it
ended and the time it took (the stored reason of a failure), every record made meanwhile
marked with the job; read back from standard error as the JSON format writes it."""

from __future__ import annotations

import json
import logging
import re
import time

import pytest
from sqlalchemy.exc import OperationalError

from pacinglab.errors import InputError
from pacinglab.jobs import runner
from pacinglab.logs import configure_logging
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve

from support.api import add_athlete, add_course, make_person

API = "/api/v1"


def queued_solve(client) -> tuple[int, dict[str, str]]:
    """A solve of a new athlete on a new course, queued and left there (its queue records),
    and the headers of the coach who asked for it."""
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    answer = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id},
        headers=coach.headers,
    )
    assert answer.status_code == 202, answer.text
    return answer.json()["id"], coach.headers


def run_logged(client, capsys, solve_id: int) -> tuple[str | None, list[dict], float]:
    """Run the solve's job here, logging as JSON: its outcome, the records of its job (those
    marked with it) and the wall time the run took."""
    configure_logging("info", "json")
    capsys.readouterr()
    started_s = time.monotonic()
    outcome = runner.run_job(client.app.state.runtime.job_context, "solve", solve_id)
    took_s = time.monotonic() - started_s
    records = [json.loads(line) for line in capsys.readouterr().err.splitlines()]
    return outcome, [r for r in records if "job" in r], took_s


def duration_s(message: str, pattern: str) -> float:
    match = re.fullmatch(pattern, message)
    assert match is not None, message
    return float(match.group(1))


def test_a_solve_logs_its_start_and_its_end_with_its_duration(
    recorded_client, restored_logging, capsys
) -> None:
    client, _ = recorded_client
    solve_id, _ = queued_solve(client)
    outcome, records, took_s = run_logged(client, capsys, solve_id)
    assert outcome == "done"
    assert {r["job"] for r in records} == {f"solve:{solve_id}"}
    start, end = records[0], records[-1]
    assert (start["level"], start["logger"]) == ("INFO", "pacinglab.jobs.runner")
    assert start["message"] == f"solve {solve_id} started (attempt 1)"  # its first claim
    assert (end["level"], end["logger"]) == ("INFO", "pacinglab.jobs.runner")
    logged_s = duration_s(end["message"], rf"solve {solve_id} done in (\d+\.\d\d) s")
    # the solve's own time: more than nothing (a DP over a 2 km course), at most the whole call
    assert 0.0 < logged_s <= took_s + 0.005


def test_a_failed_solve_logs_the_reason_stored_on_it_and_its_records_carry_the_job(
    recorded_client, restored_logging, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    client, _ = recorded_client
    solve_id, _ = queued_solve(client)
    reason = "the athlete cannot finish the 14 % climb at 3.2 km"

    def refused(**_):
        logging.getLogger("pacinglab.solves.service").warning("the climb is too steep")
        raise InputError(reason)

    monkeypatch.setattr(solves_service, "compute", refused)
    outcome, records, took_s = run_logged(client, capsys, solve_id)
    assert outcome == "failed"
    assert [(r["logger"], r["job"]) for r in records] == [
        ("pacinglab.jobs.runner", f"solve:{solve_id}"),
        ("pacinglab.solves.service", f"solve:{solve_id}"),  # logged inside the job
        ("pacinglab.jobs.runner", f"solve:{solve_id}"),
    ]
    pattern = rf"solve {solve_id} failed in (\d+\.\d\d) s: {re.escape(reason)}"
    assert 0.0 <= duration_s(records[-1]["message"], pattern) <= took_s + 0.005
    with client.app.state.runtime.session_factory() as db_session:
        assert db_session.get(Solve, solve_id).error == reason  # the line says what the user sees


def test_a_solve_stopped_by_the_database_is_logged_as_a_warning_and_raised(
    recorded_client, restored_logging, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    client, _ = recorded_client
    solve_id, _ = queued_solve(client)

    def dropped(**_):
        raise OperationalError("SELECT 1", {}, Exception("server closed the connection"))

    monkeypatch.setattr(solves_service, "compute", dropped)
    configure_logging("info", "json")
    capsys.readouterr()
    with pytest.raises(OperationalError):
        runner.run_job(client.app.state.runtime.job_context, "solve", solve_id)
    records = [json.loads(line) for line in capsys.readouterr().err.splitlines()]
    end = [r for r in records if r.get("job") == f"solve:{solve_id}"][-1]
    assert end["level"] == "WARNING"
    assert re.fullmatch(
        rf"solve {solve_id} stopped after \d+\.\d\d s on OperationalError", end["message"]
    )
    with client.app.state.runtime.session_factory() as db_session:
        assert db_session.get(Solve, solve_id).status == "queued"  # given back for the retry


def test_a_solve_cancelled_while_it_runs_logs_that_it_was_cancelled(
    recorded_client, restored_logging, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The coach cancels the solve after its course is prepared; the solver's next progress
    report (the real one of the job) finds the row cancelled and stops the solve there."""
    client, _ = recorded_client
    solve_id, headers = queued_solve(client)

    def cancelled_on_the_way(*, progress, **_):
        assert client.delete(f"{API}/solves/{solve_id}", headers=headers).status_code == 204
        progress(0.1)
        raise AssertionError("the progress report did not stop the cancelled solve")

    monkeypatch.setattr(solves_service, "compute", cancelled_on_the_way)
    outcome, records, took_s = run_logged(client, capsys, solve_id)
    assert outcome == "cancelled"
    pattern = rf"solve {solve_id} cancelled in (\d+\.\d\d) s"
    assert 0.0 <= duration_s(records[-1]["message"], pattern) <= took_s + 0.005
    assert records[-1]["level"] == "INFO"
