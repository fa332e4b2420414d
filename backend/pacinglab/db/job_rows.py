"""Rows that carry a job (lab tests, solves, what-if runs): their shared columns (`JobRow`),
and the state changes of one job table's rows (`JobRows`).

`status` is the job's state and the source of truth: queued → running → done | failed, and for a
solve also queued | running → cancelled. A worker claims a queued row by one conditional UPDATE,
so two workers given the same id cannot both run it, and a job for a finished row does nothing;
a result or a failure is written only over a running row (`JobRows.fail`), so nothing a
cancelled job computed lands.

A running row holds a lease: `lease_until`, set by the claim and pushed forward by the worker's
heartbeat (`JobRows.renew`, written at `heartbeat_at`). A worker that dies stops renewing it;
once it has expired, `requeue_expired` puts the row back in the queue for another worker. A
queued row records when it was last handed to the queue (`enqueued_at`, or `created_at` before
that), so that rows a broker lost can be enqueued again (`stale_queued`).

A row counts the times a worker started it (`attempts`; a start given back after a database
error, `release`, does not count). A job whose lease expired `max_attempts` times, its worker
gone each time (a solve that runs the machine out of memory), is failed with a reason
(`fail_exhausted`) instead of being queued once more.

Which job runs next, the coaches' queue limit and the marking of a coach served are the job
layer's (`pacinglab.jobs.claims`, `pacinglab.jobs.limits`); here are only the rows' queries.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timedelta
from typing import TYPE_CHECKING, Any, Generic, Literal, TypeVar, get_args

from sqlalchemy import (
    JSON,
    CheckConstraint,
    ColumnElement,
    ForeignKey,
    Integer,
    String,
    Text,
    case,
    func,
    or_,
    select,
    update,
)
from sqlalchemy.orm import Mapped, Session, mapped_column

from pacinglab.db.base import UtcDateTime, utc_now
from pacinglab.errors import NotFound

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

    if TYPE_CHECKING:
        id: Mapped[int]  # each model's own primary key


DEFAULT_MAX_ATTEMPTS = 3
"""How many times a job may be started and lose its worker (`PACINGLAB_JOB_MAX_ATTEMPTS`)."""


Row = TypeVar("Row", bound=JobRow)


def exhausted_reason(attempts: int) -> str:
    """Why a job whose worker stopped `attempts` times is not run again (shown to the user)."""
    return (
        f"the worker stopped while running this job {attempts} times; it is not tried again. "
        "Something in it stops the worker each time (most often it needs more memory than a "
        "worker has: for a solve, a `fine` grid on a long course). Ask again with a coarser "
        "grid or a shorter course, or ask the operator to look at the workers' logs"
    )


@dataclass(frozen=True)
class JobRows(Generic[Row]):
    """The state changes of the rows of one job table, `model` (a mapped `JobRow`): each a
    conditional UPDATE, so that of several workers doing one at once exactly one succeeds.
    The caller commits."""

    model: type[Row]

    def claim(self, db_session: Session, row_id: int) -> bool:
        """Mark row `row_id` running if it is queued, with a lease of DEFAULT_LEASE_S, counting
        the attempt; True when this caller got it."""
        model, now = self.model, utc_now()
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
        return outcome.rowcount == 1

    def is_running(self, db_session: Session, row_id: int) -> bool:
        """Whether row `row_id` is running: False once it is cancelled, finished or deleted."""
        model = self.model
        return db_session.scalar(select(model.status).where(model.id == row_id)) == "running"

    def renew(self, db_session: Session, row_id: int, lease_s: float) -> bool:
        """Extend a running row's lease to `lease_s` from now; False when it is not running."""
        model, now = self.model, utc_now()
        outcome = db_session.execute(
            update(model)
            .where(model.id == row_id, model.status == "running")
            .values(heartbeat_at=now, lease_until=now + timedelta(seconds=lease_s))
            .execution_options(synchronize_session=False)
        )
        return outcome.rowcount == 1

    def release(self, db_session: Session, row_id: int) -> bool:
        """Give a running row back to the queue (its worker could not go on: the database
        failed), the attempt not counted; False when it is not running."""
        model = self.model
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

    def fail(self, db_session: Session, row_id: int, reason: str, what: str) -> Row:
        """Mark row `row_id` failed with `reason` (shown to the user); NotFound naming `what`
        when the row is gone (deleted while its job ran) or no longer running (cancelled)."""
        model = self.model
        outcome = db_session.execute(
            update(model)
            .where(model.id == row_id, model.status == "running")
            .values(status="failed", error=reason, result=None, finished_at=utc_now())
            .execution_options(synchronize_session=False)
        )
        row = db_session.get(model, row_id) if outcome.rowcount == 1 else None
        if row is None:
            raise NotFound(f"no running {what} {row_id}")
        return row

    def _expired(self, now: datetime) -> tuple[ColumnElement[bool], ColumnElement[bool]]:
        """A running row whose lease has expired, or that has none (claimed before leases)."""
        model = self.model
        return (
            model.status == "running",
            or_(model.lease_until.is_(None), model.lease_until < now),
        )

    def fail_exhausted(
        self, db_session: Session, max_attempts: int, row_ids: list[int] | None = None
    ) -> list[int]:
        """Fail the running rows whose lease has expired and that have been started
        `max_attempts` times or more (their worker died each time), with `exhausted_reason`;
        returns their ids. With `row_ids`, only those rows are considered. Run before
        `requeue_expired`, which queues the others again."""
        model, now = self.model, utc_now()
        expired = self._expired(now)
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

    def requeue_expired(self, db_session: Session, row_ids: list[int] | None = None) -> list[int]:
        """Put back in the queue the running rows whose lease has expired (their worker died
        or hangs), or that have none (claimed before leases existed); returns their ids. Of
        several processes doing this at once, each row is requeued by one (a conditional
        UPDATE per row). With `row_ids`, only those rows are considered."""
        model, now = self.model, utc_now()
        expired = self._expired(now)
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

    def stale_queued(self, db_session: Session, older_than_s: float) -> list[int]:
        """The queued rows last enqueued (or created) more than `older_than_s` ago, their
        `enqueued_at` set to now: the caller enqueues them again (a broker may have lost them;
        a job for a row already taken does nothing)."""
        model, now = self.model, utc_now()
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
        self, db_session: Session, max_attempts: int = DEFAULT_MAX_ATTEMPTS
    ) -> list[int]:
        """Put every row left running back in the queue, except those started `max_attempts`
        times, which fail (`exhausted_reason`: the process stopped while running each);
        returns all queued ids.

        Only for a database with a single worker process (the embedded queue on SQLite), at
        its start-up; with several processes, use `requeue_expired`, which leaves alone the
        rows whose worker is alive.
        """
        model = self.model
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

    def owner_of(self, db_session: Session, row_id: int) -> int | None:
        """Who asked for row `row_id`'s job (`created_by_id`); None when the row or its user
        is gone."""
        model = self.model
        return db_session.scalar(select(model.created_by_id).where(model.id == row_id))

    def queued_count(self, db_session: Session, user_id: int) -> int:
        """How many rows user `user_id` asked for are queued (not yet running)."""
        model = self.model
        return (
            db_session.scalar(
                select(func.count())
                .select_from(model)
                .where(model.created_by_id == user_id, model.status == "queued")
            )
            or 0
        )

    def first_queued_by_owner(self, db_session: Session) -> list[tuple[int | None, datetime]]:
        """Each user with queued rows (None: a user since deleted) and when the oldest of them
        was asked for."""
        model = self.model
        rows = db_session.execute(
            select(model.created_by_id, func.min(model.created_at))
            .where(model.status == "queued")
            .group_by(model.created_by_id)
        ).all()
        return [(owner, created_at) for owner, created_at in rows]

    def _queued_of(self, owner: int | None) -> tuple[ColumnElement[bool], ColumnElement[bool]]:
        model = self.model
        who = model.created_by_id.is_(None) if owner is None else model.created_by_id == owner
        return model.status == "queued", who

    def first_queued_at(self, db_session: Session, owner: int | None) -> datetime | None:
        """When `owner`'s oldest queued row was asked for; None when they have none."""
        model = self.model
        return db_session.scalar(select(func.min(model.created_at)).where(*self._queued_of(owner)))

    def lock_oldest_queued(self, db_session: Session, owner: int | None) -> int | None:
        """The id of `owner`'s oldest queued row not locked by another transaction, locked
        (PostgreSQL: `FOR UPDATE SKIP LOCKED`) for this one; None when there is none."""
        model = self.model
        return db_session.scalar(
            select(model.id)
            .where(*self._queued_of(owner))
            .order_by(model.created_at, model.id)
            .limit(1)
            .with_for_update(skip_locked=True)
        )
