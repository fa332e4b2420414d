"""The reaper: finds the jobs nobody is running and enqueues them again, and removes rows
that have expired.

Every `PACINGLAB_REAPER_INTERVAL_S` each service and worker process runs `reap` once, a few
cheap indexed queries per job table:

- a running row whose lease expired (its worker died: killed, out of memory, its machine
  gone) goes back to queued and is enqueued again; a live worker renews its lease every third
  of `PACINGLAB_JOB_LEASE_S`, so its rows are left alone, and so several processes can share
  one database. A row started `PACINGLAB_JOB_MAX_ATTEMPTS` times (3), its worker lost each
  time, is failed instead, with a reason that says so (`pacinglab.db.job_rows.exhausted_reason`);
- a queued row last enqueued more than `PACINGLAB_REQUEUE_AFTER_S` ago is enqueued again: the
  broker may have lost its task (Redis restarted without its data). A duplicate task is
  harmless: the first claims the row, the others find it taken and do nothing.

Then `remove_expired` deletes expired browser sessions and used invitations past their expiry,
`EXPIRED_BATCH` rows a statement and commit, at most `EXPIRED_BATCHES_PER_PASS` batches a pass,
so that no pass holds a lock for long (sign-in also deletes its own user's expired sessions).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass

from sqlalchemy.orm import Session, sessionmaker

from pacinglab.athletes import invitations
from pacinglab.db.job_rows import DEFAULT_MAX_ATTEMPTS
from pacinglab.jobs.kinds import job_kinds
from pacinglab.jobs.queue import JobQueue
from pacinglab.users import service as users_service

logger = logging.getLogger(__name__)

EXPIRED_BATCH = 200
EXPIRED_BATCHES_PER_PASS = 10


@dataclass(frozen=True)
class Reaped:
    """What one pass of the reaper did: expired leases queued and enqueued again, lost queued
    jobs enqueued again, and expired leases of jobs started too often, failed."""

    expired: tuple[tuple[str, int], ...]
    stale: tuple[tuple[str, int], ...]
    failed: tuple[tuple[str, int], ...] = ()


def reap(
    session_factory: sessionmaker[Session],
    job_queue: JobQueue,
    *,
    requeue_after_s: float,
    max_attempts: int = DEFAULT_MAX_ATTEMPTS,
) -> Reaped:
    """Fail the running jobs whose lease expired for the `max_attempts`-th time, queue again
    the other ones whose lease expired and enqueue them, and enqueue again the queued jobs
    enqueued more than `requeue_after_s` ago."""
    expired: list[tuple[str, int]] = []
    stale: list[tuple[str, int]] = []
    failed: list[tuple[str, int]] = []
    with session_factory() as db_session:
        for name, kind in job_kinds().items():
            failed.extend(
                (name, row_id) for row_id in kind.rows.fail_exhausted(db_session, max_attempts)
            )
            expired.extend((name, row_id) for row_id in kind.rows.requeue_expired(db_session))
            stale.extend(
                (name, row_id) for row_id in kind.rows.stale_queued(db_session, requeue_after_s)
            )
        db_session.commit()
    for kind, row_id in (*expired, *stale):
        job_queue.enqueue(kind, row_id)
    if expired:
        logger.warning("requeued %s: their worker stopped renewing the lease", expired)
    if stale:
        logger.info("enqueued again %s: queued for over %.0f s", stale, requeue_after_s)
    if failed:
        logger.error("failed %s: their worker stopped on each %d times", failed, max_attempts)
    return Reaped(tuple(expired), tuple(stale), tuple(failed))


@dataclass(frozen=True)
class Removed:
    """What one pass of `remove_expired` deleted."""

    browser_sessions: int
    invitations: int


def remove_expired(
    session_factory: sessionmaker[Session],
    *,
    batch: int = EXPIRED_BATCH,
    max_batches: int = EXPIRED_BATCHES_PER_PASS,
) -> Removed:
    """Delete expired browser sessions and used, expired invitations, `batch` rows a
    transaction, until none is left or `max_batches` batches of each were deleted (the next
    pass goes on)."""
    removed = []
    for delete_some in (users_service.delete_expired_sessions, invitations.delete_used_and_expired):
        total = 0
        for _ in range(max_batches):
            with session_factory() as db_session:
                count = delete_some(db_session=db_session, limit=batch)
                db_session.commit()
            total += count
            if count < batch:
                break
        removed.append(total)
    outcome = Removed(*removed)
    if outcome.browser_sessions or outcome.invitations:
        logger.info(
            "removed %d expired browser sessions and %d used, expired invitations",
            outcome.browser_sessions,
            outcome.invitations,
        )
    return outcome


class Reaper:
    """Runs `reap`, then `remove_expired`, every `interval_s` seconds on a daemon thread until
    `stop`."""

    def __init__(
        self,
        session_factory: sessionmaker[Session],
        job_queue: JobQueue,
        *,
        interval_s: float,
        requeue_after_s: float,
        max_attempts: int = DEFAULT_MAX_ATTEMPTS,
    ) -> None:
        self._session_factory = session_factory
        self._job_queue = job_queue
        self._interval_s = interval_s
        self._requeue_after_s = requeue_after_s
        self._max_attempts = max_attempts
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="pacinglab-reaper", daemon=True)

    def start(self) -> Reaper:
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop after the pass under way, if any."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def _loop(self) -> None:
        while not self._stop.wait(self._interval_s):
            try:
                reap(
                    self._session_factory,
                    self._job_queue,
                    requeue_after_s=self._requeue_after_s,
                    max_attempts=self._max_attempts,
                )
                remove_expired(self._session_factory)
            except Exception:
                logger.exception(
                    "the reaper's pass failed; it tries again in %.0f s", self._interval_s
                )
