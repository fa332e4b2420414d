"""State changes of rows that carry a job status (`queued | running | done | failed`).

The row is the source of truth: a worker claims a queued row by one conditional UPDATE, so two
workers given the same id cannot both run it, and a job for a finished row does nothing.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from pacinglab.db.base import utc_now
from pacinglab.services_errors import NotFound


def claim_queued(db_session: Session, model: Any, row_id: int) -> bool:
    """Mark row `row_id` running if it is queued; True when this caller got it."""
    outcome = db_session.execute(
        update(model)
        .where(model.id == row_id, model.status == "queued")
        .values(status="running", started_at=utc_now(), finished_at=None, error=None)
        .execution_options(synchronize_session=False)
    )
    return outcome.rowcount == 1


def requeue_interrupted(db_session: Session, model: Any) -> list[int]:
    """Put rows left running by a stopped worker back in the queue; returns the queued ids.

    Call it at start-up, before any worker of this database runs.
    """
    db_session.execute(
        update(model)
        .where(model.status == "running")
        .values(status="queued", started_at=None)
        .execution_options(synchronize_session=False)
    )
    return list(
        db_session.scalars(select(model.id).where(model.status == "queued").order_by(model.id))
    )


def record_failure(db_session: Session, model: Any, row_id: int, reason: str, what: str) -> Any:
    """Mark row `row_id` failed with `reason` (shown to the user); NotFound naming `what` when
    the row is gone (deleted while its job ran)."""
    row = db_session.get(model, row_id)
    if row is None:
        raise NotFound(f"no {what} {row_id}")
    row.status, row.error, row.result = "failed", reason, None
    row.finished_at = utc_now()
    db_session.flush()
    return row
