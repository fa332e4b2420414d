"""ORM models of users, API tokens and browser sessions."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import Boolean, CheckConstraint, ForeignKey, Integer, String
from sqlalchemy.orm import Mapped, mapped_column, relationship

from pacinglab.db.base import IDS_NEVER_GIVEN_AGAIN, Base, UtcDateTime, utc_now

ROLES = ("coach", "athlete")


class User(Base):
    """A person who signs in. `email` is stored in lower case, so it is unique ignoring case."""

    __tablename__ = "users"
    __table_args__ = (
        CheckConstraint("role IN ('coach', 'athlete')", name="role"),
        IDS_NEVER_GIVEN_AGAIN,
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    email: Mapped[str] = mapped_column(String(320), unique=True)
    password_hash: Mapped[str] = mapped_column(String(255))
    role: Mapped[str] = mapped_column(String(16))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    jobs_served_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    """When a job this user asked for last started: the Celery workers' round-robin serves
    the user served least recently first (`pacinglab.jobs.fair`)."""

    tokens: Mapped[list[ApiToken]] = relationship(
        back_populates="user", cascade="all, delete-orphan", passive_deletes=True
    )


class ApiToken(Base):
    """An API token. Only the SHA-256 of the token is kept; the token is shown once."""

    __tablename__ = "api_tokens"
    __table_args__ = IDS_NEVER_GIVEN_AGAIN

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(100))
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    last_used_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    revoked: Mapped[bool] = mapped_column(Boolean, default=False)
    expires_at: Mapped[datetime | None] = mapped_column(UtcDateTime)

    user: Mapped[User] = relationship(back_populates="tokens")


class BrowserSession(Base):
    """A signed-in browser. The cookie holds a random session id; only a keyed SHA-256 of it
    is kept (`pacinglab.api.sessions.session_id_hash`), with the session's CSRF token. Deleting
    the row ends the session: sign-out, a password change, signing out everywhere."""

    __tablename__ = "browser_sessions"
    __table_args__ = IDS_NEVER_GIVEN_AGAIN

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    id_hash: Mapped[str] = mapped_column(String(64), unique=True)
    csrf_token: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    expires_at: Mapped[datetime] = mapped_column(UtcDateTime, index=True)
