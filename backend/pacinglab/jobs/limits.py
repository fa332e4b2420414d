"""The per-coach limit on queued jobs (`PACINGLAB_MAX_QUEUED_PER_COACH`, 429 past it), of
every job kind (`pacinglab.jobs.kinds`), and the lock that makes it hold for submissions
that arrive at the same instant."""

from __future__ import annotations

from sqlalchemy import text
from sqlalchemy.orm import Session

from pacinglab.errors import QueueFull
from pacinglab.jobs.kinds import job_kinds

QUEUE_FULL_RETRY_AFTER_S = 60
"""What a submission refused for a full queue asks the client to wait: about the time two
workers take to finish a few `fine` solves and make room."""

QUEUE_LOCK_CLASS = 0x5051
"""The first key of the PostgreSQL advisory lock that serialises one user's submissions
(`pg_advisory_xact_lock(QUEUE_LOCK_CLASS, user id)`), kept apart from other advisory locks."""


def queued_count(db_session: Session, user_id: int) -> int:
    """How many jobs user `user_id` asked for are queued (not yet running), of every kind."""
    return sum(kind.rows.queued_count(db_session, user_id) for kind in job_kinds().values())


def lock_user_queue(db_session: Session, user_id: int) -> None:
    """Hold, until this transaction ends, the lock that makes one user's count-and-insert of
    queued jobs one at a time. PostgreSQL: a transaction-level advisory lock on the user's id
    (a second submission of theirs waits here, then counts the first one's rows, committed by
    then). SQLite: the database's write lock, which the caller's INSERT of the new rows has
    taken already (SQLite has one writer at a time, held to the commit), so nothing to add."""
    if db_session.get_bind().dialect.name == "postgresql":
        db_session.execute(
            text("SELECT pg_advisory_xact_lock(:lock_class, :user_id)"),
            {"lock_class": QUEUE_LOCK_CLASS, "user_id": user_id},
        )


def require_queue_room(
    db_session: Session, *, user_id: int, added: int, limit: int | None, what: str
) -> None:
    """QueueFull when user `user_id`, with the `added` queued rows just flushed in this
    transaction, has more than `limit` jobs queued (None: no limit); `what` names the added
    ones ("3 solves"). The caller rolls back, so nothing of the refused request stays.

    The count is taken under `lock_user_queue`, so the limit holds exactly for submissions
    that arrive at the same instant: the second counts the first's rows."""
    if limit is None or added <= 0:
        return
    lock_user_queue(db_session, user_id)
    queued = queued_count(db_session, user_id)
    if queued > limit:
        raise QueueFull(
            f"you have {queued - added} solves, what-if runs and lab tests queued and may have "
            f"at most {limit}; {what} would make {queued}. Nothing was queued: wait for some to "
            f"start (or cancel some) and send the request again in {QUEUE_FULL_RETRY_AFTER_S} s",
            retry_after_s=QUEUE_FULL_RETRY_AFTER_S,
        )
