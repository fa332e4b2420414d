"""Claiming jobs: one row of a kind (`claim`), or the queued job whose turn it is of every
kind (`claim_next`), its owner marked served either way.

The Celery workers take jobs in fair order, not by the id their task names: round-robin across
the users who asked for them, the one served least recently first (`pacinglab.jobs.fair`),
each user's own jobs first in, first out. A user's turn is kept in the database
(`users.jobs_served_at`), written by every claim of one of their jobs.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from typing import Any

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from pacinglab.db.base import utc_now
from pacinglab.jobs.fair import Waiting, turn_order
from pacinglab.jobs.kinds import JobKind
from pacinglab.users.models import User


def claim(db_session: Session, kind: JobKind[Any], row_id: int) -> bool:
    """Mark row `row_id` of `kind` running if it is queued (`kind.claim`: one conditional
    UPDATE, so of several workers exactly one gets it); True when this caller got it, and then
    the user who asked for it is marked served now (the fair turns of `claim_next`)."""
    if not kind.claim(db_session, row_id):
        return False
    mark_served(db_session, kind, row_id, utc_now())
    return True


def mark_served(db_session: Session, kind: JobKind[Any], row_id: int, now: datetime) -> None:
    """Write `now` as when the user who asked for row `row_id` of `kind` was last served."""
    model = kind.model
    owner = select(model.created_by_id).where(model.id == row_id).scalar_subquery()
    db_session.execute(
        update(User)
        .where(User.id == owner)
        .values(jobs_served_at=now)
        .execution_options(synchronize_session=False)
    )


def claim_next(
    db_session: Session, kinds: Sequence[JobKind[Any]], *, tries: int = 10
) -> tuple[str, int] | None:
    """Claim the queued job whose turn it is, of every kind given (`claim`); returns its kind
    and id, or None when no job is queued.

    The turn is the fair one (`pacinglab.jobs.fair.turn_order`): of the users with queued
    jobs, the one whose job last started longest ago (or never) goes first, then their oldest
    queued job, of any kind. On PostgreSQL the candidate row is locked with `FOR UPDATE SKIP
    LOCKED`, so two workers choosing at once take different rows without waiting; the claim
    itself is the conditional UPDATE, so on SQLite too of two workers only one gets a row, and
    the other takes the next (up to `tries` times)."""
    for _ in range(tries):
        first_queued: dict[int | None, datetime] = {}
        for kind in kinds:
            for owner, created_at in kind.rows.first_queued_by_owner(db_session):
                if owner not in first_queued or created_at < first_queued[owner]:
                    first_queued[owner] = created_at
        if not first_queued:
            return None
        owners = [owner for owner in first_queued if owner is not None]
        served = dict(
            db_session.execute(
                select(User.id, User.jobs_served_at).where(User.id.in_(owners))
            ).all()
        )
        waiting = [Waiting(owner, served.get(owner), first_queued[owner]) for owner in first_queued]
        for owner in turn_order(waiting):
            found = _oldest_queued(db_session, kinds, owner)
            if found is None:
                continue  # taken meanwhile, or locked by another worker's claim
            kind, row_id = found
            if claim(db_session, kind, row_id):
                return kind.name, row_id
            break  # another worker got it first (SQLite): choose again
        else:
            return None
    return None


def _oldest_queued(
    db_session: Session, kinds: Sequence[JobKind[Any]], owner: Any
) -> tuple[JobKind[Any], int] | None:
    """The oldest queued row of `owner`, of any kind, not locked by another claim; locked
    (PostgreSQL) for this transaction. Only the row returned is locked: a row locked and then
    not claimed would make another worker pass it by."""
    firsts = []
    for kind in kinds:
        first = kind.rows.first_queued_at(db_session, owner)
        if first is not None:
            firsts.append((first, kind))
    for _, kind in sorted(firsts, key=lambda entry: entry[0]):
        row_id = kind.rows.lock_oldest_queued(db_session, owner)
        if row_id is not None:
            return kind, row_id
    return None
