"""Every job has a time limit (`PACINGLAB_JOB_TIME_LIMIT_S`, 600 s by default).

Before, a solve of a 10,000 km course had not ended after 90 s and nothing would have ended
it. The limit is checked where cancelling is (a solve's progress callback between its stages
and DP sweeps, a what-if run's after each row, a lab test's between its analysis stages):
with a limit of 1 ns every job passes it at its first check, so each kind ends `failed`,
with the reason, after one attempt, and is not queued again.
"""

from __future__ import annotations

import warnings

import pytest

from pacinglab.api import create_app
from pacinglab.labtests.models import LabTest
from pacinglab.settings import Settings
from pacinglab.solves.models import Solve
from pacinglab.whatifs.models import WhatIfRun

from support.api import (
    API,
    add_athlete,
    add_course,
    make_person,
    three_minute_test_fit,
    upload_test,
    wait_until,
)

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

LIMIT_S = 1e-9


@pytest.fixture
def hurried(settings: Settings):
    """A running service whose jobs may run 1 ns."""
    app = create_app(settings.model_copy(update={"job_time_limit_s": LIMIT_S}))
    with TestClient(app) as client:
        yield client


def _attempts(client, model, row_id: int) -> tuple[str, int]:
    with client.app.state.runtime.session_factory() as db_session:
        row = db_session.get(model, row_id)
        return row.status, row.attempts


def test_a_solve_past_its_time_limit_fails_saying_so_and_is_not_retried(hurried) -> None:
    coach = make_person(hurried.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(hurried, coach), add_course(hurried, coach)
    solve = hurried.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id},
        headers=coach.headers,
    )
    assert solve.status_code == 202, solve.text
    done = wait_until(hurried, solve.headers["location"], coach.headers)
    assert done["status"] == "failed"
    assert done["error"] == (
        "the solve took longer than 1e-09 s: use a coarser preset or a shorter course"
    )
    assert _attempts(hurried, Solve, done["id"]) == ("failed", 1)


def test_a_whatif_run_past_its_time_limit_fails_saying_so(hurried) -> None:
    coach = make_person(hurried.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(hurried, coach), add_course(hurried, coach)
    run = hurried.post(
        f"{API}/solves/whatif",
        json={
            "athlete_id": athlete_id,
            "course_id": course_id,
            "vary": ["cda_m2=-2%"],
            "options": {"preset": "paper"},
        },
        headers=coach.headers,
    )
    assert run.status_code == 202, run.text
    done = wait_until(hurried, run.headers["location"], coach.headers)
    assert done["status"] == "failed"
    assert done["error"] == (
        "the what-if run took longer than 1e-09 s: use a coarser preset or a shorter course"
    )
    assert _attempts(hurried, WhatIfRun, done["id"]) == ("failed", 1)


def test_a_lab_test_past_its_time_limit_fails_saying_so(hurried, tmp_path) -> None:
    coach = make_person(hurried.app.state.runtime, "coach@example.org")
    athlete_id = add_athlete(hurried, coach)
    test = upload_test(
        hurried, athlete_id, "3mt.fit", three_minute_test_fit(tmp_path), coach.headers
    )
    assert test.status_code == 202, test.text
    done = wait_until(hurried, test.headers["location"], coach.headers)
    assert done["status"] == "failed"
    assert done["error"] == (
        "the analysis took longer than 1e-09 s: upload a shorter recording, or one test per file"
    )
    assert _attempts(hurried, LabTest, done["id"]) == ("failed", 1)


def test_the_limit_is_600_s_unless_set(monkeypatch) -> None:
    monkeypatch.delenv("PACINGLAB_JOB_TIME_LIMIT_S", raising=False)
    assert Settings().job_time_limit_s == 600.0
    monkeypatch.setenv("PACINGLAB_JOB_TIME_LIMIT_S", "45")
    assert Settings().job_time_limit_s == 45.0
    monkeypatch.setenv("PACINGLAB_JOB_TIME_LIMIT_S", "0")
    with pytest.raises(ValueError, match="job_time_limit_s"):
        Settings()
