"""ORM model of a stored course."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, Float, ForeignKey, Integer, String
from sqlalchemy.orm import Mapped, mapped_column

from pacinglab.db.base import IDS_NEVER_GIVEN_AGAIN, Base, UtcDateTime, utc_now


class Course(Base):
    """A course a user uploaded: its summary (`course_summary`), the cleaned profile (every
    field of `pacinglab.physics.course.Course`, arrays as lists) and the original file.

    `smoothing_m` is the Gaussian σ the elevation was cleaned with (0: the file's profile as
    given). A course is never re-cleaned in place, since solves keep the profile they were
    solved on: another smoothing makes a new version, a new row from the same stored file
    whose `version_of_id` is the course it was made from (no foreign key, which SQLite cannot
    add to an existing table: deleting a course clears it in its versions).
    """

    __tablename__ = "courses"
    __table_args__ = IDS_NEVER_GIVEN_AGAIN

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    owner_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(200))
    filename: Mapped[str] = mapped_column(String(255))
    blob_sha256: Mapped[str] = mapped_column(ForeignKey("blobs.sha256"), index=True)
    length_m: Mapped[float] = mapped_column(Float)
    climbing_m: Mapped[float] = mapped_column(Float)
    summary: Mapped[dict[str, Any]] = mapped_column(JSON)
    profile: Mapped[dict[str, Any]] = mapped_column(JSON)
    smoothing_m: Mapped[float] = mapped_column(Float, default=50.0, server_default="50")
    version_of_id: Mapped[int | None] = mapped_column(Integer, index=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
