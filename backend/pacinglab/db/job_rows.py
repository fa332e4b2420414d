"""Rows that carry a job (lab tests, solves): their shared columns, and their state changes.

`status` is the job's state and the source of truth: queued → running → done | failed, and for a
solve also queued | running → cancelled. A worker claims a queued row by one conditional UPDATE,
so two workers given the same id cannot both run it, and a job for a finished row does nothing;
a result or a failure is written only over a running row (`record_failure`), so nothing a
cancelled job computed lands.

A running row holds a lease: `lease_until`, set by the claim and pushed forward by the worker's
heartbeat (`renew_lease`, written at `heartbeat_at`). A worker that dies stops renewing it; once
it has expired, `requeue_expired` puts the row back in the queue for another worker. A queued
row records when it was last handed to the queue (`enqueued_at`, or `created_at` before that),
so that rows a broker lost can be enqueued again (`stale_queued`).

A row counts the times a worker started it (`attempts`; a start given back after a database
error, `release`, does not count). A job whose lease expired `max_attempts` times, its worker
gone each time (a solve that runs the machine out of memory), is failed with a reason
(`fail_exhausted`) instead of being queued once more.

The Celery workers take jobs in fair order, not by the id their task names (`claim_next`):
round-robin across the users who asked for them, least recently served first
(`pacinglab.jobs.fair`), each user's own jobs first in, first out.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from datetime import datetime, timedelta
from typing import Any, Literal, get_args

from sqlalchemy import (
    JSON,
    CheckConstraint,
    ForeignKey,
    Integer,
    String,
    Text,
    case,
    func,
    or_,
    select,
    text,
    update,
)
from sqlalchemy.orm import Mapped, Session, mapped_column

from pacinglab.db.base import UtcDateTime, utc_now
from pacinglab.errors import NotFound, QueueFull

JobStatus = Literal["queued", "running", "done", "failed"]
JOB_STATUSES: tuple[str, ...] = get_args(JobStatus)
CancellableJobStatus = Literal["queued", "running", "done", "failed", "cancelled"]
"""The states of a job that its user may stop (a solve): `cancelled` ends a queued or running
one, and the row stays."""
CANCELLABLE_JOB_STATUSES: tuple[str, ...] = get_args(CancellableJobStatus)

DEFAULT_LEASE_S = 60.0
"""How long a claim holds a row before its worker's first heartbeat renews it for the lease
the worker is configured with (`PACINGLAB_JOB_LEASE_S`)."""


def job_status_check(statuses: tuple[str, ...] = JOB_STATUSES) -> CheckConstraint:
    """The constraint that keeps `status` one of `statuses` (one per table)."""
    allowed = ", ".join(f"'{status}'" for status in statuses)
    return CheckConstraint(f"status IN ({allowed})", name="status")


class JobRow:
    """The columns of a row that a job computes: its state, its result document or the reason
    it failed, who asked for it, and when it was asked for, started and finished.

    Mix into an ORM model and add `job_status_check()` to its `__table_args__`.
    """

    status: Mapped[str] = mapped_column(String(16), default="queued", index=True)
    result: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    error: Mapped[str | None] = mapped_column(Text)
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    started_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    finished_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    lease_until: Mapped[datetime | None] = mapped_column(UtcDateTime)
    heartbeat_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    enqueued_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    attempts: Mapped[int] = mapped_column(Integer, default=0, server_default="0")


DEFAULT_MAX_ATTEMPTS = 3
"""How many times a job may be started and lose its worker (`PACINGLAB_JOB_MAX_ATTEMPTS`)."""


def claim_queued(db_session: Session, model: Any, row_id: int) -> bool:
    """Mark row `row_id` running if it is queued, with a lease of DEFAULT_LEASE_S, counting
    the attempt; True when this caller got it (one conditional UPDATE: of several workers,
    exactly one gets it). The user who asked for it is marked served now (the fair turns of
    `claim_next`)."""
    now = utc_now()
    outcome = db_session.execute(
        update(model)
        .where(model.id == row_id, model.status == "queued")
        .values(
            status="running",
            started_at=now,
            finished_at=None,
            error=None,
            heartbeat_at=now,
            lease_until=now + timedelta(seconds=DEFAULT_LEASE_S),
            attempts=model.attempts + 1,
        )
        .execution_options(synchronize_session=False)
    )
    if outcome.rowcount != 1:
        return False
    _mark_served(db_session, model, row_id, now)
    return True


def _mark_served(db_session: Session, model: Any, row_id: int, now: datetime) -> None:
    from pacinglab.users.models import User

    owner = select(model.created_by_id).where(model.id == row_id).scalar_subquery()
    db_session.execute(
        update(User)
        .where(User.id == owner)
        .values(jobs_served_at=now)
        .execution_options(synchronize_session=False)
    )


def claim_next(
    db_session: Session,
    claimers: Sequence[tuple[str, Any, Callable[[Session, int], bool]]],
    *,
    tries: int = 10,
) -> tuple[str, int] | None:
    """Claim the queued job whose turn it is, of every `(kind, model, claim)` given (`claim`
    marks one row running, as `claim_queued` does); returns its kind and id, or None when no
    job is queued.

    The turn is the fair one (`pacinglab.jobs.fair.turn_order`): of the users with queued
    jobs, the one whose job last started longest ago (or never) goes first, then their oldest
    queued job, of any kind. On PostgreSQL the candidate row is locked with `FOR UPDATE SKIP
    LOCKED`, so two workers choosing at once take different rows without waiting; the claim
    itself is the conditional UPDATE, so on SQLite too of two workers only one gets a row, and
    the other takes the next (up to `tries` times)."""
    from pacinglab.jobs.fair import Waiting, turn_order
    from pacinglab.users.models import User

    for _ in range(tries):
        first_queued: dict[int | None, datetime] = {}
        for _kind, model, _claim in claimers:
            rows = db_session.execute(
                select(model.created_by_id, func.min(model.created_at))
                .where(model.status == "queued")
                .group_by(model.created_by_id)
            ).all()
            for owner, created_at in rows:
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
            found = _oldest_queued(db_session, claimers, owner)
            if found is None:
                continue  # taken meanwhile, or locked by another worker's claim
            kind, claim, row_id = found
            if claim(db_session, row_id):
                return kind, row_id
            break  # another worker got it first (SQLite): choose again
        else:
            return None
    return None


def _oldest_queued(
    db_session: Session,
    claimers: Sequence[tuple[str, Any, Callable[[Session, int], bool]]],
    owner: int | None,
) -> tuple[str, Callable[[Session, int], bool], int] | None:
    """The oldest queued row of `owner`, of any kind, not locked by another claim; locked
    (PostgreSQL) for this transaction. Only the row returned is locked: a row locked and then
    not claimed would make another worker pass it by."""
    firsts = []
    for kind, model, claim in claimers:
        who = model.created_by_id.is_(None) if owner is None else model.created_by_id == owner
        first = db_session.scalar(
            select(func.min(model.created_at)).where(model.status == "queued", who)
        )
        if first is not None:
            firsts.append((first, kind, model, claim, who))
    for _, kind, model, claim, who in sorted(firsts, key=lambda entry: entry[0]):
        row_id = db_session.scalar(
            select(model.id)
            .where(model.status == "queued", who)
            .order_by(model.created_at, model.id)
            .limit(1)
            .with_for_update(skip_locked=True)
        )
        if row_id is not None:
            return kind, claim, row_id
    return None


def renew_lease(db_session: Session, model: Any, row_id: int, lease_s: float) -> bool:
    """Extend a running row's lease to `lease_s` from now; False when it is not running."""
    now = utc_now()
    outcome = db_session.execute(
        update(model)
        .where(model.id == row_id, model.status == "running")
        .values(heartbeat_at=now, lease_until=now + timedelta(seconds=lease_s))
        .execution_options(synchronize_session=False)
    )
    return outcome.rowcount == 1


def release(db_session: Session, model: Any, row_id: int) -> bool:
    """Give a running row back to the queue (its worker could not go on: the database failed),
    the attempt not counted; False when it is not running."""
    outcome = db_session.execute(
        update(model)
        .where(model.id == row_id, model.status == "running")
        .values(
            status="queued",
            started_at=None,
            lease_until=None,
            enqueued_at=utc_now(),
            attempts=case((model.attempts > 0, model.attempts - 1), else_=0),
        )
        .execution_options(synchronize_session=False)
    )
    return outcome.rowcount == 1


def _expired(model: Any, now: datetime) -> tuple[Any, Any]:
    """A running row whose lease has expired, or that has none (claimed before leases)."""
    return (model.status == "running", or_(model.lease_until.is_(None), model.lease_until < now))


def exhausted_reason(attempts: int) -> str:
    """Why a job whose worker stopped `attempts` times is not run again (shown to the user)."""
    return (
        f"the worker stopped while running this job {attempts} times; it is not tried again. "
        "Something in it stops the worker each time (most often it needs more memory than a "
        "worker has: for a solve, a `fine` grid on a long course). Ask again with a coarser "
        "grid or a shorter course, or ask the operator to look at the workers' logs"
    )


def fail_exhausted(
    db_session: Session, model: Any, max_attempts: int, row_ids: list[int] | None = None
) -> list[int]:
    """Fail the running rows whose lease has expired and that have been started
    `max_attempts` times or more (their worker died each time), with `exhausted_reason`;
    returns their ids. With `row_ids`, only those rows are considered. Run before
    `requeue_expired`, which queues the others again."""
    now = utc_now()
    expired = _expired(model, now)
    query = select(model.id, model.attempts).where(*expired, model.attempts >= max_attempts)
    if row_ids is not None:
        query = query.where(model.id.in_(row_ids))
    failed = []
    for row_id, attempts in db_session.execute(query.order_by(model.id)).all():
        outcome = db_session.execute(
            update(model)
            .where(model.id == row_id, *expired, model.attempts >= max_attempts)
            .values(
                status="failed",
                error=exhausted_reason(attempts),
                result=None,
                lease_until=None,
                finished_at=now,
            )
            .execution_options(synchronize_session=False)
        )
        if outcome.rowcount == 1:
            failed.append(row_id)
    return failed


def requeue_expired(db_session: Session, model: Any, row_ids: list[int] | None = None) -> list[int]:
    """Put back in the queue the running rows whose lease has expired (their worker died or
    hangs), or that have none (claimed before leases existed); returns their ids. Of several
    processes doing this at once, each row is requeued by one (a conditional UPDATE per row).
    With `row_ids`, only those rows are considered."""
    now = utc_now()
    expired = _expired(model, now)
    query = select(model.id).where(*expired).order_by(model.id)
    if row_ids is not None:
        query = query.where(model.id.in_(row_ids))
    requeued = []
    for row_id in db_session.scalars(query).all():
        outcome = db_session.execute(
            update(model)
            .where(model.id == row_id, *expired)
            .values(status="queued", started_at=None, lease_until=None, enqueued_at=now)
            .execution_options(synchronize_session=False)
        )
        if outcome.rowcount == 1:
            requeued.append(row_id)
    return requeued


def stale_queued(db_session: Session, model: Any, older_than_s: float) -> list[int]:
    """The queued rows last enqueued (or created) more than `older_than_s` ago, their
    `enqueued_at` set to now: the caller enqueues them again (a broker may have lost them; a
    job for a row already taken does nothing)."""
    now = utc_now()
    cutoff = now - timedelta(seconds=older_than_s)
    row_ids = list(
        db_session.scalars(
            select(model.id)
            .where(
                model.status == "queued",
                func.coalesce(model.enqueued_at, model.created_at) <= cutoff,
            )
            .order_by(model.id)
        )
    )
    if row_ids:
        db_session.execute(
            update(model)
            .where(model.id.in_(row_ids), model.status == "queued")
            .values(enqueued_at=now)
            .execution_options(synchronize_session=False)
        )
    return row_ids


def requeue_interrupted(
    db_session: Session, model: Any, max_attempts: int = DEFAULT_MAX_ATTEMPTS
) -> list[int]:
    """Put every row left running back in the queue, except those started `max_attempts`
    times, which fail (`exhausted_reason`: the process stopped while running each); returns
    all queued ids.

    Only for a database with a single worker process (the embedded queue on SQLite), at its
    start-up; with several processes, use `requeue_expired`, which leaves alone the rows whose
    worker is alive.
    """
    for row_id, attempts in db_session.execute(
        select(model.id, model.attempts).where(
            model.status == "running", model.attempts >= max_attempts
        )
    ).all():
        db_session.execute(
            update(model)
            .where(model.id == row_id, model.status == "running")
            .values(
                status="failed",
                error=exhausted_reason(attempts),
                result=None,
                lease_until=None,
                finished_at=utc_now(),
            )
            .execution_options(synchronize_session=False)
        )
    db_session.execute(
        update(model)
        .where(model.status == "running")
        .values(status="queued", started_at=None, lease_until=None)
        .execution_options(synchronize_session=False)
    )
    return list(
        db_session.scalars(select(model.id).where(model.status == "queued").order_by(model.id))
    )


def record_failure(db_session: Session, model: Any, row_id: int, reason: str, what: str) -> Any:
    """Mark row `row_id` failed with `reason` (shown to the user); NotFound naming `what` when
    the row is gone (deleted while its job ran) or no longer running (cancelled)."""
    outcome = db_session.execute(
        update(model)
        .where(model.id == row_id, model.status == "running")
        .values(status="failed", error=reason, result=None, finished_at=utc_now())
        .execution_options(synchronize_session=False)
    )
    if outcome.rowcount != 1:
        raise NotFound(f"no running {what} {row_id}")
    return db_session.get(model, row_id)


def owner_of(db_session: Session, model: Any, row_id: int) -> int | None:
    """Who asked for row `row_id`'s job (`created_by_id`); None when the row or its user is gone."""
    return db_session.scalar(select(model.created_by_id).where(model.id == row_id))


QUEUE_FULL_RETRY_AFTER_S = 60
"""What a submission refused for a full queue asks the client to wait: about the time two
workers take to finish a few `fine` solves and make room."""


def job_models() -> list[Any]:
    """The ORM models that carry a job (every mapped `JobRow`: lab tests, solves)."""
    from pacinglab.db.registry import load_models

    load_models()
    return [model for model in JobRow.__subclasses__() if hasattr(model, "__table__")]


def queued_count(db_session: Session, user_id: int) -> int:
    """How many jobs user `user_id` asked for are queued (not yet running), of every kind."""
    return sum(
        db_session.scalar(
            select(func.count())
            .select_from(model)
            .where(model.created_by_id == user_id, model.status == "queued")
        )
        or 0
        for model in job_models()
    )


QUEUE_LOCK_CLASS = 0x5051
"""The first key of the PostgreSQL advisory lock that serialises one user's submissions
(`pg_advisory_xact_lock(QUEUE_LOCK_CLASS, user id)`), kept apart from other advisory locks."""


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
