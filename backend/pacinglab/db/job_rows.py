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
"""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Any, Literal, get_args

from sqlalchemy import JSON, CheckConstraint, ForeignKey, String, Text, func, or_, select, update
from sqlalchemy.orm import Mapped, Session, mapped_column

from pacinglab.db.base import UtcDateTime, utc_now
from pacinglab.services_errors import NotFound, QueueFull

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


def claim_queued(db_session: Session, model: Any, row_id: int) -> bool:
    """Mark row `row_id` running if it is queued, with a lease of DEFAULT_LEASE_S; True when
    this caller got it (one conditional UPDATE: of several workers, exactly one gets it)."""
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
        )
        .execution_options(synchronize_session=False)
    )
    return outcome.rowcount == 1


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
    """Give a running row back to the queue (its worker could not go on); False when it is not
    running."""
    outcome = db_session.execute(
        update(model)
        .where(model.id == row_id, model.status == "running")
        .values(status="queued", started_at=None, lease_until=None, enqueued_at=utc_now())
        .execution_options(synchronize_session=False)
    )
    return outcome.rowcount == 1


def requeue_expired(db_session: Session, model: Any, row_ids: list[int] | None = None) -> list[int]:
    """Put back in the queue the running rows whose lease has expired (their worker died or
    hangs), or that have none (claimed before leases existed); returns their ids. Of several
    processes doing this at once, each row is requeued by one (a conditional UPDATE per row).
    With `row_ids`, only those rows are considered."""
    now = utc_now()
    expired = (model.status == "running", or_(model.lease_until.is_(None), model.lease_until < now))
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


def requeue_interrupted(db_session: Session, model: Any) -> list[int]:
    """Put every row left running back in the queue; returns all queued ids.

    Only for a database with a single worker process (the embedded queue on SQLite), at its
    start-up; with several processes, use `requeue_expired`, which leaves alone the rows whose
    worker is alive.
    """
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


def require_queue_room(
    db_session: Session, *, user_id: int, added: int, limit: int | None, what: str
) -> None:
    """QueueFull when user `user_id`, with the `added` queued rows just flushed in this
    transaction, has more than `limit` jobs queued (None: no limit); `what` names the added
    ones ("3 solves"). The caller rolls back, so nothing of the refused request stays."""
    if limit is None or added <= 0:
        return
    queued = queued_count(db_session, user_id)
    if queued > limit:
        raise QueueFull(
            f"you have {queued - added} solves and lab tests queued and may have at most "
            f"{limit}; {what} would make {queued}. Nothing was queued: wait for some to start "
            f"(or cancel some) and send the request again in {QUEUE_FULL_RETRY_AFTER_S} s",
            retry_after_s=QUEUE_FULL_RETRY_AFTER_S,
        )
