"""Pydantic schemas of lab tests as the API returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from pacinglab.db.job_rows import JobStatus
from pacinglab.request_body import RequestBody

LabTestKind = Literal["3mt", "interval", "ride"]


class LabTestChanges(RequestBody):
    """What to change of a lab test: the kind it is filed as, analysed again as that kind."""

    kind: LabTestKind = Field(
        description="3mt, interval or ride: a ride uploaded as a 3MT by mistake is filed as a "
        "ride and analysed again."
    )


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


class LabTestDetail(LabTestRead):
    """A lab test with, once done, the values it would write to the profile and how well they
    fit (the whole analysis stays in `result`)."""

    fit: dict[str, float] | None = Field(
        default=None,
        description="The profile values applying the test writes: a 3MT's cp_w, awc_j, "
        "alpha_per_s; interval tests' recovery_a, recovery_b_w. None for a ride, or before done.",
    )
    quality: dict[str, float | None] | None = Field(
        default=None,
        description="How well the fit explains the recording: r_squared, and for a 3MT the "
        "RMS residual (W) and standard errors of cp_w, awc_j, alpha_per_s.",
    )
