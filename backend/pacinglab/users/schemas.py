"""Pydantic schemas of users and tokens, as the API reads and returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

Role = Literal["coach", "athlete"]


class UserCreate(BaseModel):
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


class ApiTokenCreated(ApiTokenRead):
    """A token just made: `token` is shown this once and cannot be recovered."""

    token: str


class LoginRequest(BaseModel):
    """Email and password of an account."""

    email: str = Field(min_length=3, max_length=320, examples=["coach@example.org"])
    password: str = Field(min_length=1, max_length=1024)


class PasswordChange(BaseModel):
    """The current password, and the new one (at least 10 characters)."""

    model_config = ConfigDict(extra="forbid")

    current_password: str = Field(max_length=1024)
    new_password: str = Field(max_length=1024)


class SignOutEverywhere(BaseModel):
    """The password, to confirm."""

    model_config = ConfigDict(extra="forbid")

    current_password: str = Field(max_length=1024)


class SignedOut(BaseModel):
    """What signing out everywhere ended."""

    revoked_tokens: int


class LoginResponse(BaseModel):
    """The signed-in user, and the CSRF token to send as `X-CSRF-Token` on every write."""

    user: UserRead
    csrf_token: str


class TokenCreate(BaseModel):
    """A name for a new API token, to recognise it in the list later."""

    name: str = Field(min_length=1, max_length=100, examples=["laptop"])
