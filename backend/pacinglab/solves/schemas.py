"""Pydantic schemas of solves: the options a solve takes, and the solve as the API returns it."""

from __future__ import annotations

import math
from datetime import date, datetime
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from pacinglab.db.job_rows import CancellableJobStatus
from pacinglab.physics.parameters import DEFAULT_LATERAL_ACCEL_MPS2, TRAINER_RESISTANCE_N
from pacinglab.ranges import NODE_OPTIONS, RANGES, check_nodes, range_text
from pacinglab.request_body import RequestBody
from pacinglab.solver.grid import PRESETS
from pacinglab.solver.request import MAX_AVERAGE_SPEED_MPS
from pacinglab.solver.uncertainty import (
    DEFAULT_CDA_SD_PCT,
    DEFAULT_CRR_SD_PCT,
    DEFAULT_MASS_SD_KG,
)
from pacinglab.solves.exports import PLAN_FORMATS
from pacinglab.solves.result_schema import SolutionDocument
from pacinglab.stored import ReadsStoredResult

OPTION_GROUPS: dict[str, str | None] = {
    "main": None,
    "day": "Conditions on the day",
    "corners": "Corners and top speed",
    "bounds": "The plan's bounds",
    "start": "The start, or a re-plan from mid-course",
    "grid": "The grid (overrides of the preset)",
    "band": "The finish time's band (one standard deviation)",
}
"""The groups of the solve options in the new-solve form, in its order, each with its heading
(the main group has none): `group` of each option's description (`pacinglab.solves.options`)."""


def _shown(label: str, unit: str, group: str, help_text: str | None) -> dict[str, Any]:
    """How a person is shown an option: its label (the schema's `title`), its unit, its group
    of the form (`OPTION_GROUPS`) and a one-line help, as the schema's `x-` keys."""
    return {"title": label, "x-unit": unit, "x-group": group, "x-help": help_text}


def _ranged(
    name: str, default: Any, description: str, *, label: str, group: str, help: str | None
) -> Any:
    """A field whose range (from `pacinglab.ranges.RANGES`) is documented in the schema and
    checked by `SolveRequest.validate()`, which names the field, value, range and unit; with
    the label, group and help the new-solve form shows it with (`_shown`)."""
    low, high, unit = RANGES[name]
    return Field(
        default=default,
        description=f"{description} ({range_text(name)})",
        json_schema_extra={"minimum": low, "maximum": high, **_shown(label, unit, group, help)},
    )


def _option(
    default: Any,
    description: str,
    *,
    label: str,
    group: str,
    help: str | None,
    unit: str = "",
    minimum: float | None = None,
    choices: dict[Any, str] | None = None,
) -> Any:
    """A field without a range of its own in `RANGES` (a switch, a choice, a value bounded by
    the athlete or the course), shown as `_shown` says; `choices` are its values, each with
    the words the form gives it, in the form's order."""
    extra: dict[str, Any] = _shown(label, unit, group, help)
    if minimum is not None:
        extra["minimum"] = minimum
    if choices is not None:
        extra["x-choices"] = [{"value": value, "label": text} for value, text in choices.items()]
    return Field(default=default, description=description, json_schema_extra=extra)


PRESET_LABELS = {
    "default": "Default (100 m steps)",
    "paper": "Paper (the paper's grid)",
    "fine": "Fine (slower, closer)",
}
"""The solver's grids (`pacinglab.solver.grid.PRESETS`) as the form names them."""


OPTION_RULES: dict[str, str] = {
    "insights": "with preset paper: its grid rounds each next state to the nearest node, so its "
    "cost-to-go has no slope to read",
    "w0_j": "above the athlete's awc_j",
    "reserve_j": "above the athlete's awc_j",
    "from_distance_m": "off the course or within 1 m of its finish",
    "elapsed_s": "above 0 at the course start (it goes with a from_distance_m), or above "
    f"{MAX_AVERAGE_SPEED_MPS:g} m/s on average over the distance ridden",
    "max_avg_power_w": "with target_time_s as well: give one of them",
    "target_time_s": "with max_avg_power_w as well: give one of them",
}
"""The rules of the solve options beyond each one's own range (`SolveRequest.validate`): when
each option is refused, added to its description (a rule between two options to both)."""

NOT_BOTH_BOUNDS = {
    "required": ["max_avg_power_w", "target_time_s"],
    "properties": {"max_avg_power_w": {"type": "number"}, "target_time_s": {"type": "number"}},
}
"""JSON Schema of options with both a power cap and a target time, which `not` refuses."""


def _options_schema(schema: dict[str, Any]) -> None:
    """The JSON schema of `SolveOptions` with the rules it checks: the presets as an enum,
    the rules of `OPTION_RULES` in the descriptions, and `not` a cap and a target time
    together."""
    properties = schema["properties"]
    properties["preset"]["enum"] = list(PRESETS)
    for name, rule in OPTION_RULES.items():
        properties[name]["description"] += f". Refused (422) {rule}."
    schema["not"] = NOT_BOTH_BOUNDS


class SolveOptions(RequestBody):
    """What to solve besides the athlete and the course: the options of
    `pacinglab.solver.request.SolveRequest`, with the names of `pacinglab solve`'s flags.

    The day (`temperature_c`, wind, trainer), the rider on the day (`max_power_w`,
    `wheel_inertia_kg_m2`), the grid (`preset`: paper, default or fine, the solver's
    `PRESETS`, and its overrides) and the start (`v0_mps`, `w0_j`, `from_distance_m`,
    `elapsed_s`), the plan's constraints (`reserve_j`, `max_avg_power_w` or `target_time_s`),
    whether the solution carries its `insights`, and the road's speed limits
    (`lateral_accel_mps2`, on by default for a course with positions, and `spin_out_mps`).
    Null means not given: the default, except for `lateral_accel_mps2`, where null turns the
    corner limits off. Every value is checked when the solve is asked for: a bad one is
    answered 422, never a failed job; an unknown key too, naming the nearest option. An option
    set away from its default that changes nothing on the course with the other options
    (`lateral_accel_mps2` on a course without positions, wind on a trainer, ...) is named in
    the solution's `notes` (`SolveRequest.ineffective_option_notes`).
    """

    model_config = ConfigDict(json_schema_extra=_options_schema)

    temperature_c: float | None = _ranged(
        "temperature_c",
        None,
        "air temperature, °C: air density from it and the course's altitude",
        label="Air temperature",
        group="day",
        help="The air's density comes from it and the course's altitude. Empty: the standard "
        "air density.",
    )
    wind_speed_mps: float = _ranged(
        "wind_speed_mps",
        0.0,
        "wind speed, m/s",
        label="Wind speed",
        group="day",
        help="The wind on the day, the same all along the course.",
    )
    wind_from_deg: float = _ranged(
        "wind_from_deg",
        0.0,
        "where the wind blows from, ° (0 = N)",
        label="Wind from",
        group="day",
        help="Where it blows from: 0 north, 90 east.",
    )
    max_power_w: float | None = _ranged(
        "max_power_w",
        None,
        "absolute power cap, W",
        label="Power cap",
        group="day",
        help="No plan goes above it. Empty: no cap beyond CP + alpha·w.",
    )
    wheel_inertia_kg_m2: float = _ranged(
        "wheel_inertia_kg_m2",
        0.0,
        "both wheels' moment of inertia, kg·m²",
        label="Wheel inertia",
        group="day",
        help="Both wheels' moment of inertia; about 0.14 for road wheels.",
    )
    trainer: bool = _option(
        False,
        "on a trainer: no drag, no push downhill",
        label="Where",
        group="day",
        help=None,
        choices={False: "On the road", True: "On a trainer (no drag, no push downhill)"},
    )
    trainer_resistance_n: float = _ranged(
        "trainer_resistance_n",
        TRAINER_RESISTANCE_N,
        "the trainer's constant resistance, N",
        label="Trainer resistance",
        group="day",
        help="On a trainer only: its constant resistance.",
    )
    preset: str = _option(
        "default",
        "grid: paper, default or fine",
        label="Preset",
        group="main",
        help=None,
        choices=PRESET_LABELS,
    )
    step_m: float | None = _ranged(
        "step_m",
        None,
        "DP step length, m (overrides the preset)",
        label="Step length",
        group="grid",
        help="Empty: the preset's.",
    )
    v_nodes: int | None = _ranged(
        "v_nodes",
        None,
        "speed nodes (overrides the preset)",
        label="Speed nodes",
        group="grid",
        help="Empty: the preset's.",
    )
    w_nodes: int | None = _ranged(
        "w_nodes",
        None,
        "W' balance nodes (overrides the preset)",
        label="W' balance nodes",
        group="grid",
        help="Empty: the preset's.",
    )
    u_nodes: int | None = _ranged(
        "u_nodes",
        None,
        "power nodes (overrides the preset)",
        label="Power nodes",
        group="grid",
        help="Empty: the preset's.",
    )

    @field_validator(*NODE_OPTIONS, mode="before")
    @classmethod
    def _whole_nodes(cls, value: Any, info: ValidationInfo) -> Any:
        """A fraction of a node is refused in the words of every solve's rules
        (`pacinglab.ranges.check_nodes`), not pydantic's own."""
        if isinstance(value, float) and math.isfinite(value) and value != int(value):
            check_nodes(str(info.field_name), value)
        return value

    v0_mps: float | None = _ranged(
        "v0_mps",
        None,
        "speed at the start, m/s (null: 1 m/s, a rolling start; 0.1 standing)",
        label="Start speed",
        group="start",
        help="Empty: 1 m/s, a rolling start; 0.1 for a standing start.",
    )
    w0_j: float | None = _option(
        None,
        "W' balance at the start, J, 0 up to the athlete's AWC (null: the AWC)",
        label="W' balance at the start",
        group="start",
        help="0 up to the athlete's AWC. Empty: the AWC, a full tank.",
        unit="J",
        minimum=0.0,
    )
    from_distance_m: float | None = _option(
        None,
        "re-plan from this distance of the course, m (null: 0)",
        label="Re-plan from",
        group="start",
        help="Distance from the course start to plan from. Empty: the start.",
        unit="m",
        minimum=0.0,
    )
    elapsed_s: float | None = _ranged(
        "elapsed_s",
        None,
        "time already ridden to from_distance_m, s (null: 0)",
        label="Time already ridden",
        group="start",
        help="The clock at the re-plan point, so that times read from the course start. Empty: 0.",
    )
    reserve_j: float | None = _option(
        None,
        "finish with at least this W' balance, J, 0 up to the athlete's AWC (null: none)",
        label="W' left at the finish",
        group="bounds",
        help="At least this much W' at the line, e.g. for a triathlon's run; 0 up to the "
        "athlete's AWC. Empty: none.",
        unit="J",
        minimum=0.0,
    )
    max_avg_power_w: float | None = _ranged(
        "max_avg_power_w",
        None,
        "the fastest plan whose average power is at most this, W",
        label="Average power cap",
        group="bounds",
        help="The fastest plan whose average power is at most this; not with a target time. "
        "Empty: none.",
    )
    target_time_s: float | None = _ranged(
        "target_time_s",
        None,
        "the plan with the least work that finishes within this, s",
        label="Target time",
        group="bounds",
        help="The plan with the least work that finishes within this; not with an average "
        "power cap. Empty: as fast as possible.",
    )
    insights: bool = _option(
        False,
        "the solution also carries `insights`: the seconds saved per extra kJ of W' at each "
        "step start and per extra watt held over each km, from the DP's cost-to-go",
        label="Where watts matter most",
        group="main",
        help="Also how many seconds 1 W more over each kilometre, and 1 kJ more W', would "
        "save along the course.",
        choices={False: "No", True: "Yes, show it under the elevation"},
    )
    lateral_accel_mps2: float | None = _ranged(
        "lateral_accel_mps2",
        DEFAULT_LATERAL_ACCEL_MPS2,
        "the grip of a corner, m/s²: corner speed limits sqrt(a·R) from the course's positions "
        f"and braking into them (default {DEFAULT_LATERAL_ACCEL_MPS2:g}; null: off)",
        label="Corner grip",
        group="corners",
        help="Corner speed limits sqrt(grip × radius) where the corner limits are on.",
    )
    spin_out_mps: float | None = _ranged(
        "spin_out_mps",
        None,
        "the speed at the top gear and cadence, m/s: pedalling adds no propulsion above it "
        "(null: off)",
        label="Spin-out speed",
        group="corners",
        help="Top gear at top cadence: pedalling adds nothing above it. Empty: none.",
    )
    cda_sd_pct: float = _ranged(
        "cda_sd_pct",
        DEFAULT_CDA_SD_PCT,
        "the uncertainty of the drag area on the day, % of CdA (one standard deviation), for "
        "the solution's finish_band_s",
        label="Drag area uncertainty",
        group="band",
        help="How far the day's CdA may be from the profile's, as a share of it.",
    )
    mass_sd_kg: float = _ranged(
        "mass_sd_kg",
        DEFAULT_MASS_SD_KG,
        "the uncertainty of rider and bike mass on the day, kg (one standard deviation)",
        label="Mass uncertainty",
        group="band",
        help="How far the day's rider and bike mass may be from the profile's.",
    )
    crr_sd_pct: float = _ranged(
        "crr_sd_pct",
        DEFAULT_CRR_SD_PCT,
        "the uncertainty of the rolling resistance, % of Crr (one standard deviation)",
        label="Rolling resistance uncertainty",
        group="band",
        help="How far the day's Crr may be from the profile's, as a share of it.",
    )


class SolveSummary(BaseModel):
    """A solve in a list: its state, without the solution's arrays (`GET /solves/{id}`)."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    athlete_id: int
    course_id: int
    batch_id: str | None
    options: dict[str, Any]
    status: CancellableJobStatus
    progress: float
    total_time_s: float | None = Field(
        default=None, description="The finish time of the solution once done, s."
    )
    reused_from_solve_id: int | None = Field(
        default=None,
        description="The earlier done solve of the same request whose result this one copied "
        "instead of solving again; null for a solve that ran.",
    )
    rerun_of_solve_id: int | None = Field(
        default=None,
        description="The solve this one solves again (`POST /solves/{id}/rerun`) with today's "
        "solver and athlete profile; null for a solve asked for afresh.",
    )
    race_date: date | None = Field(
        default=None, description="The day of the race, when the coach gave it (YYYY-MM-DD)."
    )
    error: str | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class PlanFormat(BaseModel):
    """A format of the plan download: `GET /solves/{id}/plan?format=<format>`."""

    format: str
    media_type: str
    label: str
    needs_positions: bool = Field(
        default=False,
        description="It draws the route, so it needs a course with positions (latitude_deg "
        "and longitude_deg in GET /courses/{id}); 422 for a course without them.",
    )
    devices: str = Field(
        default="", description="The devices and programs that take the file, in words."
    )


class PlanStateRead(BaseModel):
    """What a solve's plan is (`pacinglab.solves.plan_state`): the automatic plan or a coach's
    saved edit, and the entity tag a save or a delete names in `If-Match`."""

    plan: Literal["edited", "default"] = Field(
        description="edited once a coach has saved an edit (PUT /solves/{id}/plan), which the "
        "segment formats then serve; default while the plan is the automatic one."
    )
    plan_etag: str = Field(
        description="The plan's entity tag, quoted: send it in If-Match with PUT or DELETE "
        "/solves/{id}/plan (412 once the plan has changed since)."
    )
    saved_at: str | None = Field(default=None, description="When the edit was saved (UTC).")
    saved_by: str | None = Field(default=None, description="Who saved it (their email).")
    error: str | None = Field(
        default=None,
        description="Why a stored edit no longer reads (the automatic plan is served then); "
        "null otherwise.",
    )


class SolveRead(SolveSummary, ReadsStoredResult):
    """A solve, its state and, once done, its solution, and the formats its plan downloads in.
    A stored solution that no longer reads as the document is answered as null, with `error`
    saying so (`pacinglab.stored`)."""

    result_kind: ClassVar[str] = "solve"

    result: SolutionDocument | None = Field(
        description="Once done, the solution document (`pacinglab.solution` v1): the plan's "
        "power per step and the states it leads to, as the solver wrote it; null until then."
    )
    plan_formats: list[PlanFormat] = Field(
        default_factory=lambda: [PlanFormat(**entry) for entry in PLAN_FORMATS],
        description="The formats of `GET /solves/{id}/plan?format=`, once the solve is done.",
    )
    plan: PlanStateRead = Field(
        description="Whether the plan is the automatic one or a coach's edit, and its "
        "plan_etag for If-Match."
    )


class StrategySeries(BaseModel):
    """One strategy: its numbers, and its power along the course (`power_w[i]` held from
    `distance_m[i]` to `distance_m[i + 1]`; null for a ride recorded without power), and its
    speed and W' balance at each of `distance_m` (null where the ride lacks them)."""

    name: str
    label: str
    total_time_s: float
    average_power_w: float | None
    normalised_power_w: float | None
    w_finish_j: float | None
    warnings: list[str] = Field(
        default_factory=list,
        description="What the numbers cannot be trusted for: a W' balance finishing below zero.",
    )
    distance_m: list[float]
    power_w: list[float] | None
    speed_mps: list[float] | None = Field(default=None, description="Speed at each point, m/s.")
    w_j: list[float] | None = Field(default=None, description="W' balance at each point, J.")


class KmSplitRead(BaseModel):
    """A row of the optimal plan's per-km table: the state at `distance_m`, means since the
    row before (`PacingSolution.km_splits`)."""

    distance_m: float
    time_s: float
    w_j: float
    mean_power_w: float
    mean_speed_mps: float
    modes: list[str]


class StrategiesRead(BaseModel):
    """A done solve's strategies side by side (`pacinglab.solves.strategies`)."""

    solve_id: int
    strategies: list[StrategySeries]
    km_splits: list[KmSplitRead]
    notes: list[str]


class RerunSide(BaseModel):
    """One of the two solves of `GET /solves/{id}/changes`."""

    solve_id: int
    status: CancellableJobStatus
    total_time_s: float | None = Field(description="Its finish time once done, s.")
    solver_version: str | None = Field(description="The solver that solved it, once done.")


class ProfileChange(BaseModel):
    """An athlete profile key whose value differs between the original and the rerun."""

    key: str
    old: Any
    new: Any


class SolveChangesRead(BaseModel):
    """A rerun beside its original (`pacinglab.solves.reruns.changes_of`)."""

    solve_id: int
    rerun_of_solve_id: int
    original: RerunSide
    rerun: RerunSide
    difference_s: float | None = Field(
        description="The rerun's finish time minus the original's, s; null until both are done."
    )
    solver_version_changed: bool | None = Field(
        description="Whether the two were solved by different solver versions; null until "
        "both are done."
    )
    profile_changes: list[ProfileChange] = Field(
        description="The athlete profile keys whose values differ, old → new."
    )


class EditedSegmentBody(RequestBody):
    """One segment of an edited plan: from `start_m` to `end_m` at the target `power_w`, 0 W
    on its `freewheel_m` stretches."""

    start_m: float = Field(description="Where the segment starts, course distance, m.")
    end_m: float = Field(description="Where it ends, course distance, m: the next one's start.")
    power_w: float = Field(
        ge=RANGES["power_w"][0],
        le=RANGES["power_w"][1],
        description=f"The target power ({range_text('power_w')}).",
    )
    freewheel_m: list[tuple[float, float]] = Field(
        default_factory=list,
        max_length=200,
        description="Stretches inside the segment ridden at 0 W, freewheeling into a bend, as "
        "[start_m, end_m] pairs in order (the automatic plan's segments list theirs in "
        "segments-json); a stretch outside its segment is refused (422).",
    )


class PlanEditBody(RequestBody):
    """A whole edited plan: its segments in order, tiling the plan's stretch of the course
    (the first starting where the plan starts, each where the last ended, the last at the
    finish); an edit that does not, or whose ride empties W', is refused (422)."""

    segments: list[EditedSegmentBody] = Field(
        min_length=1,
        max_length=100,
        description="1–100 segments in order, each starting where the last ended, from the "
        "plan's start to the finish; a gap, an overlap or a ride that empties W' is refused "
        "(422) naming the segment or the km.",
    )


class PlanPreviewRead(BaseModel):
    """An edited plan ridden on the solve's problem (`pacinglab.plans.edits.EditedRide`)."""

    total_time_s: float = Field(description="The edited plan's finish time, s.")
    solution_time_s: float = Field(description="The full solution's finish time, s.")
    cost_s: float = Field(description="total_time_s minus solution_time_s, s.")
    cost_percent: float = Field(description="cost_s as a share of solution_time_s, %.")
    min_w_j: float = Field(description="The lowest W' balance of the ride, J.")
    min_w_at_m: float = Field(description="Where it comes, course distance, m.")
    segments: int = Field(description="How many segments the edit has.")


class PlanSavedRead(PlanStateRead):
    """The plan's state once an edit is saved, with the edit's ride (as the preview's)."""

    ride: PlanPreviewRead
