"""Pydantic schemas of courses as the API returns them."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from pacinglab.physics.course import (
    MAX_COURSE_LENGTH_M,
    MAX_COURSE_POINTS,
    MAX_POINT_GAP_M,
    MIN_COURSE_LENGTH_M,
)
from pacinglab.physics.elevation import MIN_SMOOTHING_M
from pacinglab.ranges import RANGES
from pacinglab.request_body import RequestBody

SMOOTHING_BOUNDS = {
    "minimum": RANGES["smoothing_m"][0],
    "maximum": RANGES["smoothing_m"][1],
    "not": {"exclusiveMinimum": 0.0, "exclusiveMaximum": MIN_SMOOTHING_M},
}
"""The smoothings `pacinglab.physics.elevation.check_smoothing` takes, as the OpenAPI document
states them (an upload's form field, a new version's body): 0, or `MIN_SMOOTHING_M` to 500 m."""

COURSE_BOUNDS = (
    f"A course is {MIN_COURSE_LENGTH_M:,.0f} m to {MAX_COURSE_LENGTH_M / 1000:,.0f} km long, "
    f"with at most {MAX_COURSE_POINTS:,} points and {MAX_POINT_GAP_M / 1000:,.0f} km between "
    "points; a file past one of these is refused (422 naming `file`)."
)
"""The bounds of a course (`pacinglab.physics.course.check_course_bounds`), in the words of the
upload's `file` field."""


class CourseRead(BaseModel):
    """A course without its profile arrays (see `CourseDetailRead`)."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    owner_id: int
    name: str
    filename: str
    blob_sha256: str
    length_m: float
    climbing_m: float
    summary: dict[str, Any]
    smoothing_m: float = Field(
        description="Gaussian σ of the elevation smoothing, m (0: the file's profile as given)."
    )
    version_of_id: int | None = Field(
        description="The course this version was made from (another smoothing), if any."
    )
    created_at: datetime


class CourseChanges(RequestBody):
    """A course's new name."""

    name: str = Field(
        min_length=1,
        max_length=200,
        description="1 to 200 characters once control and format characters (such as a "
        "right-to-left override) are left out; a name of spaces or such characters only is "
        "refused (422).",
        examples=["Monaco - Nice, 2024"],
    )


class CourseVersionCreate(RequestBody):
    """A new version of a course: its original file cleaned with another smoothing."""

    smoothing_m: float = Field(
        description="Gaussian σ of the elevation smoothing: 0, or 1–500 m (under 1 m is finer than "
        "the smoothing grid, and refused); 0 takes the file's profile as given, 50 is the "
        "default of an upload.",
        examples=[0.0],
        json_schema_extra=SMOOTHING_BOUNDS,
    )


class CourseDetailRead(CourseRead):
    """A course with its cleaned profile: points along the road and the summary numbers."""

    distance_m: list[float | None] = Field(
        description="Distance of each point from the start, m (null only in a stored profile "
        "that lost a number: make a new version of the course)."
    )
    elevation_m: list[float | None] = Field(
        description="Cleaned elevation at each point, m (null only in a stored profile that "
        "lost a number, such as one cleaned with a smoothing under 1 m before those were "
        "refused: make a new version of the course)."
    )
    latitude_deg: list[float | None] | None = Field(
        description="Latitude of each point, when known."
    )
    longitude_deg: list[float | None] | None = Field(
        description="Longitude of each point, when known."
    )
    raw_climbing_m: float | None = Field(description="Climbing of the file before cleaning, m.")
    max_grade: float | None = Field(
        description="Steepest section between two points of the cleaned profile, as a "
        "fraction (0.05 is 5 %); null where the stored "
        "profile has no grades to measure."
    )
    min_grade: float | None = Field(
        description="Steepest descending section between two points, as a (negative) "
        "fraction; null where the stored "
        "profile has no grades to measure."
    )
    steepest_climb_100m: float | None = Field(
        description="Steepest climb over 100 m of the course, its mean grade as a fraction; "
        "null where the stored profile has no grades to measure."
    )
    steepest_descent_100m: float | None = Field(
        description="Steepest descent over 100 m of the course, its mean grade as a "
        "(negative) fraction; null where the stored profile has no grades to measure."
    )
    points: int | None = Field(description="Number of points of the cleaned profile.")
    repairs: list[str] = Field(description="What the cleaning changed, in words.")
    raw_distance_m: list[float | None] | None = Field(
        description="Distance of each point of the file (after repairs, before cleaning), m."
    )
    raw_elevation_m: list[float | None] | None = Field(
        description="Elevation of each point of the file before cleaning, m."
    )
