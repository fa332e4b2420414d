"""Pydantic schemas of athletes as the API reads and returns them.

The athlete-file keys a request body takes are checked by `parse_athlete`, in its words; the
OpenAPI document states the same rules (`profile_key_schema`): each number's range from
`pacinglab.ranges.RANGES` as `minimum` and `maximum`, `cp_w` and `awc_j` required, null only
where a key may be empty, and the rules between keys (`PROFILE_RULES`) in the descriptions.
"""

from __future__ import annotations

import dataclasses
from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from pacinglab.athlete_profile import ATHLETE_NUMBERS, AthleteProfile
from pacinglab.ranges import RANGES, range_text
from pacinglab.request_body import RequestBody

PROFILE_KEYS: dict[str, str] = {
    "cp_w": "Critical power CP",
    "awc_j": "Anaerobic work capacity AWC, the full W' balance",
    "alpha_per_s": "The slope alpha of the max-power model Pmax = alpha·w + CP (Eq. 5)",
    "recovery_a": "a of the recovery model P_adj = a·P + b (Eq. 4)",
    "recovery_b_w": "b of the recovery model P_adj = a·P + b (Eq. 4)",
    "p_get_w": "The power at the gas exchange threshold P_GET of a ramp test",
    "mass_kg": "The rider's mass",
    "bike_mass_kg": "The bike's mass",
    "cda_m2": "The drag area CdA",
    "crr": "The rolling-resistance coefficient",
    "drivetrain_efficiency": "The drivetrain's efficiency, a fraction",
    "air_density_kg_m3": "The air density",
    "cp_se_w": "The standard error of the fitted CP",
    "awc_se_j": "The standard error of the fitted AWC",
    "alpha_se_per_s": "The standard error of the fitted alpha",
    "recovery_a_se": "The standard error of the fitted recovery a",
    "recovery_b_se_w": "The standard error of the fitted recovery b",
}
"""What each number of the athlete file is (`pacinglab.athlete_profile`); its range and unit are in
`pacinglab.ranges.RANGES`."""

PROFILE_RULES: dict[str, str] = {
    "recovery_a": "it comes with recovery_b_w: give both or neither",
    "recovery_b_w": "below cp_w (the athlete must recover at 0 W); it comes with recovery_a: "
    "give both or neither",
    "p_get_w": "below cp_w (the gas exchange threshold lies below critical power)",
}
"""The athlete file's rules between keys (`AthleteProfile._check`), in words."""

_PROFILE_FIELDS = {field.name: field for field in dataclasses.fields(AthleteProfile)}

REQUIRED_PROFILE_KEYS = tuple(
    key for key, field in _PROFILE_FIELDS.items() if field.default is dataclasses.MISSING
)
"""The keys every profile has: cp_w and awc_j."""


def profile_key_schema(key: str, *, change: bool = False) -> dict[str, Any]:
    """The JSON schema of athlete-file number `key` in a request body: a number in its range,
    null where the key may be empty (no default, not required), the rules between keys in the
    description. `change`: in a change of the profile, where null empties a key."""
    low, high, _ = RANGES[key]
    default = _PROFILE_FIELDS[key].default
    nullable = key not in REQUIRED_PROFILE_KEYS and default is None
    words = [f"{PROFILE_KEYS[key]} ({range_text(key)})"]
    if key in PROFILE_RULES:
        words.append(PROFILE_RULES[key])
    if key in REQUIRED_PROFILE_KEYS:
        words.append(f"every profile has it: {'null' if change else 'null or left out'} is refused")
    elif nullable:
        words.append("null: " + ("empties it" if change else "none"))
    else:
        words.append(f"left out: {default:g}; null is refused")
    number = {"type": "number", "minimum": low, "maximum": high}
    return {
        **({"anyOf": [number, {"type": "null"}]} if nullable else number),
        "description": "; ".join(words) + ". A value that breaks a rule is refused (422).",
    }


def _profile_schema() -> dict[str, Any]:
    """The JSON schema of a new athlete's `profile`: the athlete-file keys."""
    return {
        "type": "object",
        "properties": {
            "name": {
                "anyOf": [{"type": "string"}, {"type": "null"}],
                "description": "The athlete file's name; the body's `name` replaces it.",
            },
            **{key: profile_key_schema(key) for key in ATHLETE_NUMBERS},
        },
        "required": list(REQUIRED_PROFILE_KEYS),
        "additionalProperties": False,
        "description": "The athlete-file keys (cp_w and awc_j at least), each number in its "
        "range; an unknown key, a number out of range or a broken rule between keys is refused "
        "(422 naming the key).",
    }


def _profile_property(schema: dict[str, Any]) -> None:
    """The JSON schema of `AthleteCreate`: its `profile` the athlete-file keys."""
    schema["properties"]["profile"] = _profile_schema()


def _changes_properties(schema: dict[str, Any]) -> None:
    """The JSON schema of `AthleteProfileChanges`: each athlete-file number as
    `profile_key_schema` states it. Any number or null is read, and `parse_athlete` refuses
    what the schema says it refuses, in its own words."""
    for key, prop in schema["properties"].items():
        if key in ATHLETE_NUMBERS:
            prop.clear()
            prop.update(profile_key_schema(key, change=True))


NAME_RULE = (
    "1 to 200 characters once control and format characters (such as a right-to-left "
    "override) are left out; a name of nothing else is refused (422)."
)
"""What an athlete's name must be (`pacinglab.athletes.service.athlete_name`)."""


class AthleteCreate(RequestBody):
    """A new athlete: a name and the athlete-file keys (validated by `parse_athlete`). The
    athlete's own account comes by invitation: `POST /athletes/{id}/invitations`."""

    model_config = ConfigDict(json_schema_extra=_profile_property)

    name: str = Field(min_length=1, max_length=200, description=NAME_RULE)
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

    model_config = ConfigDict(json_schema_extra=_changes_properties)

    name: str | None = Field(default=None, description=f"The athlete's new name: {NAME_RULE}")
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
