"""Request and answer bodies of the HTTP API that the domain schemas do not already give."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from pacinglab.courses.schemas import CourseRead
from pacinglab.labtests.schemas import LabTestRead
from pacinglab.solves.schemas import SolveOptions, SolveSummary
from pacinglab.users.schemas import UserRead


class Health(BaseModel):
    """The service answers."""

    status: Literal["ok"] = "ok"


class ApiIndex(BaseModel):
    """What runs here, and where its documentation is."""

    name: str
    version: str
    docs: str
    openapi: str


class LoginRequest(BaseModel):
    """Email and password of an account."""

    email: str = Field(min_length=3, max_length=320, examples=["coach@example.org"])
    password: str = Field(min_length=1, max_length=1024)


class LoginResponse(BaseModel):
    """The signed-in user, and the CSRF token to send as `X-CSRF-Token` on every write."""

    user: UserRead
    csrf_token: str


class TokenCreate(BaseModel):
    """A name for a new API token, to recognise it in the list later."""

    name: str = Field(min_length=1, max_length=100, examples=["laptop"])


class AthleteProfileChanges(BaseModel):
    """Profile keys to change (athlete.json keys); `null` clears an optional one. Keys left
    out keep their value; an unknown key is refused by name."""

    model_config = ConfigDict(extra="allow")

    name: str | None = None
    cp_w: float | None = None
    awc_j: float | None = None
    alpha_per_s: float | None = None
    recovery_a: float | None = None
    recovery_b_w: float | None = None
    mass_kg: float | None = None
    bike_mass_kg: float | None = None
    cda_m2: float | None = None
    crr: float | None = None
    drivetrain_efficiency: float | None = None
    air_density_kg_m3: float | None = None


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


class CourseDetailRead(CourseRead):
    """A course with its cleaned profile: points along the road and the summary numbers."""

    distance_m: list[float] = Field(description="Distance of each point from the start, m.")
    elevation_m: list[float] = Field(description="Cleaned elevation at each point, m.")
    latitude_deg: list[float] | None = Field(description="Latitude of each point, when known.")
    longitude_deg: list[float] | None = Field(description="Longitude of each point, when known.")
    raw_climbing_m: float | None = Field(description="Climbing of the file before cleaning, m.")
    max_grade: float = Field(description="Steepest climb, as a fraction (0.05 is 5 %).")
    min_grade: float = Field(description="Steepest descent, as a (negative) fraction.")
    points: int = Field(description="Number of points of the cleaned profile.")
    repairs: list[str] = Field(description="What the cleaning changed, in words.")


class SolveCreate(BaseModel):
    """A solve of one athlete on one course."""

    athlete_id: int
    course_id: int
    options: SolveOptions = Field(default_factory=SolveOptions)


class SolvePair(BaseModel):
    """One (athlete, course) pair of a batch."""

    athlete_id: int
    course_id: int


class SolveBatchCreate(BaseModel):
    """Solves of several (athlete, course) pairs with the same options."""

    pairs: list[SolvePair] = Field(min_length=1)
    options: SolveOptions = Field(default_factory=SolveOptions)


class SolveBatchRead(BaseModel):
    """The solves queued by one batch request, all with one `batch_id`."""

    batch_id: str
    solves: list[SolveSummary]


class PlanStep(BaseModel):
    """One step of a plan: where it starts, its power, and the state at its start."""

    distance_m: float = Field(description="Distance from the course start where the step begins.")
    power_w: float = Field(description="Pedal power held over the step.")
    speed_mps: float | None = Field(description="Speed at the step's start.")
    time_s: float | None = Field(description="Elapsed time at the step's start.")
    w_j: float | None = Field(description="W' balance at the step's start.")
    mode: str = Field(description="Mode of the optimal control: max|singular|cp|coast|recover.")


class PlanRead(BaseModel):
    """The plan of a done solve, one entry per step."""

    solve_id: int
    total_time_s: float
    steps: list[PlanStep]


class RideComparisonRead(BaseModel):
    """A recorded ride against the optimal plan (`RideComparison.to_dict()`): the total time
    difference, time lost per kilometre with its reasons, and both rides on a 100 m grid."""

    model_config = ConfigDict(extra="allow")

    labels: list[str]
    start_m: float
    end_m: float
    reference_time_s: float
    other_time_s: float
    time_difference_s: float
    time_lost_per_km_s: list[float]
    most_lost_km: int
    kms: list[dict[str, Any]]
    power_sd_w: list[float | None]
    grid: dict[str, Any]
    notes: list[str]
    warnings: list[str]
