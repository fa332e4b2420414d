"""Pydantic schemas of solves: the options a solve takes, and the solve as the API returns it."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from pacinglab.labtests.schemas import JobStatus


class SolveOptions(BaseModel):
    """What to solve besides the athlete and the course.

    `preset` sets the grid (paper, default, fine); `v0_mps` and `w0_j` the speed and W' balance
    at the start (None: the solver's standing start and full tank); `from_distance_m` re-plans
    from a point of the course; wind and trainer are the day's `Conditions`.
    """

    model_config = ConfigDict(extra="forbid")

    preset: Literal["paper", "default", "fine"] = "default"
    v0_mps: float | None = Field(default=None, ge=0.1, le=30.0)
    w0_j: float | None = Field(default=None, ge=0.0, le=100_000.0)
    from_distance_m: float = Field(default=0.0, ge=0.0)
    wind_speed_mps: float = Field(default=0.0, ge=0.0, le=40.0)
    wind_from_deg: float = Field(default=0.0, ge=0.0, le=360.0)
    trainer: bool = False


class SolveSummary(BaseModel):
    """A solve in a list: its state, without the solution's arrays (`GET /solves/{id}`)."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    athlete_id: int
    course_id: int
    batch_id: str | None
    options: dict[str, Any]
    status: JobStatus
    progress: float
    error: str | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class SolveRead(SolveSummary):
    """A solve, its state and, once done, its solution."""

    result: dict[str, Any] | None
