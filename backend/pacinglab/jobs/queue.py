"""The job queue interface and its embedded implementation, a thread pool.

A job is a kind (`"labtest"`, `"solve"`) and a row id; the row's status column is the source of
truth, so enqueueing a job twice, or for a finished row, is harmless. The Celery + Redis queue
(`pacinglab.jobs.celery_queue.CeleryJobQueue`, with `PACINGLAB_BROKER_URL`) stands behind the
same `enqueue`.

The embedded queue starts its waiting jobs round-robin across their owners (the coach who
asked for each, given by `owner_of`), first in, first out within one owner
(`pacinglab.jobs.fair`): a flood of one coach's jobs does not hold another coach's back.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Hashable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Protocol, runtime_checkable

from pacinglab.jobs.fair import RoundRobin

logger = logging.getLogger(__name__)

JobHandler = Callable[[str, int], None]
OwnerOf = Callable[[str, int], Hashable]
"""Who a job is for, given its kind and row id (the round-robin's owner); None for nobody."""


@runtime_checkable
class JobQueue(Protocol):
    """Something that runs job `kind` on row `row_id` some time after `enqueue` returns."""

    def enqueue(self, kind: str, row_id: int) -> None: ...


class ThreadJobQueue:
    """Runs jobs on `workers` threads of this process (the embedded default).

    `handler(kind, row_id)` runs each job; it is given at construction or later with `bind`
    (the handler usually needs sessions whose factory needs this queue). Jobs enqueued before
    `bind` wait and start when it is called. A free worker takes the next waiting job in
    round-robin order across the owners `owner_of(kind, row_id)` names (all jobs one owner's,
    first in, first out, without it).
    """

    def __init__(
        self, *, workers: int, handler: JobHandler | None = None, owner_of: OwnerOf | None = None
    ) -> None:
        self._executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="pacinglab-job")
        self._handler = handler
        self._owner_of = owner_of
        self._lock = threading.Lock()
        self._waiting: list[tuple[str, int]] = []
        self._ready: RoundRobin[tuple[str, int]] = RoundRobin()
        self._futures: set[Future[None]] = set()

    def bind(self, handler: JobHandler, *, owner_of: OwnerOf | None = None) -> None:
        """Set the function that runs jobs (and the one naming their owners) and start those
        already enqueued."""
        with self._lock:
            self._handler = handler
            self._owner_of = owner_of or self._owner_of
            waiting, self._waiting = self._waiting, []
        for kind, row_id in waiting:
            self.enqueue(kind, row_id)

    def enqueue(self, kind: str, row_id: int) -> None:
        """Run `handler` on a job on a worker thread: this one, or one of another owner whose
        turn comes first."""
        owner = self._owner(kind, row_id)
        with self._lock:
            if self._handler is None:
                self._waiting.append((kind, row_id))
                return
            self._ready.push(owner, (kind, row_id))
            future = self._executor.submit(self._run_next, self._handler)
            self._futures.add(future)
        future.add_done_callback(self._forget)

    def wait_idle(self, timeout_s: float | None = None) -> bool:
        """Wait until every enqueued job (and any it enqueued) has finished; False on timeout."""
        import time

        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            with self._lock:
                pending = list(self._futures)
            if not pending:
                return True
            for future in pending:
                left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
                try:
                    future.result(timeout=left)
                except TimeoutError:
                    return False

    def shutdown(self, *, wait: bool = True) -> None:
        """Stop taking jobs; with `wait`, let the running and queued ones finish."""
        self._executor.shutdown(wait=wait, cancel_futures=not wait)

    def _forget(self, future: Future[None]) -> None:
        with self._lock:
            self._futures.discard(future)

    def _owner(self, kind: str, row_id: int) -> Hashable:
        if self._owner_of is None:
            return None
        try:
            return self._owner_of(kind, row_id)
        except Exception:
            logger.exception("the owner of job %s %d could not be read", kind, row_id)
            return None

    def _run_next(self, handler: JobHandler) -> None:
        """Run the job whose turn it is (each enqueue submits one of these, so every job
        pushed is popped once)."""
        with self._lock:
            kind, row_id = self._ready.pop()
        try:
            handler(kind, row_id)
        except Exception:
            logger.exception("job %s %d stopped with an error", kind, row_id)


class RecordingJobQueue:
    """A queue that only records what was enqueued (for tests and dry runs)."""

    def __init__(self) -> None:
        self.jobs: list[tuple[str, int]] = []

    def enqueue(self, kind: str, row_id: int) -> None:
        self.jobs.append((kind, row_id))
