"""The job functions, by kind. Each takes a row id, opens its own sessions and calls the
services: claim the queued row (marking it running), compute, store the result or a reason
the user can read. A job for a row that is not queued does nothing.

A solve is cancelled cooperatively: its progress callback, which the solver calls between its
stages (course prepared, each DP sweep, plan replayed), reads the row's status each time and
raises `SolveCancelled` once it is no longer running, so the solve stops there; the result is
written only over a running row, so a solve cancelled after its last stage writes nothing.

Every job has a time limit (`JobContext.time_limit_s`, `PACINGLAB_JOB_TIME_LIMIT_S`, 600 s by
default), checked where cancelling is (a solve's progress callback, a what-if's after each
row, a lab test's between its analysis stages): past it `JobTookTooLong` stops the job, which
ends failed with the reason ("took longer than 600 s: use a coarser preset or a shorter
course"), not retried.

While a job runs, a heartbeat thread renews its row's lease every third of `lease_s`
(`job_rows.renew_lease`), so that the reaper (`pacinglab.jobs.reaper`) of any process queues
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
from dataclasses import dataclass
from typing import Any

from sqlalchemy.exc import DBAPIError, OperationalError
from sqlalchemy.orm import Session, sessionmaker

from pacinglab.blobs import BlobStore
from pacinglab.db import job_rows
from pacinglab.errors import InputError, NotFound
from pacinglab.labtests import service as labtests_service
from pacinglab.labtests.models import LabTest
from pacinglab.logs import job_context
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.whatifs import service as whatifs_service
from pacinglab.whatifs.models import WhatIfRun

logger = logging.getLogger(__name__)

PROGRESS_MIN_STEP = 0.01
PROGRESS_MIN_INTERVAL_S = 0.25
"""A running solve's progress is written when it has moved at least PROGRESS_MIN_STEP and
PROGRESS_MIN_INTERVAL_S has passed since the last write: at most 4 commits a second, each of
which empties the API's read cache (`pacinglab.api.read_cache`)."""


class SolveCancelled(Exception):
    """Raised in a running solve's progress callback once its row is no longer running."""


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


SOLVE_ADVICE = "use a coarser preset or a shorter course"
ANALYSIS_ADVICE = "upload a shorter recording, or one test per file"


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
    lease_s: float = job_rows.DEFAULT_LEASE_S
    time_limit_s: float = DEFAULT_JOB_TIME_LIMIT_S


@contextmanager
def holding_lease(context: JobContext, model: Any, row_id: int) -> Iterator[None]:
    """Renew the lease of the running row now and every `lease_s / 3` seconds until the block
    ends, on a thread of its own. The solver's Numba kernels release the GIL while they run
    (`nogil=True`), so the thread renews on time during a DP sweep too; the solve's progress
    reports also renew it between sweeps."""
    stop = threading.Event()

    def renew() -> bool:
        try:
            with context.session_factory() as db_session:
                running = job_rows.renew_lease(db_session, model, row_id, context.lease_s)
                db_session.commit()
            return running
        except Exception:
            logger.warning("could not renew the lease of %s %d", model.__name__, row_id)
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


def _give_back(context: JobContext, model: Any, row_id: int) -> None:
    """After a transient error: put the row back in the queue if the database answers (if it
    does not, its lease expires and a reaper does it)."""
    with suppress(Exception), context.session_factory() as db_session:
        job_rows.release(db_session, model, row_id)
        db_session.commit()


def internal_failure_reason(what: str, error: BaseException) -> str:
    """The message stored when a job fails for a reason that is not the user's input."""
    return (
        f"the {what} stopped on an internal error ({type(error).__name__}); "
        "try again, and if it fails again report it with the file"
    )


def run_claimed_lab_test(context: JobContext, test_id: int) -> str | None:
    """Analyse a lab test this worker has claimed (running); its final status, or None when
    it was deleted meanwhile."""
    try:
        with holding_lease(context, LabTest, test_id), context.session_factory() as db_session:
            result = labtests_service.analyse(
                db_session=db_session,
                blob_store=context.blob_store,
                test_id=test_id,
                between_stages=time_limit_check(context.time_limit_s, "analysis", ANALYSIS_ADVICE),
            )
    except Exception as error:
        if is_transient(error):
            _give_back(context, LabTest, test_id)
            raise
        return _lab_test_failed(context, test_id, error)
    with context.session_factory() as db_session:
        try:
            labtests_service.record_result(db_session=db_session, test_id=test_id, result=result)
        except NotFound:
            return None
        db_session.commit()
    return "done"


def _lab_test_failed(context: JobContext, test_id: int, error: Exception) -> str | None:
    """Record why an analysis failed: the user's file, its time, or an internal error."""
    if isinstance(error, InputError | JobTookTooLong):
        return _fail(context, LabTest, test_id, str(error), "lab test")
    if isinstance(error, NotFound):
        return None
    logger.error("analysis of lab test %d failed", test_id, exc_info=error)
    return _fail(context, LabTest, test_id, internal_failure_reason("analysis", error), "lab test")


def _fail(context: JobContext, model: Any, row_id: int, reason: str, what: str) -> str | None:
    """Record the failure on the row and return "failed"; None when the row is gone."""
    with context.session_factory() as db_session:
        try:
            job_rows.record_failure(db_session, model, row_id, reason, what)
        except NotFound:
            return None
        db_session.commit()
    return "failed"


def run_claimed_solve(context: JobContext, solve_id: int) -> str | None:
    """Solve a stored pacing problem this worker has claimed (running); its final status, or
    None when it was deleted meanwhile."""
    try:
        with holding_lease(context, Solve, solve_id), context.session_factory() as db_session:
            result = solves_service.compute(
                db_session=db_session,
                solve_id=solve_id,
                progress=_progress_writer(context, solve_id),
            )
    except Exception as error:
        if is_transient(error):
            _give_back(context, Solve, solve_id)
            raise
        return _solve_failed(context, solve_id, error)
    with context.session_factory() as db_session:
        try:
            solves_service.record_result(db_session=db_session, solve_id=solve_id, result=result)
        except NotFound:
            return _cancelled_or_none(context, Solve, solve_id)
        db_session.commit()
    return "done"


def _solve_failed(context: JobContext, solve_id: int, error: Exception) -> str | None:
    """What a solve that stopped early ends as: cancelled, or failed with its reason."""
    if isinstance(error, SolveCancelled):
        return _cancelled_or_none(context, Solve, solve_id)
    if isinstance(error, InputError | NotFound | JobTookTooLong):
        return _fail(context, Solve, solve_id, str(error), "solve")
    logger.error("solve %d failed", solve_id, exc_info=error)
    return _fail(context, Solve, solve_id, internal_failure_reason("solve", error), "solve")


def _progress_writer(context: JobContext, solve_id: int) -> Callable[[float], None]:
    """A callback that writes progress (0–1) to the solve, moved 1 % and 0.25 s after the last
    (renewing its lease with it), and at every call raises SolveCancelled once the solve is no
    longer running, and JobTookTooLong once it has run past the job's time limit."""
    last = {"progress": 0.0, "time_s": float("-inf")}
    check_time = time_limit_check(context.time_limit_s, "solve", SOLVE_ADVICE)

    def write(progress: float) -> None:
        check_time()
        now = time.monotonic()
        step = progress - last["progress"]
        with context.session_factory() as db_session:
            if step < PROGRESS_MIN_STEP or now - last["time_s"] < PROGRESS_MIN_INTERVAL_S:
                running = solves_service.is_running(db_session=db_session, solve_id=solve_id)
            else:
                last["progress"], last["time_s"] = progress, now
                running = solves_service.set_progress(
                    db_session=db_session, solve_id=solve_id, progress=progress
                ) and job_rows.renew_lease(db_session, Solve, solve_id, context.lease_s)
                db_session.commit()
        if not running:
            raise SolveCancelled(f"solve {solve_id} is no longer running")

    return write


def run_claimed_whatif(context: JobContext, whatif_id: int) -> str | None:
    """Solve a claimed what-if run's base and each changed problem (`whatifs_service.compute`),
    writing `rows_done` to the row after each; its final status, or None when it was deleted
    meanwhile. Cancelled like a solve: the progress callback raises `SolveCancelled` after the
    row under way once the run is no longer running."""

    check_time = time_limit_check(context.time_limit_s, "what-if run", SOLVE_ADVICE)

    def rows_solved(rows_done: int, _rows_total: int) -> None:
        check_time()
        with context.session_factory() as db_session:
            running = whatifs_service.set_progress(
                db_session=db_session, whatif_id=whatif_id, rows_done=rows_done
            ) and job_rows.renew_lease(db_session, WhatIfRun, whatif_id, context.lease_s)
            db_session.commit()
        if not running:
            raise SolveCancelled(f"what-if run {whatif_id} is no longer running")

    try:
        with holding_lease(context, WhatIfRun, whatif_id), context.session_factory() as session:
            result = whatifs_service.compute(
                db_session=session, whatif_id=whatif_id, progress=rows_solved
            )
    except Exception as error:
        if is_transient(error):
            _give_back(context, WhatIfRun, whatif_id)
            raise
        if isinstance(error, SolveCancelled):
            return _cancelled_or_none(context, WhatIfRun, whatif_id)
        if isinstance(error, InputError | NotFound | JobTookTooLong):
            return _fail(context, WhatIfRun, whatif_id, str(error), "what-if run")
        logger.error("what-if run %d failed", whatif_id, exc_info=error)
        reason = internal_failure_reason("what-if run", error)
        return _fail(context, WhatIfRun, whatif_id, reason, "what-if run")
    with context.session_factory() as db_session:
        try:
            whatifs_service.record_result(db_session=db_session, whatif_id=whatif_id, result=result)
        except NotFound:
            return _cancelled_or_none(context, WhatIfRun, whatif_id)
        db_session.commit()
    return "done"


def _cancelled_or_none(context: JobContext, model: Any, row_id: int) -> str | None:
    with context.session_factory() as db_session:
        row = db_session.get(model, row_id)
        return "cancelled" if row is not None and row.status == "cancelled" else None


def _logged(
    kind: str, model: Any, run_claimed: Callable[[JobContext, int], str | None]
) -> Callable[[JobContext, int], str | None]:
    """`run_claimed` of job `kind`, its start and end logged at INFO with the attempt, the
    time it took and how it ended (`solve 42 started (attempt 1)`, `solve 42 done in 3.21 s`,
    `solve 42 failed in 0.40 s: <the reason stored on the row>`), and every record made while
    it runs marked with the job (`pacinglab.logs.job_context`). An error that stops the job
    unfinished (a transient database error, raised for the queue to retry) is logged at
    WARNING."""

    def run(context: JobContext, row_id: int) -> str | None:
        with job_context(kind, row_id):
            started_s = time.monotonic()
            if logger.isEnabledFor(logging.INFO):
                row = _row_state(context, model, row_id)
                attempt = "" if row is None else f" (attempt {row[0]})"
                logger.info("%s %d started%s", kind, row_id, attempt)
            try:
                outcome = run_claimed(context, row_id)
            except BaseException as error:
                took_s = time.monotonic() - started_s
                name = type(error).__name__
                logger.warning("%s %d stopped after %.2f s on %s", kind, row_id, took_s, name)
                raise
            took_s = time.monotonic() - started_s
            if logger.isEnabledFor(logging.INFO):
                logger.info("%s", _ending(context, kind, model, row_id, outcome, took_s))
            return outcome

    return run


def _row_state(context: JobContext, model: Any, row_id: int) -> tuple[int, str | None] | None:
    """The row's attempts and stored error; None when it is gone or cannot be read (the end
    of a job is logged without it rather than the job failing on its log)."""
    try:
        with context.session_factory() as db_session:
            row = db_session.get(model, row_id)
            return None if row is None else (row.attempts, row.error)
    except Exception:
        return None


def _ending(
    context: JobContext, kind: str, model: Any, row_id: int, outcome: str | None, took_s: float
) -> str:
    """The line that ends a job's log: its outcome, time and, for a failure, the reason."""
    if outcome is None:
        return f"{kind} {row_id} ended in {took_s:.2f} s: deleted meanwhile"
    line = f"{kind} {row_id} {outcome} in {took_s:.2f} s"
    if outcome == "failed":
        row = _row_state(context, model, row_id)
        if row is not None and row[1]:
            line += f": {row[1]}"
    return line


CLAIMED_JOB_FUNCTIONS: dict[str, Callable[[JobContext, int], str | None]] = {
    labtests_service.JOB_KIND: _logged(labtests_service.JOB_KIND, LabTest, run_claimed_lab_test),
    solves_service.JOB_KIND: _logged(solves_service.JOB_KIND, Solve, run_claimed_solve),
    whatifs_service.JOB_KIND: _logged(whatifs_service.JOB_KIND, WhatIfRun, run_claimed_whatif),
}
"""Each job kind's function for a row its worker has claimed, logged (`_logged`)."""

JOB_CLAIMERS = (
    (
        labtests_service.JOB_KIND,
        LabTest,
        lambda db_session, row_id: labtests_service.claim(db_session=db_session, test_id=row_id),
    ),
    (
        solves_service.JOB_KIND,
        Solve,
        lambda db_session, row_id: solves_service.claim(db_session=db_session, solve_id=row_id),
    ),
    (
        whatifs_service.JOB_KIND,
        WhatIfRun,
        lambda db_session, row_id: whatifs_service.claim(db_session=db_session, whatif_id=row_id),
    ),
)
"""Each job kind, its model and the service function that claims one of its rows."""


def _claiming(
    claim: Callable[[Session, int], bool], run_claimed: Callable[[JobContext, int], str | None]
) -> Callable[[JobContext, int], str | None]:
    """The job function of one kind: claim row `row_id` (only while it is queued), then run
    it; None when it was not queued."""

    def run(context: JobContext, row_id: int) -> str | None:
        with context.session_factory() as db_session:
            claimed = claim(db_session, row_id)
            db_session.commit()
        return run_claimed(context, row_id) if claimed else None

    return run


JOB_FUNCTIONS: dict[str, Callable[[JobContext, int], str | None]] = {
    kind: _claiming(claim, CLAIMED_JOB_FUNCTIONS[kind]) for kind, _model, claim in JOB_CLAIMERS
}
"""Each job kind's function of `run_job`: the row given, claimed and run."""


def run_next_job(context: JobContext) -> tuple[str, int, str | None] | None:
    """Claim the queued job whose turn it is (`job_rows.claim_next`: round-robin across the
    users who asked, each one's oldest first) and run it; its kind, row id and final status,
    or None when no job was left to claim."""
    with context.session_factory() as db_session:
        claimed = job_rows.claim_next(db_session, JOB_CLAIMERS)
        db_session.commit()
    if claimed is None:
        return None
    kind, row_id = claimed
    return kind, row_id, CLAIMED_JOB_FUNCTIONS[kind](context, row_id)


def run_job(context: JobContext, kind: str, row_id: int) -> str | None:
    """Run job `kind` on row `row_id`; ValueError for an unknown kind."""
    try:
        function = JOB_FUNCTIONS[kind]
    except KeyError:
        raise ValueError(f"unknown job kind {kind!r}; known: {', '.join(JOB_FUNCTIONS)}") from None
    return function(context, row_id)
