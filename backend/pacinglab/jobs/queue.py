"""The job queue interface and its embedded implementation, a thread pool.

A job is a kind (`"labtest"`, `"solve"`) and a row id; the row's status column is the source of
truth, so enqueueing a job twice, or for a finished row, is harmless. The Celery + Redis queue
(`pacinglab.jobs.celery_queue.CeleryJobQueue`, with `PACINGLAB_BROKER_URL`) stands behind the
same `enqueue`.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Protocol, runtime_checkable

logger = logging.getLogger(__name__)

JobHandler = Callable[[str, int], None]


@runtime_checkable
class JobQueue(Protocol):
    """Something that runs job `kind` on row `row_id` some time after `enqueue` returns."""

    def enqueue(self, kind: str, row_id: int) -> None: ...


class ThreadJobQueue:
    """Runs jobs on `workers` threads of this process (the embedded default).

    `handler(kind, row_id)` runs each job; it is given at construction or later with `bind`
    (the handler usually needs sessions whose factory needs this queue). Jobs enqueued before
    `bind` wait and start when it is called.
    """

    def __init__(self, *, workers: int, handler: JobHandler | None = None) -> None:
        self._executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="pacinglab-job")
        self._handler = handler
        self._lock = threading.Lock()
        self._waiting: list[tuple[str, int]] = []
        self._futures: set[Future[None]] = set()

    def bind(self, handler: JobHandler) -> None:
        """Set the function that runs jobs and start those already enqueued."""
        with self._lock:
            self._handler = handler
            waiting, self._waiting = self._waiting, []
        for kind, row_id in waiting:
            self.enqueue(kind, row_id)

    def enqueue(self, kind: str, row_id: int) -> None:
        """Run `handler(kind, row_id)` on a worker thread."""
        with self._lock:
            if self._handler is None:
                self._waiting.append((kind, row_id))
                return
            future = self._executor.submit(self._run, self._handler, kind, row_id)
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

    @staticmethod
    def _run(handler: JobHandler, kind: str, row_id: int) -> None:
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
