"""ORM model of a what-if run: one base problem and the table of its changed problems."""

from __future__ import annotations

from typing import Any

from sqlalchemy import JSON, CheckConstraint, Float, ForeignKey, Integer
from sqlalchemy.orm import Mapped, mapped_column

from pacinglab.db.base import IDS_NEVER_GIVEN_AGAIN, Base
from pacinglab.db.job_rows import CANCELLABLE_JOB_STATUSES, JobRow, job_status_check


class WhatIfRun(JobRow, Base):
    """A what-if table of an athlete on a course (the job's columns are `JobRow`'s): the base
    request (`options`, the `athlete_profile` when it was asked for), the changes (`vary`,
    `KEY=CHANGE` strings as given) and, once done, the table (`WhatIfTable.to_dict()` and its
    `worth` lines) in `result`.

    `rows_done` of `rows_total` changed problems are solved while it runs, after the base
    (`progress` from 0 to 1 counts the base as one more). A queued or running run may be
    cancelled (`status` cancelled); the row stays, without a result.
    """

    __tablename__ = "whatif_runs"
    __table_args__ = (
        job_status_check(CANCELLABLE_JOB_STATUSES),
        CheckConstraint("progress >= 0 AND progress <= 1", name="progress"),
        CheckConstraint("rows_done >= 0 AND rows_done <= rows_total", name="rows_done"),
        IDS_NEVER_GIVEN_AGAIN,
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    athlete_id: Mapped[int] = mapped_column(
        ForeignKey("athletes.id", ondelete="CASCADE"), index=True
    )
    course_id: Mapped[int] = mapped_column(ForeignKey("courses.id", ondelete="CASCADE"), index=True)
    options: Mapped[dict[str, Any]] = mapped_column(JSON)
    vary: Mapped[list[str]] = mapped_column(JSON)
    athlete_profile: Mapped[dict[str, Any]] = mapped_column(JSON)
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    rows_done: Mapped[int] = mapped_column(Integer, default=0)
    rows_total: Mapped[int] = mapped_column(Integer)
