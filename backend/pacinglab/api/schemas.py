"""Request and answer bodies of the HTTP API that are not a domain's own: the service's index
and health, and the bodies of the solve and what-if routes."""

from __future__ import annotations

from datetime import date
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from pacinglab.api.params import RowId
from pacinglab.request_body import RequestBody
from pacinglab.solver.sensitivity import DEFAULT_CHANGES, WHAT_IF_KEYS
from pacinglab.solves.schemas import SolveOptions, SolveSummary
from pacinglab.solves.service import MAX_BATCH_SOLVES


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
    race_date: date | None = Field(
        default=None,
        description="The day of the race, YYYY-MM-DD, which heads the race card "
        "(plan format html); null: the card shows the day it is printed",
    )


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

    pairs: list[SolvePair] = Field(
        min_length=1,
        description=f"1 to {MAX_BATCH_SOLVES} pairs; more are refused (422).",
        json_schema_extra={"maxItems": MAX_BATCH_SOLVES},
    )
    options: SolveOptions = Field(default_factory=SolveOptions)
    race_date: date | None = Field(
        default=None,
        description="The day of the race of every solve of the batch, YYYY-MM-DD, which heads "
        "their race cards; null: each card shows the day it is printed",
    )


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
        f"Null or left out: {_DEFAULTS}. A change the table cannot take (another KEY, a CHANGE "
        "that is not a percentage or a step or is 0, a key the athlete has not set, a value "
        "moved out of the key's range) is refused (422 at its index).",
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


class SegmentRead(BaseModel):
    """One segment of a segmented plan (`pacinglab.plans.segments.Segment`)."""

    start_m: float = Field(description="Where the segment starts, course distance, m.")
    end_m: float = Field(description="Where it ends, course distance, m.")
    power_w: float = Field(description="The target power, W.")
    power_low_w: float = Field(description="The low end of the range around the target, W.")
    power_high_w: float = Field(description="The high end of the range around the target, W.")
    speed_mps: float = Field(description="The expected mean speed, m/s.")
    end_time_s: float = Field(description="The time at its end, from the plan's start, s.")
    cue: str = Field(description="What to tell the rider.")


class PlanCostRead(BaseModel):
    """The segmented plan ridden in the simulator against the full solution
    (`pacinglab.plans.segments.PlanCost`)."""

    total_time_s: float = Field(description="The segmented plan's finish time, s.")
    solution_time_s: float = Field(description="The full solution's finish time, s.")
    cost_s: float = Field(description="total_time_s minus solution_time_s, s.")
    cost_percent: float = Field(description="cost_s as a share of solution_time_s, %.")
    min_w_j: float = Field(description="The lowest W' balance of the ride, J.")
    over_limit: list[dict[str, float]] = Field(
        description="The stretches where the targets still ask more than the power limit."
    )
    limit_cuts: list[dict[str, float]] = Field(
        default_factory=list,
        description="Every step of the ride (the power limit held) where the limit cut the "
        "plan: start_m, end_m, planned_w, ridden_w and cut_w; empty for a plan within it.",
    )


class CostCurvePointRead(BaseModel):
    """One point of a plan's cost curve: the plan of that many segments against the full
    solution."""

    segments: int = Field(description="The number of segments of the plan.")
    seconds_lost: float = Field(description="Its finish minus the full solution's, s.")


class SegmentPlanRead(BaseModel):
    """The plan of a done solve merged into segments, as `format=segments-json` gives it
    (`SegmentPlan.to_dict()` and the FTP statement)."""

    name: str = Field(description="The course's name.")
    critical_power_w: float = Field(description="The athlete's CP, W (FTP in ZWO and MRC).")
    total_time_s: float = Field(description="The predicted time of the whole plan, s.")
    segments: list[SegmentRead]
    cost: PlanCostRead | None = Field(description="The plan ridden on the solve's problem.")
    notes: list[str] = Field(description="What the plan could not keep, in words.")
    solution_time_s: float | None = Field(description="The full solution's finish time, s.")
    start_m: float = Field(description="Where the plan starts, course distance, m.")
    end_m: float = Field(description="Where it ends, course distance, m.")
    elapsed_s: float = Field(description="The time already ridden to the plan's start, s.")
    finish: str = Field(description="The predicted finish against the full solution's, in words.")
    ftp: str = Field(description="Which FTP the trainer formats' fractions refer to.")
    cost_curve: list[CostCurvePointRead] = Field(
        default_factory=list,
        description="Seconds lost against the full solution by the plans of 5, 8, 10, 12, 15, "
        "20 and 25 segments (those the course allows), of the most a default plan has, and of "
        "this plan, by segments.",
    )
    freewheel_m: list[list[float]] = Field(
        default_factory=list,
        description="Where the segments' cues say to freewheel (0 W), [start, end] course "
        "distances, m.",
    )


class SegmentSplitRead(BaseModel):
    """One segment of the solve's plan against the ride (`pacinglab.analysis.plan_splits`)."""

    number: int = Field(description="The segment's number in the plan, from 1.")
    start_m: float = Field(description="Where the segment starts, course distance, m.")
    end_m: float = Field(description="Where it ends, course distance, m.")
    kind: str = Field(description="start, climb, descent, push, steady, recover or coast.")
    cue: str = Field(description="What the plan told the rider.")
    target_w: float = Field(description="The plan's target power, W.")
    ridden_power_w: float | None = Field(
        description="The ride's mean power over the segment (work over time), W; null for a "
        "ride without power."
    )
    planned_time_s: float = Field(description="The plan's time for the segment, s.")
    ridden_time_s: float = Field(description="The ride's time for the segment, s.")
    time_lost_s: float = Field(
        description="ridden_time_s minus planned_time_s, s: positive where the ride was slower."
    )


class ComparisonRead(BaseModel):
    """Two rides of one course (`RideComparison.to_dict()`): the total time difference, time
    lost per kilometre with its reasons, and both rides on a 100 m grid."""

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


class RideComparisonRead(ComparisonRead):
    """A recorded ride against the optimal plan, and against each segment of the plan."""

    segments: list[SegmentSplitRead] = Field(
        default_factory=list,
        description="The ride against each segment of the solve's plan (the coach's saved "
        "edit where one is saved, else its default segments; `segments` of them when a count "
        "is given): target and ridden power, planned and ridden time, time lost.",
    )
    plan: Literal["edited", "default"] = Field(
        default="default",
        description="Which plan `segments` is of: the coach's saved edit or the automatic plan.",
    )


class ComparedSolveRead(BaseModel):
    """One of two solves compared."""

    id: int
    athlete_id: int
    athlete_name: str
    total_time_s: float = Field(description="The solve's finish, s.")
    trainer: bool = Field(description="Whether it was solved for a trainer.")


class SolveComparisonRead(ComparisonRead):
    """Another solve's plan on the same course against this solve's (the reference, first in
    `labels` and `solves`)."""

    solves: list[ComparedSolveRead] = Field(description="This solve, then the other.")
