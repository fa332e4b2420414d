"""The service's running parts wired together: engine, sessions, blob folder and job queue.

runtime = start_runtime(settings)            # after `upgrade_database(settings)`
with runtime.session_factory() as db_session:
    test = labtests.service.create(db_session=db_session, ...)
    db_session.commit()                      # the analysis is enqueued here, not before
runtime.close()
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from sqlalchemy import Engine
from sqlalchemy.orm import Session, sessionmaker

from pacinglab.blobs import BlobStore
from pacinglab.db.changes import SQLiteChangeWatch, change_watch
from pacinglab.db.engine import make_engine, make_session_factory
from pacinglab.db.job_rows import DEFAULT_MAX_ATTEMPTS
from pacinglab.jobs.kinds import job_kinds
from pacinglab.jobs.queue import JobQueue, ThreadJobQueue
from pacinglab.jobs.reaper import Reaper, reap
from pacinglab.jobs.runner import JobContext, run_job
from pacinglab.settings import Settings


@dataclass
class Runtime:
    """Engine, session factory, blob folder and job queue of one service process, and the
    watch of the database's commits where it has one (SQLite: `pacinglab.db.changes`)."""

    settings: Settings
    engine: Engine
    session_factory: sessionmaker[Session]
    blob_store: BlobStore
    job_queue: JobQueue
    change_watch: SQLiteChangeWatch | None = field(default=None)
    reaper: Reaper | None = field(default=None)

    @property
    def job_context(self) -> JobContext:
        return JobContext(
            session_factory=self.session_factory,
            blob_store=self.blob_store,
            lease_s=self.settings.job_lease_s,
            time_limit_s=self.settings.job_time_limit_s,
        )

    def close(self) -> None:
        """Let running jobs finish, then release the database connections."""
        if self.reaper is not None:
            self.reaper.stop()
        if isinstance(self.job_queue, ThreadJobQueue):
            self.job_queue.shutdown(wait=True)
        if self.change_watch is not None:
            self.change_watch.close()
        self.engine.dispose()


def start_runtime(
    settings: Settings, *, job_queue: JobQueue | None = None, recover: bool = True
) -> Runtime:
    """Connect to the (migrated) database and start the job queue.

    Without `job_queue`, the jobs go to the Celery workers of `settings.broker_url` where it is
    set (`pacinglab.jobs.celery_queue`), and otherwise to a `ThreadJobQueue` of
    `settings.workers` threads of this process. With `recover`, jobs a stopped process left are
    enqueued again now, and a reaper (`pacinglab.jobs.reaper`) does it every
    `settings.reaper_interval_s`: on SQLite with the embedded queue (the only worker of its
    database) every running and queued job at start; otherwise the running jobs whose lease
    expired, and every queued one (embedded) or those queued longer than
    `settings.requeue_after_s` (Celery, whose broker keeps the others); and the files of
    uploads that never committed, older than `settings.blob_sweep_after_s`, are removed
    (`BlobStore.sweep`).
    """
    engine = make_engine(settings.url)
    if job_queue is None and settings.broker_url is not None:
        from pacinglab.jobs.celery_queue import celery_queue_of

        job_queue = celery_queue_of(settings)[1]
    queue = job_queue or ThreadJobQueue(workers=settings.workers)
    session_factory = make_session_factory(engine, job_queue=queue)
    blob_store = BlobStore(settings.blob_dir)
    runtime = Runtime(settings, engine, session_factory, blob_store, queue, change_watch(engine))
    if isinstance(queue, ThreadJobQueue):
        context = runtime.job_context
        queue.bind(
            lambda kind, row_id: run_job(context, kind, row_id),
            owner_of=lambda kind, row_id: job_owner(session_factory, kind, row_id),
        )
        # the solver's modules (numpy, Numba and its kernels' dispatchers) take 0.5 s to
        # import: here, at start, rather than in the first solve a user waits for
        importlib.import_module("pacinglab.solver.solve")
    if recover:
        with session_factory() as db_session:
            blob_store.sweep(db_session, older_than_s=settings.blob_sweep_after_s)
        embedded = isinstance(queue, ThreadJobQueue)
        if embedded and engine.dialect.name == "sqlite":
            recover_interrupted(session_factory, queue, max_attempts=settings.job_max_attempts)
        else:
            reap(
                session_factory,
                queue,
                requeue_after_s=0.0 if embedded else settings.requeue_after_s,
                max_attempts=settings.job_max_attempts,
            )
        runtime.reaper = Reaper(
            session_factory,
            queue,
            interval_s=settings.reaper_interval_s,
            requeue_after_s=settings.requeue_after_s,
            max_attempts=settings.job_max_attempts,
        ).start()
    return runtime


def job_owner(session_factory: sessionmaker[Session], kind: str, row_id: int) -> int | None:
    """The user who asked for job `kind` on row `row_id` (the queue's round-robin turns)."""
    found = job_kinds().get(kind)
    if found is None:
        return None
    with session_factory() as db_session:
        return found.rows.owner_of(db_session, row_id)


def recover_interrupted(
    session_factory: sessionmaker[Session],
    job_queue: JobQueue,
    *,
    max_attempts: int = DEFAULT_MAX_ATTEMPTS,
) -> int:
    """Queue again the jobs of every kind a stopped worker left running (failing those it
    stopped on `max_attempts` times), and enqueue every queued one; returns how many jobs were
    enqueued."""
    jobs: list[tuple[str, int]] = []
    with session_factory() as db_session:
        for name, kind in job_kinds().items():
            jobs.extend(
                (name, row_id) for row_id in kind.rows.requeue_interrupted(db_session, max_attempts)
            )
        db_session.commit()
    for kind, row_id in jobs:
        job_queue.enqueue(kind, row_id)
    return len(jobs)
