"""The reaper: finds the jobs nobody is running and enqueues them again.

Every `PACINGLAB_REAPER_INTERVAL_S` each service and worker process runs `reap` once, two
cheap indexed queries per job table:

- a running row whose lease expired (its worker died: killed, out of memory, its machine
  gone) goes back to queued and is enqueued again; a live worker renews its lease every third
  of `PACINGLAB_JOB_LEASE_S`, so its rows are left alone, and so several processes can share
  one database;
- a queued row last enqueued more than `PACINGLAB_REQUEUE_AFTER_S` ago is enqueued again: the
  broker may have lost its task (Redis restarted without its data). A duplicate task is
  harmless: the first claims the row, the others find it taken and do nothing.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass

from sqlalchemy.orm import Session, sessionmaker

from pacinglab.db import job_rows
from pacinglab.jobs.queue import JobQueue
from pacinglab.labtests import service as labtests_service
from pacinglab.labtests.models import LabTest
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.whatifs import service as whatifs_service
from pacinglab.whatifs.models import WhatIfRun

logger = logging.getLogger(__name__)

JOB_MODELS = (
    (labtests_service.JOB_KIND, LabTest),
    (solves_service.JOB_KIND, Solve),
    (whatifs_service.JOB_KIND, WhatIfRun),
)


@dataclass(frozen=True)
class Reaped:
    """What one pass of the reaper enqueued again: expired leases and lost queued jobs."""

    expired: tuple[tuple[str, int], ...]
    stale: tuple[tuple[str, int], ...]


def reap(
    session_factory: sessionmaker[Session], job_queue: JobQueue, *, requeue_after_s: float
) -> Reaped:
    """Queue again the running jobs whose lease expired and enqueue them, and enqueue again
    the queued jobs enqueued more than `requeue_after_s` ago."""
    expired: list[tuple[str, int]] = []
    stale: list[tuple[str, int]] = []
    with session_factory() as db_session:
        for kind, model in JOB_MODELS:
            expired.extend((kind, row_id) for row_id in job_rows.requeue_expired(db_session, model))
            stale.extend(
                (kind, row_id)
                for row_id in job_rows.stale_queued(db_session, model, requeue_after_s)
            )
        db_session.commit()
    for kind, row_id in (*expired, *stale):
        job_queue.enqueue(kind, row_id)
    if expired:
        logger.warning("requeued %s: their worker stopped renewing the lease", expired)
    if stale:
        logger.info("enqueued again %s: queued for over %.0f s", stale, requeue_after_s)
    return Reaped(tuple(expired), tuple(stale))


class Reaper:
    """Runs `reap` every `interval_s` seconds on a daemon thread until `stop`."""

    def __init__(
        self,
        session_factory: sessionmaker[Session],
        job_queue: JobQueue,
        *,
        interval_s: float,
        requeue_after_s: float,
    ) -> None:
        self._session_factory = session_factory
        self._job_queue = job_queue
        self._interval_s = interval_s
        self._requeue_after_s = requeue_after_s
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
                reap(self._session_factory, self._job_queue, requeue_after_s=self._requeue_after_s)
            except Exception:
                logger.exception(
                    "the reaper's pass failed; it tries again in %.0f s", self._interval_s
                )
