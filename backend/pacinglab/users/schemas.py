"""Pydantic schemas of users and tokens, as the API reads and returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from pacinglab.request_body import RequestBody

Role = Literal["coach", "athlete"]


class UserCreate(RequestBody):
    """A new account."""

    email: str = Field(min_length=3, max_length=320)
    password: str = Field(min_length=1, max_length=1024)
    role: Role = "coach"


class UserRead(BaseModel):
    """A user as others may see it (never the password hash)."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    email: str
    role: Role
    created_at: datetime


class ApiTokenRead(BaseModel):
    """An API token's metadata (never the token)."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    name: str
    created_at: datetime
    last_used_at: datetime | None
    revoked: bool
    expires_at: datetime | None = Field(
        description="When the token stops working; null: when it is revoked."
    )


class ApiTokenCreated(ApiTokenRead):
    """A token just made: `token` is shown this once and cannot be recovered."""

    token: str


class LoginRequest(RequestBody):
    """Email and password of an account."""

    email: str = Field(min_length=3, max_length=320, examples=["coach@example.org"])
    password: str = Field(min_length=1, max_length=1024)


class PasswordChange(RequestBody):
    """The current password, and the new one (at least 10 characters, not one character
    repeated, not one of the most commonly used passwords)."""

    current_password: str = Field(max_length=1024)
    new_password: str = Field(max_length=1024)


class SignedOut(BaseModel):
    """What signing out everywhere ended: browser sessions, and API tokens revoked."""

    ended_sessions: int
    revoked_tokens: int


class LoginResponse(BaseModel):
    """The signed-in user, and the CSRF token to send as `X-CSRF-Token` on every write."""

    user: UserRead
    csrf_token: str


class TokenCreate(RequestBody):
    """A name for a new API token, to recognise it in the list later, and optionally how many
    days it works (left out: until it is revoked)."""

    name: str = Field(min_length=1, max_length=100, examples=["laptop"])
    expires_in_days: int | None = Field(default=None, ge=1, le=3650, examples=[90])


class InvitationCreate(RequestBody):
    """The email the athlete will sign in with."""

    email: str = Field(min_length=3, max_length=320, examples=["rider@example.org"])


class InvitationCreated(BaseModel):
    """A one-time link for the athlete, shown this once: hand it to them (no mail is sent).
    Opening it, they choose their password; it works once, until `expires_at`."""

    url: str
    expires_at: datetime
    athlete_id: int
    email: str


class InvitationAccept(RequestBody):
    """The token of an invitation link (its last path segment) and the password to set."""

    token: str = Field(min_length=1, max_length=200)
    password: str = Field(max_length=1024)
