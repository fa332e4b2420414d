"""The Celery task of `pacinglab.jobs.celery_queue`, run eagerly (no broker, no worker): it
re-reads the row, runs a job once, retries a transient database error with back-off and
never the job's own failure. Real workers and Redis are in tests/faults."""

from __future__ import annotations

from collections.abc import Iterator
from datetime import timedelta

import pytest
from sqlalchemy.exc import OperationalError

from pacinglab.athletes import service as athletes_service
from pacinglab.db import upgrade_database
from pacinglab.db.base import utc_now
from pacinglab.jobs import celery_queue
from pacinglab.jobs.celery_queue import RETRY_BASE_S, TASK_NAME, make_celery
from pacinglab.settings import Settings
from pacinglab.whatifs import service as whatifs_service
from pacinglab.whatifs.models import WhatIfRun

from support.service import (
    SUBJECT_14,
    add_course,
    claim,
    make_user,
    queue_solves,
    row,
    set_columns,
    tiny_course_csv,
)


@pytest.fixture
def app(settings: Settings, monkeypatch: pytest.MonkeyPatch) -> Iterator:
    """An eager Celery app on the test's migrated database."""
    upgrade_database(settings)
    monkeypatch.setattr(celery_queue, "_worker_context", {})
    broker_settings = settings.model_copy(update={"broker_url": "memory://"})
    app = make_celery(broker_settings)
    app.conf.task_always_eager = True
    yield app


def test_the_task_is_acked_late_and_requeued_when_its_worker_is_lost(app) -> None:
    task = app.tasks[TASK_NAME]
    assert (task.acks_late, task.reject_on_worker_lost) == (True, True)
    assert app.conf.broker_transport_options["visibility_timeout"] == 6 * 3600


def test_the_task_runs_a_job_once_and_takes_over_a_dead_workers_row(app, recorded_runtime) -> None:
    """A task is a wake-up: it runs the queued job whose turn it is (here the oldest, one
    coach), whichever row it names, and is skipped when none is queued; a row left running by
    a worker whose lease expired is queued again by its task and done; a row that is gone is
    skipped."""
    runtime, _ = recorded_runtime
    first, second, third = queue_solves(runtime, 3)
    task = app.tasks[TASK_NAME]
    assert task.apply(args=("solve", first)).get() == f"solve {first} done"
    claim(runtime, third)  # a live worker runs the third
    # first is done: its task, delivered again, runs the next queued one
    assert task.apply(args=("solve", first)).get() == f"solve {second} done"
    assert task.apply(args=("solve", first)).get() == f"solve {first} skipped"
    alive = task.apply(args=("solve", third)).get()
    assert alive == f"solve {third} skipped"  # its worker's lease still runs: left alone
    set_columns(runtime, third, lease_until=utc_now() - timedelta(seconds=1))
    assert task.apply(args=("solve", third)).get() == f"solve {third} done"
    assert [row(runtime, solve_id).status for solve_id in (first, second, third)] == ["done"] * 3
    # one claim each, and the third's two (the live worker's, then the task's after it died)
    assert [row(runtime, solve_id).attempts for solve_id in (first, second, third)] == [1, 1, 2]
    assert task.apply(args=("solve", 999)).get() == "solve 999 skipped"


def test_a_transient_database_error_is_retried_and_a_failure_is_not(
    app, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[int] = []
    delays: list[float] = []
    outcomes = iter(["error", "error", "done"])

    def flaky_run_next_job(context):
        calls.append(7)
        if next(outcomes) == "error":
            raise OperationalError("SELECT 1", {}, Exception("server closed the connection"))
        return "solve", 7, "done"

    task = app.tasks[TASK_NAME]
    original_retry = task.retry

    def recording_retry(*args, **kwargs):
        delays.append(kwargs["countdown"])
        return original_retry(*args, **kwargs)

    monkeypatch.setattr(celery_queue, "run_next_job", flaky_run_next_job)
    monkeypatch.setattr(task, "retry", recording_retry)
    assert task.apply(args=("solve", 7)).get() == "solve 7 done"
    assert calls == [7, 7, 7]
    assert delays == [RETRY_BASE_S, 2 * RETRY_BASE_S]  # doubled at each retry

    calls.clear()
    monkeypatch.setattr(celery_queue, "run_next_job", lambda context: ("solve", 8, "failed"))
    assert task.apply(args=("solve", 8)).get() == "solve 8 failed"  # stored on the row, once
    failing = ValueError("a bug")

    def broken_run_next_job(context):
        calls.append(9)
        raise failing

    monkeypatch.setattr(celery_queue, "run_next_job", broken_run_next_job)
    result = task.apply(args=("solve", 9))
    assert result.failed() and result.result is failing and calls == [9]  # not retried


def test_with_a_broker_url_the_service_sends_its_jobs_to_celery(settings: Settings) -> None:
    """`PACINGLAB_BROKER_URL` set: the runtime's queue is Celery's, and a committed solve is a
    message on the broker's queue (the in-memory transport stands in for Redis)."""
    from pacinglab.jobs.celery_queue import CeleryJobQueue
    from pacinglab.jobs.runtime import start_runtime

    upgrade_database(settings)
    broker_settings = settings.model_copy(update={"broker_url": "memory://"})
    runtime = start_runtime(broker_settings)
    try:
        assert isinstance(runtime.job_queue, CeleryJobQueue)
        (solve_id,) = queue_solves(runtime, 1)
        with runtime.job_queue.app.connection_for_write() as connection:
            message = connection.SimpleQueue(broker_settings.job_queue).get(timeout=5)
        assert message.headers["task"] == TASK_NAME
        assert message.headers["argsrepr"] == repr(("solve", solve_id))
    finally:
        runtime.close()


def test_the_task_runs_a_whatif_run_like_a_solve(app, recorded_runtime) -> None:
    """A what-if run goes through the same task: done once with every row, then skipped."""
    runtime, queue = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = athletes_service.create(
            db_session=db_session, user=coach, name="A", profile=SUBJECT_14
        )
        course = add_course(runtime, db_session, coach, tiny_course_csv())
        run = whatifs_service.create(
            db_session=db_session,
            user=coach,
            athlete_id=athlete.id,
            course_id=course.id,
            options={"preset": "paper"},
            vary=["cda_m2=-2%", "headwind_mps=+1"],
        )
        db_session.commit()
    assert queue.jobs == [("whatif", run.id)]
    task = app.tasks[TASK_NAME]
    assert task.apply(args=("whatif", run.id)).get() == f"whatif {run.id} done"
    assert task.apply(args=("whatif", run.id)).get() == f"whatif {run.id} skipped"
    with runtime.session_factory() as db_session:
        done = db_session.get(WhatIfRun, run.id)
        assert (done.status, done.rows_done, done.progress) == ("done", 2, 1.0)
        assert [row["change"] for row in done.result["rows"]] == ["-2%", "+1"]
