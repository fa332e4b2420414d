"""The embedded queue starts waiting jobs round-robin across coaches (`pacinglab.jobs.fair`):
one coach's flood does not hold back another coach's job."""

from __future__ import annotations

import threading

import pytest

from pacinglab.jobs.fair import RoundRobin
from pacinglab.jobs.queue import ThreadJobQueue


def test_round_robin_takes_one_job_per_owner_in_turn() -> None:
    lines: RoundRobin[str] = RoundRobin()
    for item in ("a1", "a2", "a3"):
        lines.push("A", item)
    lines.push("B", "b1")
    lines.push("C", "c1")
    lines.push("B", "b2")
    assert len(lines) == 6
    # A, B, C in the order they joined; FIFO within each; an emptied owner leaves the turn
    assert [lines.pop() for _ in range(6)] == ["a1", "b1", "c1", "a2", "b2", "a3"]
    assert len(lines) == 0 and lines.owners() == []
    with pytest.raises(IndexError, match="no job is waiting"):
        lines.pop()


def test_an_owner_back_after_emptying_joins_the_turn_last() -> None:
    lines: RoundRobin[str] = RoundRobin()
    lines.push("A", "a1")
    lines.push("B", "b1")
    lines.push("B", "b2")
    assert lines.pop() == "a1"  # A leaves the rotation: its line is empty
    lines.push("A", "a2")  # ... and joins again behind B
    assert lines.owners() == ["B", "A"]
    assert [lines.pop() for _ in range(3)] == ["b1", "a2", "b2"]


def flood_then_one(owner_of) -> list[tuple[str, int]]:
    """One worker; coach 1 enqueues 50 jobs (the first holds the worker until all are
    enqueued), then coach 2 enqueues one; the order in which the jobs ran."""
    ran: list[tuple[str, int]] = []
    release = threading.Event()

    def handler(kind: str, row_id: int) -> None:
        if row_id == 0:
            assert release.wait(10.0)
        ran.append((kind, row_id))

    queue = ThreadJobQueue(workers=1, handler=handler, owner_of=owner_of)
    for row_id in range(50):
        queue.enqueue("solve", row_id)
    queue.enqueue("solve", 1_000)
    release.set()
    assert queue.wait_idle(10.0)
    queue.shutdown()
    return ran


def test_another_coachs_job_runs_within_the_next_two() -> None:
    owners = {row_id: 1 for row_id in range(50)} | {1_000: 2}
    ran = flood_then_one(lambda kind, row_id: owners[row_id])
    # job 0 ran first; coach 2's job is second or third: second where the worker took job 0
    # only after coach 2 had enqueued (the turn then passes to coach 2), third where it took
    # job 0 at once (coach 1's line emptied, and it rejoined ahead of coach 2 with job 1)
    order = [row_id for _, row_id in ran]
    assert order[0] == 0 and order.index(1_000) in (1, 2), order[:4]
    assert [row_id for row_id in order if row_id != 1_000][:4] == [0, 1, 2, 3]
    assert sorted(row_id for _, row_id in ran) == [*range(50), 1_000]  # every job ran once


def test_without_owners_the_queue_is_first_in_first_out() -> None:
    ran = flood_then_one(None)
    # what round-robin fixes: the late job waits behind all 50
    assert [row_id for _, row_id in ran] == [*range(50), 1_000]
