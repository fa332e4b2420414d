"""A coach's queue is bounded (`PACINGLAB_MAX_QUEUED_PER_COACH`: 429 with `Retry-After`, the
request refused whole), and a request identical to a done solve reuses its result."""

from __future__ import annotations

from pathlib import Path

import pytest

from pacinglab.jobs import runner
from pacinglab.jobs.limits import QUEUE_FULL_RETRY_AFTER_S
from pacinglab.jobs.runtime import job_owner
from pacinglab.settings import Settings
from pacinglab.solves import service as solves_service

from support.api import (
    MAX_UPLOAD_BYTES,
    add_athlete,
    add_course,
    assert_problem,
    count_solve_runs,
    make_person,
    three_minute_test_fit,
    upload_test,
    wait_until,
)

API = "/api/v1"
LIMIT = 3


@pytest.fixture
def settings(database_url: str, tmp_path: Path) -> Settings:
    """The tests' service, with room for LIMIT queued jobs per coach."""
    return Settings(
        env="development",
        database_url=database_url,
        data_dir=tmp_path / "data",
        workers=2,
        max_upload_bytes=MAX_UPLOAD_BYTES,
        max_queued_per_coach=LIMIT,
    )


def ask(client, person, athlete_id: int, course_id: int, **options):
    return client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "options": options},
        headers=person.headers,
    )


def total(client, person, **query) -> int:
    return client.get(f"{API}/solves", params=query, headers=person.headers).json()["total"]


def test_the_queue_limit_refuses_the_next_submission_whole(recorded_client, tmp_path) -> None:
    client, queue = recorded_client  # jobs stay queued
    coach, other = (make_person(client.app.state.runtime, e) for e in ("c@x.org", "o@x.org"))
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    for temperature_c in (10.0, 11.0):
        assert ask(client, coach, athlete_id, course_id, temperature_c=temperature_c).is_success
    # a batch of 2 with 2 queued would make 4 > 3: refused whole, none written
    batch = client.post(
        f"{API}/solves/batch",
        json={"pairs": [{"athlete_id": athlete_id, "course_id": course_id}] * 2},
        headers=coach.headers,
    )
    document = assert_problem(batch, 429, "2 solves would make 4")
    assert document["type"] == "urn:pacinglab:problem:queue-full"
    assert batch.headers["Retry-After"] == str(QUEUE_FULL_RETRY_AFTER_S)
    assert total(client, coach) == 2 and len(queue.jobs) == 2
    # the third fits exactly; the fourth is one too many
    assert ask(client, coach, athlete_id, course_id, temperature_c=12.0).is_success
    refused = ask(client, coach, athlete_id, course_id, temperature_c=13.0)
    assert_problem(
        refused, 429, "you have 3 solves, what-if runs and lab tests queued and may have at most 3"
    )
    assert refused.headers["Retry-After"] == str(QUEUE_FULL_RETRY_AFTER_S)
    # lab tests count in the same queue
    upload = upload_test(
        client, athlete_id, "3mt.fit", three_minute_test_fit(tmp_path), coach.headers
    )
    assert_problem(upload, 429, "this lab test would make 4")
    assert client.get(f"{API}/tests", headers=coach.headers).json()["total"] == 0
    assert total(client, coach) == 3 and len(queue.jobs) == 3
    # the limit is per coach: another coach still has room
    own_athlete, own_course = add_athlete(client, other), add_course(client, other)
    assert ask(client, other, own_athlete, own_course).status_code == 202
    # a started job leaves the queue and makes room again
    with client.app.state.runtime.session_factory() as db_session:
        assert solves_service.claim(db_session=db_session, solve_id=queue.jobs[0][1])
        db_session.commit()
    assert ask(client, coach, athlete_id, course_id, temperature_c=13.0).status_code == 202


def test_identical_requests_reuse_the_done_result(client, runtime, monkeypatch) -> None:
    runs = count_solve_runs(monkeypatch)
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    options = {"preset": "paper", "temperature_c": 25.0}
    first = ask(client, coach, athlete_id, course_id, **options).json()
    assert job_owner(runtime.session_factory, "solve", first["id"]) == coach.user_id
    done = wait_until(client, f"{API}/solves/{first['id']}", coach.headers)
    assert done["status"] == "done" and done["reused_from_solve_id"] is None
    assert runs == [first["id"]]

    # the same request: a new row, done in the answer itself, the DP not run again
    again = ask(client, coach, athlete_id, course_id, **options)
    assert again.status_code == 202
    reused = again.json()
    assert reused["id"] != first["id"] and reused["status"] == "done"
    assert reused["progress"] == 1.0 and reused["reused_from_solve_id"] == first["id"]
    assert reused["result"]["provenance"]["reused_from_solve_id"] == first["id"]
    assert reused["total_time_s"] == done["total_time_s"]  # a copy, to the last bit
    assert reused["result"]["power_w"] == done["result"]["power_w"]
    runtime.job_queue.wait_idle(10.0)
    assert runs == [first["id"]]
    # its plan downloads like any done solve's
    plan = client.get(f"{API}/solves/{reused['id']}/plan?format=csv", headers=coach.headers)
    assert plan.status_code == 200
    assert (
        plan.content
        == client.get(f"{API}/solves/{first['id']}/plan?format=csv", headers=coach.headers).content
    )

    # a changed option is another problem: it runs
    warmer = ask(client, coach, athlete_id, course_id, **{**options, "temperature_c": 26.0})
    assert warmer.json()["status"] == "queued"
    assert (
        wait_until(client, f"{API}/solves/{warmer.json()['id']}", coach.headers)[
            "reused_from_solve_id"
        ]
        is None
    )
    # so does a changed athlete profile
    changed = client.patch(
        f"{API}/athletes/{athlete_id}", json={"cp_w": 250.0}, headers=coach.headers
    )
    assert changed.status_code == 200, changed.text
    stronger = ask(client, coach, athlete_id, course_id, **options).json()
    assert stronger["status"] == "queued"
    stronger_done = wait_until(client, f"{API}/solves/{stronger['id']}", coach.headers)
    assert stronger_done["total_time_s"] < done["total_time_s"]  # more CP, faster
    assert runs == [first["id"], warmer.json()["id"], stronger["id"]]


def test_a_batch_reuses_its_done_solves_and_queues_the_rest(recorded_client) -> None:
    """With a done solve in store, a batch repeating it gets it done at once, and only the
    solves that run count against the queue limit."""
    client, queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    first = ask(client, coach, athlete_id, course_id).json()
    assert runner.run_job(runtime.job_context, "solve", first["id"]) == "done"
    other_course = add_course(client, coach)
    pairs = [{"athlete_id": athlete_id, "course_id": c} for c in (course_id, other_course)]
    answer = client.post(f"{API}/solves/batch", json={"pairs": pairs}, headers=coach.headers)
    assert answer.status_code == 202, answer.text
    statuses = [solve["status"] for solve in answer.json()["solves"]]
    assert statuses == ["done", "queued"]
    assert [kind_id[1] for kind_id in queue.jobs] == [first["id"], answer.json()["solves"][1]["id"]]


def test_a_retry_is_a_new_job_counted_against_the_queue(recorded_client, tmp_path) -> None:
    """A test failed by exhaustion (its attempts spent), run again: refused whole while the
    coach's queue is full, then queued afresh, from no attempts and handed to the queue now,
    so that the first worker death of the new run is not its last."""
    from datetime import timedelta

    from pacinglab.db.base import utc_now
    from pacinglab.labtests import service as labtests_service
    from pacinglab.labtests.models import LabTest

    client, queue = recorded_client  # jobs stay queued
    runtime = client.app.state.runtime
    coach = make_person(runtime, "c@x.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    upload = upload_test(
        client, athlete_id, "3mt.fit", three_minute_test_fit(tmp_path), coach.headers
    )
    assert upload.status_code == 202, upload.text
    test_id = upload.json()["id"]
    long_ago = utc_now() - timedelta(days=2)
    with runtime.session_factory() as db_session:
        test = db_session.get(LabTest, test_id)
        test.status, test.error, test.attempts = "failed", "worker lost 3 times", 3
        test.created_at = test.enqueued_at = test.started_at = test.finished_at = long_ago
        db_session.commit()
    for temperature_c in (10.0, 11.0, 12.0):
        assert ask(client, coach, athlete_id, course_id, temperature_c=temperature_c).is_success
    url = f"{API}/tests/{test_id}"
    full = client.post(f"{url}/retry", headers=coach.headers)
    assert_problem(full, 429, "running this lab test again would make 4")
    assert full.headers["Retry-After"] == str(QUEUE_FULL_RETRY_AFTER_S)
    kept = client.get(url, headers=coach.headers).json()
    assert (kept["status"], kept["error"]) == ("failed", "worker lost 3 times")
    with runtime.session_factory() as db_session:
        assert db_session.get(LabTest, test_id).attempts == 3  # nothing changed
        assert solves_service.claim(db_session=db_session, solve_id=queue.jobs[0][1])
        db_session.commit()
    retried = client.post(f"{url}/retry", headers=coach.headers)
    assert retried.status_code == 202, retried.text
    assert retried.json()["status"] == "queued" and retried.json()["started_at"] is None
    with runtime.session_factory() as db_session:
        test = db_session.get(LabTest, test_id)
        assert test.attempts == 0 and test.lease_until is None and test.finished_at is None
        assert utc_now() - test.enqueued_at < timedelta(minutes=1)
    assert queue.jobs[-1] == (labtests_service.JOB_KIND, test_id)  # handed to the queue again
