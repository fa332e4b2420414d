"""Pydantic schemas of athletes as the API reads and returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from pacinglab.request_body import RequestBody


class AthleteCreate(RequestBody):
    """A new athlete: a name and the athlete-file keys (validated by `parse_athlete`). The
    athlete's own account comes by invitation: `POST /athletes/{id}/invitations`."""

    name: str = Field(min_length=1, max_length=200)
    profile: dict[str, Any]

    @model_validator(mode="before")
    @classmethod
    def _no_athlete_email(cls, data: Any) -> Any:
        if isinstance(data, dict) and "athlete_email" in data:
            raise ValueError(
                "athlete_email is not taken here: add the athlete, then invite them with "
                "POST /athletes/{id}/invitations and hand them the link it gives"
            )
        return data


class AthleteProfileChanges(RequestBody):
    """Profile keys to change (athlete.json keys); `null` clears an optional one. Keys left
    out keep their value; an unknown key is refused by name."""

    name: str | None = None
    cp_w: float | None = None
    awc_j: float | None = None
    alpha_per_s: float | None = None
    recovery_a: float | None = None
    recovery_b_w: float | None = None
    p_get_w: float | None = None
    mass_kg: float | None = None
    bike_mass_kg: float | None = None
    cda_m2: float | None = None
    crr: float | None = None
    drivetrain_efficiency: float | None = None
    air_density_kg_m3: float | None = None
    cp_se_w: float | None = None
    awc_se_j: float | None = None
    alpha_se_per_s: float | None = None
    recovery_a_se: float | None = None
    recovery_b_se_w: float | None = None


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
