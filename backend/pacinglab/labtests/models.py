"""ORM model of a lab test upload and its analysis."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import JSON, CheckConstraint, ForeignKey, Integer, String
from sqlalchemy.orm import Mapped, mapped_column

from pacinglab.db.base import IDS_NEVER_GIVEN_AGAIN, Base, UtcDateTime
from pacinglab.db.job_rows import JobRow, job_status_check

LAB_TEST_KINDS = ("3mt", "interval", "ride")


class LabTest(JobRow, Base):
    """One uploaded file of an athlete and what its analysis found.

    The job's columns are `JobRow`'s: `result` is the analysis document (see
    `pacinglab.labtests.service.analyse`), `error` the reason a failed analysis gives the user;
    `warnings` are the analysis's sentences for the user.
    """

    __tablename__ = "lab_tests"
    __table_args__ = (
        CheckConstraint("kind IN ('3mt', 'interval', 'ride')", name="kind"),
        job_status_check(),
        IDS_NEVER_GIVEN_AGAIN,
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    athlete_id: Mapped[int] = mapped_column(
        ForeignKey("athletes.id", ondelete="CASCADE"), index=True
    )
    kind: Mapped[str] = mapped_column(String(16))
    filename: Mapped[str] = mapped_column(String(255))
    blob_sha256: Mapped[str] = mapped_column(ForeignKey("blobs.sha256"), index=True)
    warnings: Mapped[list[str]] = mapped_column(JSON, default=list)
    applied_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
