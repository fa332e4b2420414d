"""ORM models of athletes, the history of their parameters, and the invitations that make
an athlete's own account."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    CheckConstraint,
    Float,
    ForeignKey,
    Integer,
    String,
)
from sqlalchemy.orm import Mapped, mapped_column

from pacinglab.db.base import IDS_NEVER_GIVEN_AGAIN, Base, UtcDateTime, utc_now

PARAMETER_SOURCES = ("manual", "lab_test", "default")
"""Where a profile value came from: typed in (`manual`), a lab test's fit (`lab_test`), or
never given, the profile's default (`default`: the athlete was added without it, or it was
emptied to go back to the default)."""


class Athlete(Base):
    """An athlete, owned by a coach and optionally linked to the athlete's own account.

    `profile` is the validated athlete file
    (`pacinglab.athlete_profile.AthleteProfile.to_dict()`).
    """

    __tablename__ = "athletes"
    __table_args__ = IDS_NEVER_GIVEN_AGAIN

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    coach_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    user_id: Mapped[int | None] = mapped_column(
        ForeignKey("users.id", ondelete="SET NULL"), unique=True
    )
    name: Mapped[str] = mapped_column(String(200))
    profile: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now, onupdate=utc_now)


class ParameterChange(Base):
    """One value one profile key took: by hand, from a lab test (`lab_test_id`), or the
    default, where none was given (`PARAMETER_SOURCES`)."""

    __tablename__ = "athlete_parameter_history"
    __table_args__ = (
        CheckConstraint("source IN ('manual', 'lab_test', 'default')", name="source"),
        IDS_NEVER_GIVEN_AGAIN,
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    athlete_id: Mapped[int] = mapped_column(
        ForeignKey("athletes.id", ondelete="CASCADE"), index=True
    )
    key: Mapped[str] = mapped_column(String(40))
    value: Mapped[float | None] = mapped_column(Float)
    source: Mapped[str] = mapped_column(String(16))
    lab_test_id: Mapped[int | None] = mapped_column(ForeignKey("lab_tests.id", ondelete="SET NULL"))
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)


class AthleteInvitation(Base):
    """A one-time link from a coach that makes the account of one of their athletes. Only the
    SHA-256 of the link's token is kept; the link is shown once, and works until `expires_at`
    or until it is used (`accepted_at`)."""

    __tablename__ = "athlete_invitations"
    __table_args__ = IDS_NEVER_GIVEN_AGAIN

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    athlete_id: Mapped[int] = mapped_column(
        ForeignKey("athletes.id", ondelete="CASCADE"), index=True
    )
    email: Mapped[str] = mapped_column(String(320))
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    expires_at: Mapped[datetime] = mapped_column(UtcDateTime)
    accepted_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
