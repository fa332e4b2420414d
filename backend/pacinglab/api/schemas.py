"""Request and answer bodies of the HTTP API that are not a domain's own: the service's index
and health, and the bodies of the solve and what-if routes."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from pacinglab.api.params import RowId
from pacinglab.request_body import RequestBody
from pacinglab.solver.whatif import DEFAULT_CHANGES, WHAT_IF_KEYS
from pacinglab.solves.schemas import SolveOptions, SolveSummary


class Health(BaseModel):
    """The service answers."""

    status: Literal["ok"] = "ok"


class ApiIndex(BaseModel):
    """What runs here, and where its documentation is."""

    name: str
    version: str
    docs: str
    openapi: str


class SolveCreate(RequestBody):
    """A solve of one athlete on one course."""

    athlete_id: RowId
    course_id: RowId
    options: SolveOptions = Field(default_factory=SolveOptions)


class SolvePair(RequestBody):
    """One (athlete, course) pair of a batch, and the options of its solve that differ from
    the batch's."""

    athlete_id: RowId
    course_id: RowId
    options: SolveOptions | None = Field(
        default=None,
        description="Options of this pair's solve only, merged over the batch's `options`: "
        "a key given here wins, a key left out is the batch's.",
    )

    def options_given(self) -> dict[str, Any]:
        """The pair's own options: only the keys it gives."""
        return {} if self.options is None else self.options.model_dump(exclude_unset=True)


class SolveBatchCreate(RequestBody):
    """Solves of several (athlete, course) pairs with the same options, each pair's own
    `options` merged over them."""

    pairs: list[SolvePair] = Field(min_length=1)
    options: SolveOptions = Field(default_factory=SolveOptions)


class SolveBatchRead(BaseModel):
    """The solves queued by one batch request, all with one `batch_id`."""

    batch_id: str
    solves: list[SolveSummary]


MAX_WHATIF_CHANGES = 50
"""The most changes one what-if run may have: each is a solve of its own."""

_KEYS = ", ".join(WHAT_IF_KEYS)
_DEFAULTS = ", ".join(DEFAULT_CHANGES)


class WhatIfChange(RequestBody):
    """One change as an object: `{"parameter": "cda_m2", "change": "-2%"}` is `cda_m2=-2%`."""

    parameter: str = Field(description=f"An athlete-file key or headwind_mps: {_KEYS}.")
    change: str = Field(
        description="A percentage (-2%, +5%) or an absolute step in the key's unit (-1)."
    )

    def spec(self) -> str:
        """The change as `KEY=CHANGE`."""
        return f"{self.parameter}={self.change}"


class WhatIfCreate(RequestBody):
    """A what-if table of one athlete on one course: the base solve, with `options` as for
    `POST /solves`, and one solve per change."""

    athlete_id: RowId
    course_id: RowId
    options: SolveOptions = Field(default_factory=SolveOptions)
    vary: list[str | WhatIfChange] | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_WHATIF_CHANGES,
        description="The changes, each `KEY=CHANGE` as `pacinglab whatif --vary` takes it "
        f"(`cda_m2=-2%`, `mass_kg=-1`, `headwind_mps=+1`) or an object; KEY one of {_KEYS}. "
        f"Null or left out: {_DEFAULTS}.",
    )

    def changes(self) -> list[str] | None:
        """The changes as `KEY=CHANGE` strings; None for the default table."""
        if self.vary is None:
            return None
        return [item if isinstance(item, str) else item.spec() for item in self.vary]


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
    mean_time_lost_per_km_s: float | None = Field(
        default=None, description="Total time lost over the compared km, per km (Fig. 10)."
    )
    power_cv: list[float | None] = Field(
        default_factory=list,
        description="Coefficient of variation of each ride's 100 m mean powers (plan, ride).",
    )
    variability_index: list[float | None] = Field(
        default_factory=list,
        description="Normalised over average power of each ride (1.0 for an even ride).",
    )
    w_left_j: list[float | None] = Field(
        default_factory=list, description="W' balance of each ride at the finish (Eq. 10)."
    )
    mode: str = Field(default="road", description="road, or trainer (the solve's trainer option).")
    grid: dict[str, Any]
    notes: list[str]
    warnings: list[str]
