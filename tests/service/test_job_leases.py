"""Job leases and the reaper (`pacinglab.db.job_rows`, `pacinglab.jobs.reaper`): a running row
whose lease expired is queued again and one whose worker renews it is left alone; queued rows
a broker may have lost are enqueued again once, not at every pass; several processes on one
database run each job once. The real worker processes are in tests/faults."""

from __future__ import annotations

import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from datetime import timedelta

import pytest
from pydantic import ValidationError

from pacinglab.db import job_rows
from pacinglab.db.base import utc_now
from pacinglab.db.job_rows import JobRows
from pacinglab.jobs.reaper import reap
from pacinglab.jobs.runner import JobContext, run_job
from pacinglab.jobs.runtime import start_runtime
from pacinglab.settings import Settings
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve

from support.service import claim, queue_solves, row, set_columns

HOUR_S = 3600.0


def test_an_expired_lease_is_requeued_and_a_live_one_left_alone(recorded_runtime) -> None:
    runtime, queue = recorded_runtime
    dead, alive = queue_solves(runtime, 2)
    claim(runtime, dead)
    claim(runtime, alive)
    claimed = row(runtime, alive)
    # the claim's lease: DEFAULT_LEASE_S from the claim, which is its first heartbeat
    assert claimed.lease_until - claimed.heartbeat_at == timedelta(seconds=job_rows.DEFAULT_LEASE_S)
    set_columns(runtime, dead, lease_until=utc_now() - timedelta(seconds=1))
    queue.jobs.clear()
    reaped = reap(runtime.session_factory, queue, requeue_after_s=HOUR_S)
    assert (reaped.expired, reaped.stale) == ((("solve", dead),), ())
    assert queue.jobs == [("solve", dead)]
    requeued = row(runtime, dead)
    assert (requeued.status, requeued.lease_until) == ("queued", None)
    assert row(runtime, alive).status == "running"
    # a second pass finds nothing: the dead one is queued now, and was enqueued just now
    assert reap(runtime.session_factory, queue, requeue_after_s=HOUR_S).expired == ()
    assert run_job(runtime.job_context, "solve", dead) == "done"


def test_a_renewed_lease_runs_from_now(recorded_runtime) -> None:
    runtime, _ = recorded_runtime
    (solve_id,) = queue_solves(runtime, 1)
    claim(runtime, solve_id)
    before = utc_now()
    with runtime.session_factory() as db_session:
        assert JobRows(Solve).renew(db_session, solve_id, 120.0)
        db_session.commit()
    renewed = row(runtime, solve_id)
    assert before <= renewed.heartbeat_at <= utc_now()
    assert renewed.lease_until - renewed.heartbeat_at == timedelta(seconds=120.0)
    set_columns(runtime, solve_id, status="cancelled")
    with runtime.session_factory() as db_session:  # only a running row holds a lease
        assert not JobRows(Solve).renew(db_session, solve_id, 120.0)


def test_queued_rows_are_enqueued_again_once_per_period(recorded_runtime) -> None:
    runtime, queue = recorded_runtime
    old, new = queue_solves(runtime, 2)
    queue.jobs.clear()
    assert reap(runtime.session_factory, queue, requeue_after_s=HOUR_S).stale == ()
    set_columns(runtime, old, created_at=utc_now() - timedelta(hours=2))
    reaped = reap(runtime.session_factory, queue, requeue_after_s=HOUR_S)
    assert reaped.stale == (("solve", old),) and queue.jobs == [("solve", old)]
    # enqueued again now: not again before another hour has passed
    assert reap(runtime.session_factory, queue, requeue_after_s=HOUR_S).stale == ()
    set_columns(runtime, old, enqueued_at=utc_now() - timedelta(hours=2))
    assert reap(runtime.session_factory, queue, requeue_after_s=HOUR_S).stale == (("solve", old),)
    assert row(runtime, new).enqueued_at is None


def test_the_heartbeat_keeps_a_long_job_from_the_reaper(
    recorded_runtime, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A 1 s lease renewed every 1/3 s: a job of 2.5 s is never seen expired by a reaper
    passing every 0.1 s, and ends done."""
    runtime, queue = recorded_runtime
    (solve_id,) = queue_solves(runtime, 1)
    started = threading.Event()

    def slow_compute(*, db_session, solve_id, progress):
        started.set()
        time.sleep(2.5)
        return solves_service.ComputedSolve({"total_time_s": 1.0}, None)

    monkeypatch.setattr(solves_service, "compute", slow_compute)
    context = JobContext(runtime.session_factory, runtime.blob_store, lease_s=1.0)
    with ThreadPoolExecutor(1) as pool:
        outcome = pool.submit(run_job, context, "solve", solve_id)
        assert started.wait(10.0)
        expired = []
        while not outcome.done():
            expired += reap(runtime.session_factory, queue, requeue_after_s=HOUR_S).expired
            time.sleep(0.1)
        assert outcome.result() == "done"
    assert expired == []
    assert row(runtime, solve_id).status == "done"


def test_two_processes_on_one_database_run_each_job_once(settings: Settings) -> None:
    """Two service runtimes (engines of their own, as two processes have) are both given
    every job, at once: each solve is claimed by exactly one, the other's job does nothing."""
    from pacinglab.db import upgrade_database
    from pacinglab.jobs.queue import RecordingJobQueue

    upgrade_database(settings)
    first = start_runtime(settings, job_queue=RecordingJobQueue(), recover=False)
    second = start_runtime(settings, job_queue=RecordingJobQueue(), recover=False)
    try:
        solve_ids = queue_solves(first, 3)
        jobs = [(context, solve_id) for solve_id in solve_ids for context in (first, second)]
        with ThreadPoolExecutor(len(jobs)) as pool:
            outcomes = list(
                pool.map(lambda job: (job[1], run_job(job[0].job_context, "solve", job[1])), jobs)
            )
    finally:
        first.close()
        second.close()
    done = Counter(solve_id for solve_id, outcome in outcomes if outcome == "done")
    assert done == Counter(solve_ids)  # each once
    assert Counter(outcome for _, outcome in outcomes) == Counter({"done": 3, None: 3})


def test_a_broker_url_that_is_not_redis_is_refused(tmp_path) -> None:
    with pytest.raises(ValidationError, match="PACINGLAB_BROKER_URL has 'amqp' where a Redis"):
        Settings(data_dir=tmp_path, broker_url="amqp://x")
    assert Settings(data_dir=tmp_path).broker_url is None  # unset: the embedded queue
