"""Pydantic models of the solution document (`pacinglab.solution` v1) as the API returns it.

The document is `PacingSolution.to_dict()` (`pacinglab.solver.result`, whose module docstring
lists every key) with the `wind` object of `SolveRequest.solution_document` where the day has a
wind (`pacinglab.physics.wind`); a solve answered with a copy of an earlier one adds
`provenance.reused_from_solve_id` (`pacinglab.solves.service.reuse`). The models describe the
document for the OpenAPI document and its clients and pass it through unchanged: every key is
declared (a response model drops the keys it does not declare), none is added (a key the
producer leaves out stays out, `_Document`; one it writes as null stays null).

Every stored solve reads, however old: a key the solver has written since the first stored
solves (`compile_s`, `provenance`, `finish_band_s`, an option added later, ...) is optional,
and answered only where the document has it; a key is never taken out of these models, even
once the solver stops writing it. The OpenAPI document names no key beyond these
(`additionalProperties: false`, which the tests and Schemathesis hold the answers to), while a
stored document with one is still answered, the key passed through, never refused.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, SerializerFunctionWrapHandler, model_serializer

Mode = Literal["max", "singular", "cp", "coast", "recover"]
"""The modes of the optimal control (Eq. 34), `pacinglab.solver.result.MODES`."""


class _Document(BaseModel):
    """A part of the solution document, serialised with the keys it was read with: an optional
    key the producer left out is not answered as null. A key it does not declare is passed
    through as read, never dropped nor refused, while the JSON schema names none
    (`additionalProperties: false`; module docstring)."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"additionalProperties": False})

    @model_serializer(mode="wrap")
    def _as_written(self, handler: SerializerFunctionWrapHandler):
        """The keys read (no return annotation: pydantic would make it the JSON schema)."""
        written = handler(self)
        fields = type(self).model_fields
        return {
            key: value
            for key, value in written.items()
            if key not in fields or key in self.model_fields_set or fields[key].is_required()
        }


class SolutionGrid(_Document):
    """The DP grid the plan was solved on (`SolverGrid.to_dict()` and what the solve adds)."""

    step_m: float = Field(description="The DP step length, m.")
    v_nodes: int = Field(description="Speed nodes of the grid.")
    w_nodes: int = Field(description="W' balance nodes of the grid, as solved.")
    u_nodes: int = Field(description="Power nodes of the grid.")
    scheme: Literal["rk4", "paper"] = Field(
        description="The transition scheme: rk4 (RK4 through the course sections, bilinear "
        "cost-to-go) or paper (Euler, nearest node)."
    )
    refine_iterations: int = Field(
        description="Golden-section steps refining the best tabled power (rk4 only)."
    )
    max_substep_m: float = Field(description="The longest RK4 substep inside a step, m.")
    steps: int = Field(description="The number of steps N of the plan.")
    v_band_mps: list[float] = Field(
        description="The lowest and the highest speed of the DP's speed band, m/s."
    )


class SolutionStart(_Document):
    """The state the plan starts in."""

    distance_m: float = Field(description="Where the plan starts, course distance, m.")
    v_mps: float = Field(description="The speed at the start, m/s.")
    w_j: float = Field(description="The W' balance at the start, J.")
    elapsed_s: float | None = Field(
        default=None,
        description="The time already ridden to the start, s (a re-plan's; 0 from the course "
        "start). Absent from a solve that did not come from a solve request.",
    )


class SolvedCourse(_Document):
    """The course that was solved."""

    id: int | None = Field(description="The stored course's id; null for a course from a file.")
    name: str = Field(description="The course's name as the coach gave it.")
    length_m: float = Field(description="The course's length, m.")
    points: int = Field(description="The number of points of the course's profile.")
    sha256: str = Field(
        description="SHA-256 of the profile as the solver sees it: distances, elevations and, "
        "where the course has them, headings and rolling-resistance coefficients."
    )


class SolvedAthlete(_Document):
    """The athlete profile as solved: the keys of the athlete file (`pacinglab.athlete_profile.
    AthleteProfile`), read as written, without the file's checks of its ranges (which are
    for what is solved next, not for what was)."""

    name: str | None = Field(description="The athlete's name (null: none given).")
    cp_w: float = Field(description="Critical power CP, W.")
    awc_j: float = Field(description="Anaerobic work capacity AWC, the full W' balance, J.")
    alpha_per_s: float | None = Field(
        description="The slope of the max-power model Pmax = alpha·w + CP (Eq. 5), 1/s "
        "(null: not calibrated)."
    )
    recovery_a: float | None = Field(
        description="a of the recovery model P_adj = a·P + b (Eq. 4) (null: not calibrated)."
    )
    recovery_b_w: float | None = Field(
        description="b of the recovery model (Eq. 4), W (null: not calibrated)."
    )
    mass_kg: float = Field(description="The rider's mass, kg.")
    bike_mass_kg: float = Field(description="The bike's mass, kg.")
    cda_m2: float = Field(description="The drag area CdA, m².")
    crr: float = Field(description="The rolling-resistance coefficient.")
    drivetrain_efficiency: float = Field(description="The drivetrain's efficiency, a fraction.")
    air_density_kg_m3: float = Field(description="The air density, kg/m³.")
    p_get_w: float | None = Field(
        default=None,
        description="The power at the gas exchange threshold, W (null: not measured; absent "
        "from solves stored before the profile had it).",
    )
    cp_se_w: float | None = Field(
        default=None,
        description="The standard error of the fitted CP, W (null: typed in; absent from "
        "solves stored before the profile had standard errors, as are the four below).",
    )
    awc_se_j: float | None = Field(
        default=None, description="The standard error of the fitted AWC, J."
    )
    alpha_se_per_s: float | None = Field(
        default=None, description="The standard error of the fitted alpha, 1/s."
    )
    recovery_a_se: float | None = Field(
        default=None, description="The standard error of the fitted recovery a."
    )
    recovery_b_se_w: float | None = Field(
        default=None, description="The standard error of the fitted recovery b, W."
    )


class SolvedOptions(_Document):
    """The solve options as validated (`SolveRequest.options()`): every option, with the value
    solved (the default where none was given; null: not given, or off). An option added since
    the first stored solves is absent from the solves stored before it, which solved without
    it."""

    temperature_c: float | None = Field(
        description="Air temperature, °C (null: the athlete file's air density)."
    )
    wind_speed_mps: float = Field(description="Wind speed, m/s.")
    wind_from_deg: float = Field(description="Where the wind blows from, ° (0 = N).")
    max_power_w: float | None = Field(description="Absolute power cap, W (null: none).")
    wheel_inertia_kg_m2: float = Field(description="Both wheels' moment of inertia, kg·m².")
    trainer: bool = Field(description="On a trainer: no drag, no push downhill.")
    trainer_resistance_n: float = Field(description="The trainer's constant resistance, N.")
    preset: str = Field(description="The grid: paper, default or fine.")
    step_m: float | None = Field(description="DP step length, m (null: the preset's).")
    v_nodes: int | None = Field(description="Speed nodes (null: the preset's).")
    w_nodes: int | None = Field(description="W' balance nodes (null: the preset's).")
    u_nodes: int | None = Field(description="Power nodes (null: the preset's).")
    v0_mps: float = Field(description="Speed at the start, m/s.")
    w0_j: float | None = Field(description="W' balance at the start, J (null: the AWC).")
    from_distance_m: float = Field(description="The distance of the course re-planned from, m.")
    elapsed_s: float = Field(description="Time already ridden to from_distance_m, s.")
    reserve_j: float | None = Field(
        default=None, description="Finish with at least this W' balance, J (null: none)."
    )
    max_avg_power_w: float | None = Field(
        default=None,
        description="The fastest plan whose average power is at most this, W (null: none).",
    )
    target_time_s: float | None = Field(
        default=None,
        description="The plan with the least work that finishes within this, s (null: none).",
    )
    insights: bool | None = Field(
        default=None, description="Whether the solution carries its insights."
    )
    lateral_accel_mps2: float | None = Field(
        default=None, description="The grip of a corner, m/s² (null: no corner speed limits)."
    )
    spin_out_mps: float | None = Field(
        default=None, description="The speed at the top gear and cadence, m/s (null: off)."
    )
    cda_sd_pct: float | None = Field(
        default=None,
        description="The uncertainty of the drag area on the day, % of CdA (one standard "
        "deviation), for the finish band.",
    )
    mass_sd_kg: float | None = Field(
        default=None,
        description="The uncertainty of rider and bike mass on the day, kg (one standard "
        "deviation).",
    )
    crr_sd_pct: float | None = Field(
        default=None,
        description="The uncertainty of the rolling resistance, % of Crr (one standard deviation).",
    )


class SolutionProvenance(_Document):
    """What was solved, so that the solve can be run again and compared."""

    solver_version: str = Field(description="The version of the solver that solved it.")
    course: SolvedCourse = Field(description="The course that was solved.")
    athlete: SolvedAthlete = Field(description="The athlete profile as solved.")
    options: SolvedOptions = Field(description="The solve options as validated.")
    reused_from_solve_id: int | None = Field(
        default=None,
        description="The earlier done solve of the same request this result is a copy of; "
        "absent from a solve that ran.",
    )


class SolutionConstraint(_Document):
    """The plan's constraint: the bounds asked for and what the plan achieves."""

    reserve_j: float | None = Field(description="The finish reserve asked for, J (null: none).")
    max_avg_power_w: float | None = Field(
        description="The cap on the average power asked for, W (null: none)."
    )
    target_time_s: float | None = Field(description="The target time asked for, s (null: none).")
    work_weight_s_per_j: float = Field(
        description="The multiplier μ found: the plan minimises t + μ·W, s/J (0 without a cap "
        "on the average power or a target time)."
    )
    method: Literal["fastest", "multiplier", "mixture"] | None = Field(
        default=None,
        description="How the plan was found: fastest (the bound is slack, μ = 0), multiplier (the "
        "plan of μ) or mixture (two plans of the DP mixed, step by step, where the finish of the "
        "plan of μ jumps past the bound; the notes name both, and μ is the segment's |Δt/ΔW|). "
        "Absent from solves stored before the search could mix plans.",
    )
    sweeps: int = Field(description="The DP sweeps taken.")
    coarse_sweeps: int | None = Field(
        default=None,
        description="The sweeps of the search's coarse grid, about 1/15 of a sweep each (absent "
        "from solves stored before the search had one).",
    )
    fastest_time_s: float = Field(description="The time of the fastest plan (μ = 0), s.")
    reserve_left_j: float = Field(description="The W' balance the plan finishes with, J.")
    average_power_w: float = Field(description="The plan's average power, W.")
    work_j: float = Field(description="The plan's work, J.")
    finish_time_s: float = Field(description="The plan's finish time, s.")


class SolutionInsights(_Document):
    """Where watts matter most: the marginal values of W' and of power along the plan
    (`pacinglab.solver.insights`); null where the cost-to-go was infeasible."""

    distance_m: list[float] = Field(description="The N step starts, course distance, m.")
    s_per_kj: list[float | None] = Field(
        description="The seconds saved per extra kJ of W' available at each step start, s/kJ."
    )
    km_start_m: list[float] = Field(
        description="The start of each kilometre, course distance, m (the last one ends at the "
        "finish)."
    )
    s_per_w: list[float | None] = Field(
        description="The seconds saved if the rider could hold 1 W more over each kilometre, s/W."
    )


class BindingStretch(_Document):
    """A stretch where the plan rides at a speed cap."""

    from_m: float = Field(description="Where it starts, course distance, m.")
    to_m: float = Field(description="Where it ends, course distance, m.")
    cap_mps: float = Field(description="The least cap on it, m/s.")


class SolutionSpeedLimits(_Document):
    """The road's speed limits the plan keeps (`pacinglab.physics.descents`)."""

    lateral_accel_mps2: float | None = Field(
        description="The grip of a corner, m/s² (null: no corner limits)."
    )
    braking_mps2: float = Field(description="The braking deceleration into a corner, m/s².")
    spin_out_mps: float | None = Field(
        description="The speed above which pedalling adds no propulsion, m/s (null: off)."
    )
    curvature_window_m: float = Field(
        description="The length of road the turn radius is read over, m."
    )
    time_s: float = Field(description="The finish time with the limits, s.")
    time_without_s: float | None = Field(
        description="The finish time of the same request without the limits, s (null when not "
        "solved)."
    )
    cap_mps: list[float | None] = Field(
        description="The least cap on each of the N steps, m/s (null: none)."
    )
    binding: list[BindingStretch] = Field(description="Where the plan rides at a cap.")
    spin_out_m: float = Field(
        description="The distance ridden at or above spin-out less its taper, m."
    )


class StrongestHeadwind(_Document):
    """The step with the strongest headwind."""

    from_m: float = Field(description="Where it starts, course distance, m.")
    to_m: float = Field(description="Where it ends, course distance, m.")
    headwind_mps: float = Field(description="Its headwind, m/s (positive: against the rider).")
    grade: float = Field(description="Its grade, a fraction.")
    feels_like_grade: float = Field(description="Its feels-like grade, a fraction.")


class WindSummary(_Document):
    """The strongest headwind and the climbing of the course and of its feels-like profile."""

    strongest_headwind: StrongestHeadwind = Field(description="The strongest headwind's step.")
    climbing_m: float = Field(description="The sum of the rises of the course, m.")
    feels_like_climbing_m: float = Field(
        description="The sum of the rises of the feels-like profile, m."
    )
    wind_ignored: bool = Field(
        description="True when the course has no headings, so the day's wind was left out."
    )


class SolutionWind(_Document):
    """The wind as the rider feels it along the plan's steps (`pacinglab.physics.wind`)."""

    distance_m: list[float] = Field(description="The N + 1 step edges, course distance, m.")
    speed_mps: list[float] = Field(description="Each step's mean speed Δd/Δt, m/s (N).")
    headwind_mps: list[float] = Field(
        description="The wind against the rider on each step, m/s (N; positive: a headwind)."
    )
    grade: list[float] = Field(description="The road's grade on each step, a fraction (N).")
    feels_like_grade: list[float] = Field(
        description="The grade that costs the same power in still air at the step's speed, a "
        "fraction (N)."
    )
    feels_like_elevation_m: list[float] = Field(
        description="The integral of the feels-like grade at the N + 1 edges, started at the "
        "course's elevation, m."
    )
    summary: WindSummary = Field(description="The strongest headwind and the climbing.")


class BandTerm(_Document):
    """One parameter's share of the finish band."""

    parameter: str = Field(
        description="The parameter: cp_w, awc_j, alpha_per_s, recovery_a, recovery_b_w, cda_m2, "
        "total_mass_kg (rider and bike) or crr."
    )
    value: float | None = Field(description="Its value as solved, in its unit.")
    sd: float = Field(description="Its standard deviation σ, in its unit (0: taken as known).")
    unit: str = Field(description="Its unit (empty: a plain number).")
    s_per_unit: float | None = Field(
        description="The sensitivity ∂T/∂θ of the finish to it, s per unit (null: none read, "
        "the path infeasible on both sides)."
    )
    seconds: float = Field(description="The seconds |∂T/∂θ|·σ it adds, in quadrature, s.")


class FinishUncertainty(_Document):
    """What the finish band is made of (`pacinglab.solver.uncertainty`): σ_T² = Σ (∂T/∂θ·σ_θ)²
    over the calibration's standard errors and the rider's stated uncertainties."""

    sigma_s: float = Field(description="One standard deviation σ_T of the finish, s.")
    terms: list[BandTerm] = Field(description="Each parameter's share, in the band's order.")


class SolutionDocument(_Document):
    """The optimal pacing plan (`pacinglab.solution` v1): power per step and the states it leads
    to at the N + 1 step edges, the grid and start it was solved on, and what was solved."""

    format: Literal["pacinglab.solution"] = Field(description="The document's format.")
    version: Literal[1] = Field(description="The format's version.")
    distance_m: list[float] = Field(
        description="The N + 1 step edges, course distance, m (a re-plan from 12.3 km starts "
        "at 12300)."
    )
    power_w: list[float] = Field(description="The N pedal powers, constant on each step, W.")
    speed_mps: list[float] = Field(description="The N + 1 speeds at the edges, m/s.")
    w_j: list[float] = Field(description="The N + 1 W' balances at the edges, J.")
    time_s: list[float] = Field(
        description="The N + 1 elapsed times at the edges, from the plan's start, s."
    )
    mode: list[Mode] = Field(
        description="The N modes of the optimal control (Eq. 34): max (the power limit is "
        "active), singular (constant speed), cp (riding at CP), coast (zero power) or recover "
        "(below CP, refilling W')."
    )
    total_time_s: float = Field(description="The finish time replayed by the simulator, s.")
    dp_time_s: float = Field(description="The DP's own estimate of the finish time, s.")
    preset: Literal["paper", "default", "fine"] = Field(description="The grid preset.")
    grid: SolutionGrid = Field(description="The DP grid the plan was solved on.")
    start: SolutionStart = Field(description="The state the plan starts in.")
    solve_time_s: float = Field(description="The wall time of the solve, s.")
    compile_s: float | None = Field(
        default=None,
        description="The time spent before the solve compiling or loading the solver's "
        "kernels, s (0 once the process has them; absent from solves stored before it was "
        "told apart from solve_time_s).",
    )
    notes: list[str] = Field(description="What the solve noted, in words.")
    provenance: SolutionProvenance | None = Field(
        default=None,
        description="What was solved; absent from a solve that did not come from a solve request "
        "and from solves stored before it was recorded.",
    )
    constraint: SolutionConstraint | None = Field(
        default=None,
        description="Present only when the solve had a constraint: a finish reserve, a cap on "
        "the average power or a target time.",
    )
    insights: SolutionInsights | None = Field(
        default=None, description="Present only when asked for (the `insights` option)."
    )
    speed_limits: SolutionSpeedLimits | None = Field(
        default=None,
        description="Present only when the solve had speed limits: corner caps (a course with "
        "positions) or a spin-out speed.",
    )
    finish_band_s: list[float] | None = Field(
        default=None,
        min_length=2,
        max_length=2,
        description="The finish ± 1σ, [low, high], s; absent where the solve has no band (the "
        "paper's grid, a plan held to an average power or a target time, and solves stored "
        "before the band).",
    )
    finish_uncertainty: FinishUncertainty | None = Field(
        default=None, description="What the finish band is made of; present with the band."
    )
    wind: SolutionWind | None = Field(
        default=None, description="Present only where the day has a wind."
    )
