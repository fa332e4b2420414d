"""The one runner of every job kind (`pacinglab.jobs.kinds`). A job takes a row id, opens its
own sessions and calls its kind's service functions: claim the queued row (marking it
running), compute, store the result or a reason the user can read. A job for a row that is
not queued does nothing.

A solve (and a what-if run) is cancelled cooperatively: its progress callback, which the
solver calls between its stages (course prepared, each DP sweep, plan replayed), reports
through `RunningJob`, which reads the row's status each time and raises `SolveCancelled`
once it is no longer running, so the solve stops there; the result is written only over a
running row, so a solve cancelled after its last stage writes nothing.

Every job has a time limit (`JobContext.time_limit_s`, `PACINGLAB_JOB_TIME_LIMIT_S`, 600 s by
default), checked where cancelling is (a solve's progress callback, a what-if's after each
row, a lab test's between its analysis stages): past it `JobTookTooLong` stops the job, which
ends failed with the reason ("took longer than 600 s: use a coarser preset or a shorter
course"), not retried.

While a job runs, a heartbeat thread renews its row's lease every third of `lease_s`
(`JobRows.renew`), so that the reaper (`pacinglab.jobs.reaper`) of any process queues
it again only once this worker has died. A transient database error (`TransientJobError`:
the connection dropped) is not the job's failure: the row is given back to the queue where
possible and the error raised for the queue to retry.

Each job logs a line when it starts (`solve 42 started (attempt 1)`) and one when it ends
(`solve 42 done in 3.21 s`, `… failed in 0.40 s: <reason>`, `… cancelled in 1.10 s`), and
every record made while it runs carries the job (`job=solve:42`, `pacinglab.logs`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy.exc import DBAPIError, OperationalError
from sqlalchemy.orm import Session, sessionmaker

from pacinglab.blobs import BlobStore
from pacinglab.db.job_rows import DEFAULT_LEASE_S, JobRow, JobRows
from pacinglab.errors import InputError, NotFound
from pacinglab.jobs.claims import claim, claim_next
from pacinglab.jobs.kinds import JobKind, job_kind, job_kinds
from pacinglab.logs import job_context

logger = logging.getLogger(__name__)

PROGRESS_MIN_STEP = 0.01
PROGRESS_MIN_INTERVAL_S = 0.25
"""A running solve's progress is written when it has moved at least PROGRESS_MIN_STEP and
PROGRESS_MIN_INTERVAL_S has passed since the last write: at most 4 commits a second, each of
which empties the API's read cache (`pacinglab.api.read_cache`)."""


class SolveCancelled(Exception):
    """Raised in a running job's progress report once its row is no longer running."""


DEFAULT_JOB_TIME_LIMIT_S = 600.0


class JobTookTooLong(Exception):
    """Raised where a job checks its clock once it has run past its time limit; its text is
    the failure's reason."""


def time_limit_check(
    time_limit_s: float, what: str, advice: str, started_s: float | None = None
) -> Callable[[], None]:
    """A check that raises JobTookTooLong once `time_limit_s` has passed since `started_s`
    (a `time.monotonic()` reading; now by default)."""
    started = time.monotonic() if started_s is None else started_s

    def check() -> None:
        if time.monotonic() - started > time_limit_s:
            raise JobTookTooLong(f"the {what} took longer than {time_limit_s:g} s: {advice}")

    return check


TransientJobError = (OperationalError,)
"""Database errors that say nothing about the job (the server restarted, the connection
dropped): the job is retried, not marked failed."""


def is_transient(error: BaseException) -> bool:
    """Whether `error` is a transient database error (`TransientJobError`), or an invalidated
    connection."""
    return isinstance(error, TransientJobError) or (
        isinstance(error, DBAPIError) and error.connection_invalidated
    )


@dataclass(frozen=True)
class JobContext:
    """What every job needs: sessions of the service's database, the blob folder, the
    lease its worker holds on a running row (renewed every third of it) and the time it may
    run."""

    session_factory: sessionmaker[Session]
    blob_store: BlobStore
    lease_s: float = DEFAULT_LEASE_S
    time_limit_s: float = DEFAULT_JOB_TIME_LIMIT_S


@dataclass
class RunningJob:
    """What a kind's `run` is handed for its claimed row: the job context, the row id, the
    time-limit check (`check_time`: JobTookTooLong once the job has run past its limit) and
    the progress reports, which stop the job once its row is no longer running."""

    context: JobContext
    kind: JobKind[Any]
    row_id: int
    check_time: Callable[[], None]
    _last_progress: float = field(default=0.0, init=False)
    _last_write_s: float = field(default=float("-inf"), init=False)

    @property
    def blob_store(self) -> BlobStore:
        return self.context.blob_store

    def report(self, write: Callable[[Session], bool]) -> None:
        """Check the time limit, then in a session of its own `write` the row's progress
        (True while the row is running), renew its lease and commit; SolveCancelled once the
        row is no longer running."""
        self.check_time()
        with self.context.session_factory() as db_session:
            running = write(db_session) and self.kind.rows.renew(
                db_session, self.row_id, self.context.lease_s
            )
            db_session.commit()
        self._stop_unless(running)

    def report_progress(self, progress: float, write: Callable[[Session], bool]) -> None:
        """`report`, for a progress (0–1) reported often: written only once it has moved
        PROGRESS_MIN_STEP and PROGRESS_MIN_INTERVAL_S has passed since the last write; between
        writes only whether the row still runs is read (the time limit checked each call)."""
        now = time.monotonic()
        step = progress - self._last_progress
        if step >= PROGRESS_MIN_STEP and now - self._last_write_s >= PROGRESS_MIN_INTERVAL_S:
            self._last_progress, self._last_write_s = progress, now
            self.report(write)
            return
        self.check_time()
        with self.context.session_factory() as db_session:
            running = self.kind.rows.is_running(db_session, self.row_id)
        self._stop_unless(running)

    def _stop_unless(self, running: bool) -> None:
        if not running:
            raise SolveCancelled(f"{self.kind.what} {self.row_id} is no longer running")


@contextmanager
def holding_lease(context: JobContext, rows: JobRows[Any], row_id: int) -> Iterator[None]:
    """Renew the lease of the running row now and every `lease_s / 3` seconds until the block
    ends, on a thread of its own. The solver's Numba kernels release the GIL while they run
    (`nogil=True`), so the thread renews on time during a DP sweep too; the solve's progress
    reports also renew it between sweeps."""
    stop = threading.Event()

    def renew() -> bool:
        try:
            with context.session_factory() as db_session:
                running = rows.renew(db_session, row_id, context.lease_s)
                db_session.commit()
            return running
        except Exception:
            logger.warning("could not renew the lease of %s %d", rows.model.__name__, row_id)
            return True

    renew()

    def beat() -> None:
        while not stop.wait(context.lease_s / 3.0) and renew():
            pass

    thread = threading.Thread(target=beat, name=f"pacinglab-lease-{row_id}", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


def _give_back(context: JobContext, rows: JobRows[Any], row_id: int) -> None:
    """After a transient error: put the row back in the queue if the database answers (if it
    does not, its lease expires and a reaper does it)."""
    with suppress(Exception), context.session_factory() as db_session:
        rows.release(db_session, row_id)
        db_session.commit()


def internal_failure_reason(what: str, error: BaseException) -> str:
    """The message stored when a job fails for a reason that is not the user's input."""
    return (
        f"the {what} stopped on an internal error ({type(error).__name__}); "
        "try again, and if it fails again report it with the file"
    )


def run_claimed(context: JobContext, kind: JobKind[Any], row_id: int) -> str | None:
    """Run a job of `kind` on row `row_id`, which this worker has claimed (running), holding
    its lease: compute (`kind.run`), then store the result (`kind.record`) or why it failed.
    Its final status, or None when the row was deleted meanwhile."""
    job = RunningJob(
        context, kind, row_id, time_limit_check(context.time_limit_s, kind.work_name, kind.advice)
    )
    try:
        with holding_lease(context, kind.rows, row_id), context.session_factory() as db_session:
            result = kind.run(db_session, job)
    except Exception as error:
        if is_transient(error):
            _give_back(context, kind.rows, row_id)
            raise
        return _stopped(context, kind, row_id, error)
    with context.session_factory() as db_session:
        try:
            kind.record(db_session, row_id, result)
        except NotFound:
            return _cancelled_or_none(context, kind.model, row_id)
        db_session.commit()
    return "done"


def _stopped(context: JobContext, kind: JobKind[Any], row_id: int, error: Exception) -> str | None:
    """What a job that stopped early ends as: cancelled, or failed with its reason (the
    user's input, its time, a row it needs gone, or an internal error)."""
    if isinstance(error, SolveCancelled):
        return _cancelled_or_none(context, kind.model, row_id)
    if isinstance(error, InputError | NotFound | JobTookTooLong):
        return _fail(context, kind, row_id, str(error))
    if kind.work_name == kind.what:
        logger.error("%s %d failed", kind.what, row_id, exc_info=error)
    else:
        logger.error("%s of %s %d failed", kind.work_name, kind.what, row_id, exc_info=error)
    return _fail(context, kind, row_id, internal_failure_reason(kind.work_name, error))


def _fail(context: JobContext, kind: JobKind[Any], row_id: int, reason: str) -> str | None:
    """Record the failure on the row and return "failed"; None when the row is gone."""
    with context.session_factory() as db_session:
        try:
            kind.rows.fail(db_session, row_id, reason, kind.what)
        except NotFound:
            return None
        db_session.commit()
    return "failed"


def _cancelled_or_none(context: JobContext, model: type[JobRow], row_id: int) -> str | None:
    with context.session_factory() as db_session:
        row = db_session.get(model, row_id)
        return "cancelled" if row is not None and row.status == "cancelled" else None


def run_logged(context: JobContext, kind: JobKind[Any], row_id: int) -> str | None:
    """`run_claimed`, its start and end logged at INFO with the attempt, the time it took and
    how it ended (`solve 42 started (attempt 1)`, `solve 42 done in 3.21 s`, `solve 42 failed
    in 0.40 s: <the reason stored on the row>`), and every record made while it runs marked
    with the job (`pacinglab.logs.job_context`). An error that stops the job unfinished (a
    transient database error, raised for the queue to retry) is logged at WARNING."""
    with job_context(kind.name, row_id):
        started_s = time.monotonic()
        if logger.isEnabledFor(logging.INFO):
            row = _row_state(context, kind.model, row_id)
            attempt = "" if row is None else f" (attempt {row[0]})"
            logger.info("%s %d started%s", kind.name, row_id, attempt)
        try:
            outcome = run_claimed(context, kind, row_id)
        except BaseException as error:
            took_s = time.monotonic() - started_s
            name = type(error).__name__
            logger.warning("%s %d stopped after %.2f s on %s", kind.name, row_id, took_s, name)
            raise
        took_s = time.monotonic() - started_s
        if logger.isEnabledFor(logging.INFO):
            logger.info("%s", _ending(context, kind, row_id, outcome, took_s))
        return outcome


def _row_state(
    context: JobContext, model: type[JobRow], row_id: int
) -> tuple[int, str | None] | None:
    """The row's attempts and stored error; None when it is gone or cannot be read (the end
    of a job is logged without it rather than the job failing on its log)."""
    try:
        with context.session_factory() as db_session:
            row = db_session.get(model, row_id)
            return None if row is None else (row.attempts, row.error)
    except Exception:
        return None


def _ending(
    context: JobContext, kind: JobKind[Any], row_id: int, outcome: str | None, took_s: float
) -> str:
    """The line that ends a job's log: its outcome, time and, for a failure, the reason."""
    if outcome is None:
        return f"{kind.name} {row_id} ended in {took_s:.2f} s: deleted meanwhile"
    line = f"{kind.name} {row_id} {outcome} in {took_s:.2f} s"
    if outcome == "failed":
        row = _row_state(context, kind.model, row_id)
        if row is not None and row[1]:
            line += f": {row[1]}"
    return line


def _claiming(kind: JobKind[Any]) -> Callable[[JobContext, int], str | None]:
    """The job function of one kind: claim row `row_id` (only while it is queued), then run
    it, logged (`run_logged`); None when it was not queued."""

    def run(context: JobContext, row_id: int) -> str | None:
        with context.session_factory() as db_session:
            claimed = claim(db_session, kind, row_id)
            db_session.commit()
        return run_logged(context, kind, row_id) if claimed else None

    return run


class _JobFunctions(dict[str, Callable[[JobContext, int], str | None]]):
    """Each kind's job function, made on first use (the kinds are read only then)."""

    def __missing__(self, name: str) -> Callable[[JobContext, int], str | None]:
        function = self[name] = _claiming(job_kind(name))
        return function


JOB_FUNCTIONS: dict[str, Callable[[JobContext, int], str | None]] = _JobFunctions()
"""Each job kind's function of `run_job`: the row given, claimed and run."""


def run_next_job(context: JobContext) -> tuple[str, int, str | None] | None:
    """Claim the queued job whose turn it is (`pacinglab.jobs.claims.claim_next`: round-robin
    across the users who asked, each one's oldest first) and run it; its kind, row id and final
    status, or None when no job was left to claim."""
    kinds = job_kinds()
    with context.session_factory() as db_session:
        claimed = claim_next(db_session, list(kinds.values()))
        db_session.commit()
    if claimed is None:
        return None
    name, row_id = claimed
    return name, row_id, run_logged(context, kinds[name], row_id)


def run_job(context: JobContext, kind: str, row_id: int) -> str | None:
    """Run job `kind` on row `row_id`; ValueError for an unknown kind."""
    return JOB_FUNCTIONS[kind](context, row_id)
