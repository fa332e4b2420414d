"""Round-robin order of waiting jobs across their owners, so that one coach's flood of jobs
does not starve another coach's one.

Each owner (the coach who asked for the job, `created_by_id`) has a first-in, first-out line
of their own; the next job is taken from the owners in turn, one each, in the order in which
they last joined the rotation. An owner whose line empties leaves the rotation and joins it
again, at its end, with their next job. So with coach A's 2,000 jobs waiting and coach B
asking for one, B's job is at most the second to start (A's, then B's, then A's ...), and
with n owners waiting each waits at most n - 1 other jobs between two of theirs.

Plain data, no threads and no database: the embedded queue (`pacinglab.jobs.queue`) holds
one under its lock.

The Celery workers share no memory, so their turns are kept in the database instead: each
user's `jobs_served_at`, written when one of their jobs starts. `turn_order` is the same rule
read from there: the owner served least recently goes first, and one never served before any
other (in the rotation above a newcomer waits behind the owners already waiting; either way a
single job behind a flood of another owner's is at most the second to start). A worker given
any task claims the first queued job of the first owner in that order
(`pacinglab.jobs.claims.claim_next`).
"""

from __future__ import annotations

from collections import OrderedDict, deque
from collections.abc import Hashable, Iterable
from dataclasses import dataclass
from datetime import datetime
from typing import Generic, TypeVar

Item = TypeVar("Item")


class RoundRobin(Generic[Item]):
    """Items waiting per owner, taken one owner at a time in turn (FIFO within an owner)."""

    def __init__(self) -> None:
        self._lines: OrderedDict[Hashable, deque[Item]] = OrderedDict()
        self._count = 0

    def push(self, owner: Hashable, item: Item) -> None:
        """Put `item` at the end of `owner`'s line (a new owner joins the rotation last)."""
        line = self._lines.get(owner)
        if line is None:
            line = self._lines[owner] = deque()
        line.append(item)
        self._count += 1

    def pop(self) -> Item:
        """The first item of the owner whose turn it is; that owner's turn then passes to the
        back of the rotation. IndexError when nothing waits."""
        if not self._lines:
            raise IndexError("no job is waiting")
        owner, line = next(iter(self._lines.items()))
        item = line.popleft()
        self._count -= 1
        if line:
            self._lines.move_to_end(owner)
        else:
            del self._lines[owner]
        return item

    def __len__(self) -> int:
        return self._count

    def owners(self) -> list[Hashable]:
        """The owners with items waiting, in the order of their next turns."""
        return list(self._lines)


@dataclass(frozen=True)
class Waiting:
    """An owner with jobs waiting: when one of their jobs last started (None: never) and when
    their oldest waiting job was asked for."""

    owner: Hashable
    served_at: datetime | None
    first_waiting_at: datetime


def turn_order(waiting: Iterable[Waiting]) -> list[Hashable]:
    """The owners in the order of their turns: never served first, then the one served least
    recently; between equals, the one whose oldest job has waited longest."""
    ordered = sorted(
        waiting,
        key=lambda entry: (
            entry.served_at is not None,
            entry.served_at or entry.first_waiting_at,
            entry.first_waiting_at,
        ),
    )
    return [entry.owner for entry in ordered]
