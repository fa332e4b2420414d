"""Jobs on Celery workers with a Redis broker (`PACINGLAB_BROKER_URL`), behind `JobQueue`.

A task carries only the job's kind and row id, and is a wake-up: the worker that receives it
claims the queued job whose turn it is in the database (`pacinglab.jobs.runner.run_next_job`:
round-robin across the coaches who asked, the one served least recently first), which need
not be the row the task names. So 2,000 tasks of one coach ahead of another coach's one in
Redis do not hold that one back: it is the next job started. There are at least as many
tasks as queued jobs (one per job, and the reaper's re-sends), each claims at most one job,
and a claim is one conditional UPDATE, so every job runs once; a task that finds no queued
job does nothing. Before claiming, the task's own row, if its lease expired (its worker
died), is queued again, or failed once it has lost its worker `PACINGLAB_JOB_MAX_ATTEMPTS`
times. A result is written only over the row being run (`pacinglab.jobs.runner`).

- `acks_late` with `task_reject_on_worker_lost`: a task is removed from the broker only once it
  has returned; a worker killed mid-job leaves it to be delivered again.
- the broker's visibility timeout (`PACINGLAB_BROKER_VISIBILITY_TIMEOUT_S`, 6 h) is longer than
  the longest solve, so Redis does not hand a running task to a second worker; a dead worker's
  job is found sooner by its expired lease (`pacinglab.jobs.reaper`).
- a transient database error (the connection dropped) is retried with exponential back-off,
  `RETRY_BASE_S · 2^n` up to `RETRY_MAX_S`, `MAX_RETRIES` times; the job's own failures (a file
  that cannot be read, a course the athlete cannot finish) are stored on the row, not retried.
"""

from __future__ import annotations

import logging
import threading

from celery import Celery, Task
from kombu import Queue

from pacinglab.db.engine import make_engine, make_session_factory
from pacinglab.jobs.kinds import job_kind
from pacinglab.jobs.runner import JobContext, is_transient, run_next_job
from pacinglab.settings import Settings

logger = logging.getLogger(__name__)

TASK_NAME = "pacinglab.run_job"
MAX_RETRIES = 8
RETRY_BASE_S = 1.0
RETRY_MAX_S = 60.0


def make_celery(settings: Settings) -> Celery:
    """The Celery app of `settings`: its broker, queue and the one task, `run_job`."""
    assert settings.broker_url is not None, "make_celery needs PACINGLAB_BROKER_URL"
    app = Celery("pacinglab", broker=settings.broker_url, set_as_current=False)
    app.conf.update(
        task_default_queue=settings.job_queue,
        task_queues=[Queue(settings.job_queue)],
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        task_ignore_result=True,
        worker_prefetch_multiplier=1,
        broker_transport_options={"visibility_timeout": settings.broker_visibility_timeout_s},
        broker_connection_retry_on_startup=True,
        worker_hijack_root_logger=False,
    )
    app.conf.pacinglab_settings = settings
    app.task(name=TASK_NAME, bind=True, max_retries=MAX_RETRIES)(_run_job_task)
    return app


_worker_context: dict[str, JobContext] = {}
_worker_lock = threading.Lock()


def _context_of(app: Celery) -> JobContext:
    """This worker process's job context, made on its first task (after the fork, so that no
    database connection is shared between processes)."""
    with _worker_lock:
        if "context" not in _worker_context:
            from pacinglab.blobs import BlobStore

            settings: Settings = app.conf.pacinglab_settings
            engine = make_engine(settings.url)
            queue = CeleryJobQueue(app, settings.job_queue)
            _worker_context["context"] = JobContext(
                session_factory=make_session_factory(engine, job_queue=queue),
                blob_store=BlobStore(settings.blob_dir),
                lease_s=settings.job_lease_s,
                time_limit_s=settings.job_time_limit_s,
            )
        return _worker_context["context"]


def _run_job_task(task: Task, kind: str, row_id: int) -> str:
    """Woken by job `kind` on row `row_id`, run the job whose turn it is (see the module
    docstring); returns `"<kind> <id> <outcome>"` of the job it ran, for the worker's log, or
    `"<kind> <row_id> skipped"` when no job was queued."""
    context = _context_of(task.app)
    settings: Settings = task.app.conf.pacinglab_settings
    try:
        rows = job_kind(kind).rows
        with context.session_factory() as db_session:
            rows.fail_exhausted(db_session, settings.job_max_attempts, [row_id])
            rows.requeue_expired(db_session, [row_id])
            db_session.commit()
        ran = run_next_job(context)
    except Exception as error:
        if not is_transient(error):
            raise
        delay_s = min(RETRY_BASE_S * 2**task.request.retries, RETRY_MAX_S)
        logger.warning("job %s %d: database unavailable, retrying in %.0f s", kind, row_id, delay_s)
        raise task.retry(exc=error, countdown=delay_s) from error
    if ran is None:
        return f"{kind} {row_id} skipped"
    ran_kind, ran_id, outcome = ran
    return f"{ran_kind} {ran_id} {outcome or 'skipped'}"


class CeleryJobQueue:
    """`JobQueue` that sends each job to the Celery workers of the broker."""

    def __init__(self, app: Celery, queue_name: str) -> None:
        self._app = app
        self._queue = Queue(queue_name)

    @property
    def app(self) -> Celery:
        """The Celery app the tasks are sent with."""
        return self._app

    def enqueue(self, kind: str, row_id: int) -> None:
        """Send the task. A broker that cannot be reached is logged, not raised (the request
        that made the job has committed): the row stays queued and the reaper enqueues it
        again later."""
        try:
            self._app.send_task(
                TASK_NAME,
                args=(kind, row_id),
                queue=self._queue,
                retry_policy={"max_retries": 3, "interval_start": 0.2, "interval_step": 0.5},
            )
        except Exception:
            logger.exception(
                "could not send job %s %d to the broker; it stays queued", kind, row_id
            )


def celery_queue_of(settings: Settings) -> tuple[Celery, CeleryJobQueue]:
    """The Celery app of `settings` and a queue sending to it."""
    app = make_celery(settings)
    return app, CeleryJobQueue(app, settings.job_queue)
