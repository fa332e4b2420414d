"""Pydantic schemas of courses as the API returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict


class CourseRead(BaseModel):
    """A course without its profile arrays (see `CourseProfileRead`)."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    owner_id: int
    name: str
    filename: str
    blob_sha256: str
    length_m: float
    climbing_m: float
    summary: dict[str, Any]
    created_at: datetime


class CourseProfileRead(CourseRead):
    """A course with its cleaned profile: distance_m, elevation_m, heading_deg, lat/lon."""

    profile: dict[str, Any]
