"""Pydantic schemas of lab tests as the API returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

LabTestKind = Literal["3mt", "interval", "ride"]
JobStatus = Literal["queued", "running", "done", "failed"]


class LabTestRead(BaseModel):
    """A lab test and, once done, its analysis."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    athlete_id: int
    kind: LabTestKind
    filename: str
    blob_sha256: str
    status: JobStatus
    result: dict[str, Any] | None
    warnings: list[str]
    error: str | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    applied_at: datetime | None
