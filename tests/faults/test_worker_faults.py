"""Fault tests of the Celery job queue with real processes: `pacinglab worker` subprocesses
on a PostgreSQL schema and a Redis queue of this test's own (loopback only).

- a worker killed with SIGKILL mid-solve: its lease expires, another worker's reaper queues the
  solve again, and it completes there; every job completes exactly once;
- Redis losing its queued tasks (FLUSHDB of the test's Redis database, the stand-in for a
  restart without persistence): the reaper enqueues the still-queued rows again from the
  database, and they complete.

Each test prints a row of the table `fault | submitted | completed | lost | duplicated`: a job
is completed when its row is done with a result, lost when it is not done by the deadline, and
duplicated when more than one worker log reports it done. Skipped, saying why, when PostgreSQL
(`PACINGLAB_TEST_POSTGRES_URL`) or Redis (`PACINGLAB_TEST_REDIS_URL`, default database 15,
which the tests flush) cannot be reached.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from sqlalchemy import select, text

from pacinglab.athletes import service as athletes_service
from pacinglab.courses import service as courses_service
from pacinglab.db.revision import upgrade_to_head
from pacinglab.jobs.celery_queue import celery_queue_of
from pacinglab.jobs.runtime import Runtime, start_runtime
from pacinglab.settings import Settings
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.users import service as users_service

from support.databases import postgres_schema
from support.faults import FAULT_TABLE, rolling_course_csv
from support.servers import BACKEND, wait_until

REDIS_URL = os.environ.get("PACINGLAB_TEST_REDIS_URL", "redis://127.0.0.1:6379/15")
LEASE_S = 3.0
"""The test workers' lease: a killed worker's solve is queued again about 3 s after it died."""
JOB_DEADLINE_S = 45.0
DONE_LINE = re.compile(r"succeeded in [0-9.e-]+s: '(\w+) (\d+) done'")


def _redis_unreachable() -> str | None:
    import redis

    try:
        redis.Redis.from_url(REDIS_URL, socket_connect_timeout=2).ping()
    except Exception as error:
        return f"Redis at {REDIS_URL} is not reachable ({type(error).__name__})"
    return None


@pytest.fixture
def settings(tmp_path: Path) -> Iterator[Settings]:
    """Settings of a PostgreSQL schema and a Redis queue of this test's own, migrated."""
    reason = _redis_unreachable()
    if reason is not None:
        pytest.skip(reason)
    with postgres_schema() as (schema, url):
        values = {
            "PACINGLAB_DATABASE_URL": url,
            "PACINGLAB_DATA_DIR": str(tmp_path / "data"),
            "PACINGLAB_BROKER_URL": REDIS_URL,
            "PACINGLAB_JOB_QUEUE": f"pacinglab-{schema}",
            "PACINGLAB_JOB_LEASE_S": str(LEASE_S),
            "PACINGLAB_REAPER_INTERVAL_S": "0.5",
            "PACINGLAB_REQUEUE_AFTER_S": "2",
        }
        settings = Settings(
            **{key.removeprefix("PACINGLAB_").lower(): v for key, v in values.items()}
        )
        upgrade_to_head(settings)
        try:
            yield settings
        finally:
            _flush_redis()


def _flush_redis() -> None:
    import redis

    redis.Redis.from_url(REDIS_URL).flushdb()


def _environment(settings: Settings) -> dict[str, str]:
    return {
        **os.environ,
        "PYTHONPATH": str(BACKEND),
        "PACINGLAB_DATABASE_URL": settings.url,
        "PACINGLAB_DATA_DIR": str(settings.data_dir),
        "PACINGLAB_BROKER_URL": str(settings.broker_url),
        "PACINGLAB_JOB_QUEUE": settings.job_queue,
        "PACINGLAB_JOB_LEASE_S": str(settings.job_lease_s),
        "PACINGLAB_REAPER_INTERVAL_S": str(settings.reaper_interval_s),
        "PACINGLAB_REQUEUE_AFTER_S": str(settings.requeue_after_s),
    }


@dataclass
class Workers:
    """`pacinglab worker` processes of one test, each in its own process group."""

    settings: Settings
    log_dir: Path
    processes: list[subprocess.Popen[bytes]]

    def start(self) -> subprocess.Popen[bytes]:
        log = (self.log_dir / f"worker-{len(self.processes)}.log").open("wb")
        process = subprocess.Popen(
            [sys.executable, "-m", "pacinglab.cli", "worker", "--concurrency", "1"],
            env=_environment(self.settings),
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        self.processes.append(process)
        return process

    def kill(self, process: subprocess.Popen[bytes]) -> None:
        """SIGKILL the worker and its pool process: no chance to clean up."""
        os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=10)

    def done_reports(self) -> Counter[tuple[str, int]]:
        """How many times the workers' logs report each job done."""
        reports: Counter[tuple[str, int]] = Counter()
        for log in sorted(self.log_dir.glob("worker-*.log")):
            for kind, row_id in DONE_LINE.findall(log.read_text(errors="replace")):
                reports[kind, int(row_id)] += 1
        return reports

    def stop_all(self) -> None:
        """A warm shutdown of the workers still running (SIGTERM to the main process)."""
        for process in self.processes:
            if process.poll() is None:
                process.terminate()
        for process in self.processes:
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


@pytest.fixture
def workers(settings: Settings, tmp_path: Path) -> Iterator[Workers]:
    running = Workers(settings, tmp_path, [])
    try:
        yield running
    finally:
        running.stop_all()
        for log in sorted(tmp_path.glob("worker-*.log")):
            print(f"--- {log.name} (last lines)")
            print("\n".join(log.read_text(errors="replace").splitlines()[-15:]))


@pytest.fixture
def runtime(settings: Settings) -> Iterator[Runtime]:
    """The service's side: sessions whose committed solves go to the Celery queue."""
    _, queue = celery_queue_of(settings)
    running = start_runtime(settings, job_queue=queue, recover=False)
    try:
        yield running
    finally:
        running.close()


def submit_solves(
    runtime: Runtime, count: int, *, length_m: float, preset: str, email: str = "coach@x.org"
) -> list[int]:
    """`count` solves of Table II subject 14 on a rolling course, committed (so enqueued),
    asked for by a new coach `email`."""
    with runtime.session_factory() as db_session:
        coach = users_service.create(
            db_session=db_session,
            email=email,
            password="correct horse battery staple",
            role="coach",
        )
        athlete = athletes_service.create(
            db_session=db_session,
            user=coach,
            name="Sub 14",
            profile={
                "cp_w": 242.0,
                "awc_j": 7841.0,
                "recovery_a": 0.0772,
                "recovery_b_w": 222.5,
                "alpha_per_s": 0.0441,
            },
        )
        course = courses_service.create(
            db_session=db_session,
            blob_store=runtime.blob_store,
            user=coach,
            filename="rolling.csv",
            data=rolling_course_csv(length_m),
        )
        db_session.commit()
        solve_ids = []
        for _ in range(count):
            row = solves_service.create(
                db_session=db_session,
                user=coach,
                athlete_id=athlete.id,
                course_id=course.id,
                options={"preset": preset},
            )
            db_session.commit()
            solve_ids.append(row.id)
    return solve_ids


def statuses(runtime: Runtime, solve_ids: list[int]) -> dict[int, tuple[str, float, bool]]:
    """Each solve's status, progress and whether it has a result."""
    with runtime.session_factory() as db_session:
        rows = db_session.execute(
            select(Solve.id, Solve.status, Solve.progress, Solve.result.is_not(None)).where(
                Solve.id.in_(solve_ids)
            )
        ).all()
    return {row_id: (status, progress, has_result) for row_id, status, progress, has_result in rows}


def record(fault: str, solve_ids: list[int], runtime: Runtime, workers: Workers) -> tuple[int, int]:
    """Print the table row of this fault; returns (completed, duplicated)."""
    now = statuses(runtime, solve_ids)
    completed = sum(1 for status, _, has_result in now.values() if status == "done" and has_result)
    reports = workers.done_reports()
    duplicated = sum(1 for row_id in solve_ids if reports["solve", row_id] > 1)
    lost = len(solve_ids) - completed
    FAULT_TABLE.append((fault, len(solve_ids), completed, lost, duplicated))
    print("\nfault | submitted | completed | lost | duplicated")
    for row in FAULT_TABLE:
        print(" | ".join(str(value) for value in row))
    return completed, duplicated


def wait_and_record(fault: str, solve_ids: list[int], runtime: Runtime, workers: Workers):
    """Wait until every solve is done (JOB_DEADLINE_S), then record the table row, also when
    some were lost; returns (completed, duplicated)."""

    def all_done() -> bool:
        return all(status == "done" for status, _, _ in statuses(runtime, solve_ids).values())

    try:
        wait_until(all_done, JOB_DEADLINE_S, "every solve done")
    finally:
        counts = record(fault, solve_ids, runtime, workers)
    return counts


def test_a_worker_killed_mid_solve_leaves_it_to_another(
    settings: Settings, runtime: Runtime, workers: Workers
) -> None:
    first = workers.start()
    solve_ids = submit_solves(runtime, 3, length_m=20_000.0, preset="default")
    victim = solve_ids[0]

    def victim_in_progress() -> bool:
        status, progress, _ = statuses(runtime, [victim])[victim]
        return status == "running" and progress > 0.0

    wait_until(victim_in_progress, 30.0, f"solve {victim} running with progress on worker 0")
    workers.kill(first)
    assert statuses(runtime, [victim])[victim][0] == "running"  # the dead worker's claim stays
    workers.start()
    completed, duplicated = wait_and_record("worker SIGKILL mid-solve", solve_ids, runtime, workers)
    assert (completed, duplicated) == (3, 0)
    reports = workers.done_reports()
    assert reports["solve", victim] == 1  # done once, by the second worker
    assert f"solve {victim} done" not in (workers.log_dir / "worker-0.log").read_text()


def test_queued_jobs_the_broker_lost_are_enqueued_again(
    settings: Settings, runtime: Runtime, workers: Workers
) -> None:
    solve_ids = submit_solves(runtime, 3, length_m=4_000.0, preset="default")
    import redis

    broker = redis.Redis.from_url(REDIS_URL)
    assert broker.llen(settings.job_queue) == 3  # the three tasks wait in Redis
    broker.flushdb()  # Redis restarted without its data: the tasks are gone
    assert broker.llen(settings.job_queue) == 0
    solve_ids += submit_solves(runtime, 1, length_m=4_000.0, preset="default", email="b@x.org")
    assert broker.llen(settings.job_queue) == 1  # the service sends to the emptied Redis
    workers.start()
    completed, duplicated = wait_and_record("Redis lost queued tasks", solve_ids, runtime, workers)
    assert (completed, duplicated) == (4, 0)


def pool_process_of(worker: subprocess.Popen[bytes]) -> int:
    """The pid of the worker's one pool process (its child)."""
    children = Path(f"/proc/{worker.pid}/task/{worker.pid}/children")
    if not children.exists():
        pytest.skip("no /proc/PID/task/PID/children on this system to find the pool process")
    wait_until(lambda: children.read_text().split() != [], 30.0, "the worker's pool process")
    return int(children.read_text().split()[0])


def test_a_pool_process_killed_mid_solve_is_replaced_and_the_solve_rerun(
    settings: Settings, runtime: Runtime, workers: Workers
) -> None:
    """SIGKILL of the process running the solve, not of the worker: the worker forks a new
    pool process, rejects the lost task back to the queue (`task_reject_on_worker_lost`),
    and once the dead process's lease has expired the solve runs again, once."""
    worker = workers.start()
    solve_ids = submit_solves(runtime, 2, length_m=20_000.0, preset="default")
    victim = solve_ids[0]

    def victim_in_progress() -> bool:
        status, progress, _ = statuses(runtime, [victim])[victim]
        return status == "running" and progress > 0.0

    wait_until(victim_in_progress, 30.0, f"solve {victim} running with progress")
    os.kill(pool_process_of(worker), signal.SIGKILL)
    completed, duplicated = wait_and_record(
        "pool process SIGKILL mid-solve", solve_ids, runtime, workers
    )
    assert (completed, duplicated) == (2, 0)
    assert worker.poll() is None  # the worker itself went on
    assert "WorkerLostError" in (workers.log_dir / "worker-0.log").read_text()


def test_two_workers_share_the_queue_and_run_each_job_once(
    settings: Settings, runtime: Runtime, workers: Workers
) -> None:
    workers.start()
    workers.start()
    solve_ids = submit_solves(runtime, 6, length_m=4_000.0, preset="default")
    completed, duplicated = wait_and_record(
        "none: two workers on one queue", solve_ids, runtime, workers
    )
    assert (completed, duplicated) == (6, 0)
    logs = [log.read_text() for log in sorted(workers.log_dir.glob("worker-*.log"))]
    assert all(DONE_LINE.search(log) for log in logs)  # both took a share
    # each solve's start and end in the service's log format (Celery configured none of its
    # own), on the worker that ran it, marked with its job: its first and only start
    for solve_id in solve_ids:
        ran = [log for log in logs if f"'solve {solve_id} done'" in log]
        assert len(ran) == 1
        runner_line = rf"^\S+Z INFO pacinglab\.jobs\.runner job=solve:{solve_id} solve {solve_id} "
        assert re.search(runner_line + r"started \(attempt 1\)$", ran[0], re.MULTILINE)
        assert re.search(runner_line + r"done in \d+\.\d\d s$", ran[0], re.MULTILINE)


def test_one_worker_serves_a_second_coach_before_the_first_coachs_flood(
    settings: Settings, runtime: Runtime, workers: Workers
) -> None:
    """Coach A asks for 12 solves, then coach B for one, and one worker starts: Redis hands
    it A's 12 tasks first, but each task is a wake-up that claims the job whose turn it is in
    the database (round-robin across coaches), so B's solve is the second done, not the 13th;
    and every job is still done once."""
    a_ids = submit_solves(runtime, 12, length_m=2_000.0, preset="default", email="a@x.org")
    (b_id,) = submit_solves(runtime, 1, length_m=2_000.0, preset="default", email="b@x.org")
    import redis

    assert redis.Redis.from_url(REDIS_URL).llen(settings.job_queue) == 13  # A's tasks first
    workers.start()
    solve_ids = [*a_ids, b_id]
    completed, duplicated = wait_and_record(
        "none: coach B's 1 solve behind coach A's 12, one worker", solve_ids, runtime, workers
    )
    assert (completed, duplicated) == (13, 0)
    with runtime.session_factory() as db_session:
        finished = list(
            db_session.scalars(
                select(Solve.id).where(Solve.id.in_(solve_ids)).order_by(Solve.finished_at)
            )
        )
    position = finished.index(b_id) + 1
    print(f"coach B's solve was done as number {position} of {len(finished)}")
    assert position == 2  # after A's first (both never served: A's job is older), not 13th
    assert finished[0] == a_ids[0] and finished[2:] == a_ids[1:]  # A's in order


CLAIM_LOG = """
CREATE TABLE claim_log (solve_id integer NOT NULL);
CREATE FUNCTION log_claim() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    IF NEW.status = 'running' AND OLD.status <> 'running' THEN
        INSERT INTO claim_log VALUES (NEW.id);
    END IF;
    RETURN NEW;
END $$;
CREATE TRIGGER solves_claimed AFTER UPDATE ON solves FOR EACH ROW EXECUTE FUNCTION log_claim();
"""
"""Every claim of a solve (queued → running) as a row of claim_log, written by PostgreSQL."""


def test_two_serve_processes_on_one_database_run_each_job_once(
    settings: Settings, tmp_path: Path
) -> None:
    """Two `pacinglab serve` processes with their embedded queues, both given all six queued
    solves at start-up: each solve is claimed once (the database's own log of claims)."""
    from pacinglab.jobs.queue import RecordingJobQueue

    local = start_runtime(settings, job_queue=RecordingJobQueue(), recover=False)
    try:
        solve_ids = submit_solves(local, 6, length_m=4_000.0, preset="default")
        with local.engine.begin() as connection:
            connection.exec_driver_sql(CLAIM_LOG)
        environment = _environment(settings)
        del environment["PACINGLAB_BROKER_URL"]  # the embedded queue
        servers = []
        for index in range(2):
            log = (tmp_path / f"serve-{index}.log").open("wb")
            servers.append(
                subprocess.Popen(
                    [sys.executable, "-m", "pacinglab.cli", "serve", "--port", "0"],
                    env=environment,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                )
            )
        try:

            def all_done() -> bool:
                done = [s for s, _, _ in statuses(local, solve_ids).values() if s == "done"]
                return len(done) == len(solve_ids)

            wait_until(all_done, JOB_DEADLINE_S, "every solve done")
        finally:
            for server in servers:
                server.send_signal(signal.SIGINT)
            for server in servers:
                server.wait(timeout=30)
        with local.session_factory() as db_session:
            claims = Counter(db_session.scalars(text("SELECT solve_id FROM claim_log")))
    finally:
        local.close()
    duplicated = sum(1 for row_id in solve_ids if claims[row_id] > 1)
    FAULT_TABLE.append(("none: two serve processes", len(solve_ids), len(solve_ids), 0, duplicated))
    print("\nfault | submitted | completed | lost | duplicated")
    for row in FAULT_TABLE:
        print(" | ".join(str(value) for value in row))
    assert claims == Counter(solve_ids)  # each claimed exactly once
    for index in range(2):  # both servers ran, each given every job at its start
        assert "serving http://" in (tmp_path / f"serve-{index}.log").read_text()
