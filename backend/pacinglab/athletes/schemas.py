"""Pydantic schemas of athletes as the API reads and returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict, Field


class AthleteCreate(BaseModel):
    """A new athlete: a name and the athlete-file keys (validated by `parse_athlete`)."""

    name: str = Field(min_length=1, max_length=200)
    profile: dict[str, Any]
    athlete_email: str | None = None


class AthleteRead(BaseModel):
    """An athlete with their profile."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    coach_id: int
    user_id: int | None
    name: str
    profile: dict[str, Any]
    created_at: datetime
    updated_at: datetime


class ParameterChangeRead(BaseModel):
    """One entry of an athlete's parameter history."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    key: str
    value: float | None
    source: str
    lab_test_id: int | None
    created_at: datetime
