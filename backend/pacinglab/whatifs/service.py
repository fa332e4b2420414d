"""What-if runs: asked for by a coach, computed by a job, read by the coach and the athlete.

A run is one base problem (an athlete on a course with the options of a solve) and a list of
changes (`KEY=CHANGE`); its job solves the base and then each changed problem
(`pacinglab.solver.what_if`, the core of `pacinglab whatif`), writing `rows_done` as it goes.
Everything the job would refuse is refused when the run is asked for: a bad option as for a
solve, a bad change naming its place in `vary`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.courses import service as courses_service
from pacinglab.db.base import json_safe, utc_now
from pacinglab.db.engine import defer_job
from pacinglab.db.job_rows import JobRows
from pacinglab.errors import FieldError, NotFound
from pacinglab.jobs.limits import require_queue_room
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.sensitivity import (
    DEFAULT_CHANGES,
    ChangeError,
    base_values,
    check_changes,
    what_if,
)
from pacinglab.solves import service as solves_service
from pacinglab.users.models import User
from pacinglab.whatifs.models import WhatIfRun

JOB_KIND = "whatif"


def create(
    *,
    db_session: Session,
    user: User,
    athlete_id: int,
    course_id: int,
    options: dict[str, Any] | None = None,
    vary: Sequence[str] | None = None,
    max_queued: int | None = None,
) -> WhatIfRun:
    """Queue a what-if run of the athlete on the course (enqueued once the transaction
    commits); `vary` None is the default table (`DEFAULT_CHANGES`).

    Only the athlete's coach asks for one (Forbidden otherwise); the course must be one they
    can see. A bad option is a FieldError under `options` (as for a solve), a bad change one
    under `("vary", index)` naming the keys; QueueFull when the user would have more than
    `max_queued` jobs queued (None: no limit)."""
    athlete = athletes_service.get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="ask for what-ifs"
    )
    course = courses_service.get(db_session=db_session, user=user, course_id=course_id)
    request = solves_service.request_for(
        course=course, profile=athletes_service.profile_of(athlete), options=options
    )
    changes = list(DEFAULT_CHANGES if vary is None else vary)
    try:
        check_changes(request, changes)
    except ChangeError as error:
        raise FieldError(str(error), loc=("vary", error.index)) from None
    row = WhatIfRun(
        athlete_id=athlete.id,
        course_id=course.id,
        options=json_safe(request.options()),
        vary=changes,
        athlete_profile=dict(athlete.profile),
        status="queued",
        progress=0.0,
        rows_done=0,
        rows_total=len(changes),
        created_by_id=user.id,
    )
    db_session.add(row)
    db_session.flush()
    require_queue_room(
        db_session, user_id=user.id, added=1, limit=max_queued, what="this what-if run"
    )
    defer_job(db_session, JOB_KIND, row.id)
    return row


def get(*, db_session: Session, user: User, whatif_id: int) -> WhatIfRun:
    """A what-if run of an athlete `user` may see; NotFound otherwise."""
    row = db_session.scalars(
        select(WhatIfRun).where(
            WhatIfRun.id == whatif_id,
            WhatIfRun.athlete_id.in_(athletes_service.visible_athlete_ids(user)),
        )
    ).first()
    if row is None:
        raise NotFound(f"no what-if run {whatif_id} among the what-if runs you can see")
    return row


def cancel_or_delete(*, db_session: Session, user: User, whatif_id: int) -> None:
    """`DELETE /solves/whatif/{id}` (the athlete's coach only): a queued or running run is
    cancelled (status cancelled, the row kept; its job stops after the row it is solving), a
    finished one (done, failed, cancelled) is deleted."""
    row = get(db_session=db_session, user=user, whatif_id=whatif_id)
    athletes_service.require_coach(user, "cancel or delete what-if runs")
    outcome = db_session.execute(
        update(WhatIfRun)
        .where(WhatIfRun.id == whatif_id, WhatIfRun.status.in_(("queued", "running")))
        .values(status="cancelled", finished_at=utc_now())
        .execution_options(synchronize_session=False)
    )
    if outcome.rowcount != 1:
        db_session.delete(row)
    db_session.flush()


def claim(*, db_session: Session, whatif_id: int) -> bool:
    """Mark a queued run running with nothing solved yet; False when it is not queued."""
    claimed = JobRows(WhatIfRun).claim(db_session, whatif_id)
    if claimed:
        db_session.execute(
            update(WhatIfRun)
            .where(WhatIfRun.id == whatif_id)
            .values(progress=0.0, rows_done=0)
            .execution_options(synchronize_session=False)
        )
    return claimed


def request_of(*, db_session: Session, whatif_id: int) -> tuple[SolveRequest, list[str]]:
    """The base request of a stored run (its course rebuilt from the stored profile, the
    athlete profile snapshot, the options) and its changes."""
    row = db_session.get(WhatIfRun, whatif_id)
    if row is None:
        raise NotFound(f"no what-if run {whatif_id}")
    request = solves_service.stored_request(
        db_session=db_session, row=row, what=f"what-if run {whatif_id}"
    )
    return request, list(row.vary)


def compute(
    *,
    db_session: Session,
    whatif_id: int,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """The table of a stored run (`WhatIfTable.to_dict()` with its `worth` lines), calling
    `progress(rows_done, rows_total)` after the base and each row. The session's read
    transaction ends before the first solve starts."""
    request, changes = request_of(db_session=db_session, whatif_id=whatif_id)
    db_session.rollback()
    table = what_if(request, changes, progress)
    return {**table.to_dict(), "worth": table.worth_lines(base_values(request))}


def set_progress(*, db_session: Session, whatif_id: int, rows_done: int) -> bool:
    """Write how many rows of a running run are solved (and its progress, the base counted as
    one more solve); False when it is not running, and then nothing is written."""
    row = db_session.get(WhatIfRun, whatif_id)
    if row is None:
        return False
    done = min(max(int(rows_done), 0), row.rows_total)
    outcome = db_session.execute(
        update(WhatIfRun)
        .where(WhatIfRun.id == whatif_id, WhatIfRun.status == "running")
        .values(rows_done=done, progress=(done + 1) / (row.rows_total + 1))
        .execution_options(synchronize_session=False)
    )
    return outcome.rowcount == 1


def record_result(*, db_session: Session, whatif_id: int, result: dict[str, Any]) -> WhatIfRun:
    """Store a finished run: status done, every row solved, the table. Only over a running
    row: NotFound when it was cancelled or deleted meanwhile, and nothing is written."""
    outcome = db_session.execute(
        update(WhatIfRun)
        .where(WhatIfRun.id == whatif_id, WhatIfRun.status == "running")
        .values(
            status="done",
            progress=1.0,
            rows_done=WhatIfRun.rows_total,
            result=json_safe(result),
            error=None,
            finished_at=utc_now(),
        )
        .execution_options(synchronize_session=False)
    )
    if outcome.rowcount != 1:
        raise NotFound(f"no running what-if run {whatif_id}: it was cancelled or deleted")
    row = db_session.get(WhatIfRun, whatif_id)
    db_session.refresh(row)
    return row
