"""What-if runs: `POST /solves/whatif` queues the table `pacinglab whatif` computes, a job
solves it with progress per row, `GET /solves/whatif/{id}` reads it; bad changes are refused
before anything is queued; authorisation, the queue limit and cancelling as for solves."""

from __future__ import annotations

import threading
from datetime import timedelta

import pytest
from sqlalchemy import update

from pacinglab.athlete_profile import parse_athlete
from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.db.base import utc_now
from pacinglab.jobs import runner
from pacinglab.jobs.queue import RecordingJobQueue
from pacinglab.jobs.reaper import reap
from pacinglab.settings import Settings
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.sensitivity import DEFAULT_CHANGES, WHAT_IF_KEYS, what_if
from pacinglab.whatifs import service as whatifs_service
from pacinglab.whatifs.models import WhatIfRun

from support.api import (
    MAX_UPLOAD_BYTES,
    SUBJECT_14,
    add_athlete,
    add_course,
    invite_person,
    make_person,
    wait_until,
)

API = "/api/v1"
WAIT_S = 30.0
CHANGES = ["cda_m2=-2%", {"parameter": "mass_kg", "change": "-1"}, "headwind_mps=+1"]
"""Two strings as `--vary` takes them and one object: cda −2 %, 1 kg lighter, 1 m/s headwind."""


def ask(client, person, athlete_id: int, course_id: int, **body):
    return client.post(
        f"{API}/solves/whatif",
        json={"athlete_id": athlete_id, "course_id": course_id, **body},
        headers=person.headers,
    )


def test_a_whatif_run_gives_the_table_of_the_core_on_the_same_request(client, runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    answer = ask(client, coach, athlete_id, course_id, options={"preset": "paper"}, vary=CHANGES)
    assert answer.status_code == 202, answer.text
    made = answer.json()
    assert answer.headers["location"] == f"{API}/solves/whatif/{made['id']}"
    assert made["vary"] == ["cda_m2=-2%", "mass_kg=-1", "headwind_mps=+1"]
    assert (made["status"], made["rows_total"], made["result"]) == ("queued", 3, None)
    done = wait_until(client, answer.headers["location"], coach.headers)
    assert done["status"] == "done", done["error"]
    assert (done["progress"], done["rows_done"]) == (1.0, 3)
    # the same table as the core on the stored course, the athlete and the options: the API
    # runs `what_if` itself, so the numbers are the same to the last digits
    with runtime.session_factory() as db_session:
        course = courses_service.road_course(db_session.get(Course, course_id))
    request = SolveRequest.from_options(
        course, parse_athlete(SUBJECT_14, source="test"), {"preset": "paper"}
    ).validate()
    table = what_if(request, made["vary"])
    result = done["result"]
    assert result["base_time_s"] == pytest.approx(table.base_time_s, rel=1e-12, abs=0)
    expected = [row.to_dict() for row in table.rows]
    assert [row["parameter"] for row in result["rows"]] == ["cda_m2", "mass_kg", "headwind_mps"]
    for got, want in zip(result["rows"], expected, strict=True):
        assert (got["parameter"], got["change"]) == (want["parameter"], want["change"])
        numbers = ("value", "total_time_s", "delta_s")
        want_numbers = [want[key] for key in numbers]
        assert [got[key] for key in numbers] == pytest.approx(want_numbers, rel=1e-12, abs=0)
    # the signs the physics gives, each worth far more than the grid's noise here: less drag
    # is faster, a headwind slower (a kilogram on a 10 m hill is within that noise)
    deltas = [row["delta_s"] for row in result["rows"]]
    assert deltas[0] < 0 and deltas[2] > 0
    assert result["rows"][1]["value"] == request.athlete.mass_kg - 1
    assert result["rows"][0]["value"] == pytest.approx(request.athlete.cda_m2 * 0.98)
    assert any("of cda_m2 is worth" in line for line in result["worth"])


def test_bad_changes_and_options_are_refused_before_anything_is_queued(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)

    def refused(loc: list, *, vary=None, options=None) -> str:
        body = {"vary": vary} if vary is not None else {}
        answer = ask(client, coach, athlete_id, course_id, options=options or {}, **body)
        assert answer.status_code == 422, answer.text
        problem = answer.json()
        assert problem["errors"][0]["loc"] == loc, problem
        return problem["detail"]

    detail = refused(["body", "vary", 1], vary=["cda_m2=-2%", "drag=-2%"])
    assert "unknown key 'drag'" in detail and ", ".join(WHAT_IF_KEYS) in detail
    assert "is not KEY=CHANGE" in refused(["body", "vary", 0], vary=["cda_m2"])
    assert "a change is a percentage" in refused(["body", "vary", 0], vary=["cda_m2=fast"])
    assert "changes nothing" in refused(["body", "vary", 0], vary=["mass_kg=0"])
    # the core's own checks of the changed problem: a percentage of no headwind, and a CdA
    # made ten times larger, which the athlete file's range refuses
    assert "percentage" in refused(["body", "vary", 0], vary=["headwind_mps=+5%"])
    assert "cda_m2" in refused(["body", "vary", 0], vary=["cda_m2=+900%"])
    unknown_object = [{"parameter": "ftp_w", "change": "+5%"}]
    assert "unknown key 'ftp_w'" in refused(["body", "vary", 0], vary=unknown_object)
    refused(["body", "vary"], vary=[])
    refused(["body", "vary"], vary=["cda_m2=-1%"] * 51)
    refused(["body", "options", "preset"], options={"preset": "coarse"})
    assert queue.jobs == []
    listed = client.get(f"{API}/solves", headers=coach.headers).json()
    assert listed["total"] == 0


def test_the_default_table_who_may_ask_and_read(recorded_client) -> None:
    client, queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    other = make_person(runtime, "other@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    answer = ask(client, coach, athlete_id, course_id)
    assert answer.status_code == 202, answer.text
    made = answer.json()
    assert made["vary"] == list(DEFAULT_CHANGES) and made["rows_total"] == 14
    assert queue.jobs == [("whatif", made["id"])]
    url = answer.headers["location"]
    assert client.get(url, headers=other.headers).status_code == 404
    assert ask(client, other, athlete_id, course_id).status_code == 404
    rider = invite_person(client, runtime, coach, athlete_id, "rider@example.org")
    assert client.get(url, headers=rider.headers).json()["id"] == made["id"]
    refused = ask(client, rider, athlete_id, course_id)
    assert refused.status_code == 403, refused.text
    assert client.delete(url, headers=rider.headers).status_code == 403
    # the literal path beside `/solves/{solve_id}`: a GET of it is the POST route's 405
    beside = client.get(f"{API}/solves/whatif", headers=coach.headers)
    assert (beside.status_code, beside.headers["allow"]) == (405, "POST")
    assert (
        client.get(f"{API}/solves/whatif/{made['id'] + 1}", headers=coach.headers).status_code
        == 404
    )


def test_a_queued_run_is_cancelled_and_its_job_does_nothing(recorded_client) -> None:
    client, queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    answer = ask(client, coach, add_athlete(client, coach), add_course(client, coach))
    url = answer.headers["location"]
    assert client.delete(url, headers=coach.headers).status_code == 204
    row = client.get(url, headers=coach.headers).json()
    assert (row["status"], row["result"]) == ("cancelled", None)
    kind, whatif_id = queue.jobs[-1]
    assert runner.run_job(runtime.job_context, kind, whatif_id) is None
    # a finished run is deleted by the next DELETE
    assert client.delete(url, headers=coach.headers).status_code == 204
    assert client.get(url, headers=coach.headers).status_code == 404


def test_a_running_run_reports_each_row_and_stops_when_cancelled(
    recorded_client, monkeypatch
) -> None:
    client, queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    vary = ["cda_m2=-2%", "cda_m2=+2%", "crr=-2%"]
    answer = ask(client, coach, add_athlete(client, coach), add_course(client, coach), vary=vary)
    url = answer.headers["location"]
    first_row, cancel_sent = threading.Event(), threading.Event()
    reached: list[int] = []

    def table(_request, changes, progress):
        progress(0, len(changes))  # the base solved
        progress(1, len(changes))  # the first row
        first_row.set()
        assert cancel_sent.wait(WAIT_S)
        reached.append(2)
        progress(2, len(changes))  # the second row: the callback sees the cancel
        reached.append(3)  # never reached

    monkeypatch.setattr(whatifs_service, "what_if", table)
    outcome: list[str | None] = []
    kind, whatif_id = queue.jobs[-1]
    worker = threading.Thread(
        target=lambda: outcome.append(runner.run_job(runtime.job_context, kind, whatif_id))
    )
    worker.start()
    assert first_row.wait(WAIT_S)
    running = client.get(url, headers=coach.headers).json()
    # one row of three solved, after the base: 2 of the 4 solves
    assert (running["status"], running["rows_done"], running["progress"]) == ("running", 1, 0.5)
    assert client.delete(url, headers=coach.headers).status_code == 204
    cancel_sent.set()
    worker.join(WAIT_S)
    assert outcome == ["cancelled"] and reached == [2]
    row = client.get(url, headers=coach.headers).json()
    assert (row["status"], row["result"], row["rows_done"]) == ("cancelled", None, 1)


def test_a_run_whose_worker_died_is_queued_again_by_the_reaper(recorded_client) -> None:
    client, _ = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    answer = ask(client, coach, add_athlete(client, coach), add_course(client, coach))
    whatif_id = answer.json()["id"]
    with runtime.session_factory() as db_session:
        assert whatifs_service.claim(db_session=db_session, whatif_id=whatif_id)
        db_session.execute(
            update(WhatIfRun)
            .where(WhatIfRun.id == whatif_id)
            .values(lease_until=utc_now() - timedelta(seconds=1))
        )
        db_session.commit()
    again = RecordingJobQueue()
    reaped = reap(runtime.session_factory, again, requeue_after_s=3600.0)
    assert reaped.expired == (("whatif", whatif_id),) and again.jobs == [("whatif", whatif_id)]
    assert client.get(answer.headers["location"], headers=coach.headers).json()["status"] == (
        "queued"
    )


@pytest.fixture
def settings(database_url: str, tmp_path) -> Settings:
    """The tests' service, with room for 2 queued jobs per coach."""
    return Settings(
        env="development",
        database_url=database_url,
        data_dir=tmp_path / "data",
        workers=2,
        max_upload_bytes=MAX_UPLOAD_BYTES,
        max_queued_per_coach=2,
    )


def test_a_whatif_run_counts_in_the_coach_queue_limit(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    solve = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id},
        headers=coach.headers,
    )
    assert solve.status_code == 202, solve.text
    assert ask(client, coach, athlete_id, course_id).status_code == 202
    full = ask(client, coach, athlete_id, course_id)
    assert full.status_code == 429, full.text
    assert full.headers["retry-after"] == "60"
    assert (
        "2 solves, what-if runs and lab tests queued and may have at most 2"
        in full.json()["detail"]
    )
    assert [kind for kind, _ in queue.jobs] == ["solve", "whatif"]
