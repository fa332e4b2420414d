"""The minimum-time pacing problem (Eq. 11-12) solved by dynamic programming (Eq. 36-40).

`solve` sweeps backward over N distance steps (Bellman, Eq. 39-40, kernels in
`pacinglab.solver.dp`), then forward from the exact start state, choosing at each step the
power that minimises Δt + J_{k+1} with the interpolated cost-to-go, and finally replays the
chosen plan with the accurate simulator (`pacinglab.physics.simulate.simulate`), whose finish
time is the one reported (`total_time_s`; the DP's own estimate is `dp_time_s`).

The steps, each in its module: the grid (`pacinglab.solver.grid`), the problem prepared on it
(`pacinglab.solver.prepare`), the sweeps (`pacinglab.solver.sweeps`), the multiplier search of a
constrained plan (`pacinglab.solver.constraints`) and the mode of each step
(`pacinglab.solver.modes`); this module solves in that order and writes the solution, with its
finish band (`pacinglab.solver.uncertainty`), its speed limits and its insights.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.descents import CURVATURE_HALF_WINDOW_M, SPIN_OUT_TAPER_MPS, SpeedLimits
from pacinglab.physics.dynamics import (
    STILL_AIR,
    rider_numbers,
)
from pacinglab.physics.parameters import Conditions, Physiology, Rider
from pacinglab.physics.simulate import STALL_SPEED_MPS, constant_power_plan, simulate
from pacinglab.solver.compile_once import compiled_once
from pacinglab.solver.constraints import (
    _capped_average_power,
    _FasterThanFastest,
    _fastest_for_bound,
    _least_work_within,
)
from pacinglab.solver.dp import (
    CoursePieces,
    Numerics,
)
from pacinglab.solver.grid import (
    PRESETS,
    SolverGrid,
    grid_from_options,
)
from pacinglab.solver.modes import (
    classify_modes,
)
from pacinglab.solver.prepare import (
    LIMIT_NOTE_W,
    PreparedCourse,
    _pieces,
    _Problem,
    _problem,
    _step_caps,
    prepare,
)
from pacinglab.solver.problem import PacingProblem, RiderState
from pacinglab.solver.result import PacingSolution
from pacinglab.solver.sweeps import (
    NEAR_SPEED_NODES,
    WarmStart,
    _at_edges,
    _capped_warm_start,
    _Plan,
    _plan,
    _refuse_unfinished,
    keeps_speed_limits,
)
from pacinglab.solver.uncertainty import (
    PHYSIOLOGY_PARAMETERS,
    RIDER_PARAMETERS,
    PathCosts,
    Uncertainties,
    band_of,
    sensitivities,
)

__all__ = [
    "PRESETS",
    "PreparedCourse",
    "SolverGrid",
    "WarmStart",
    "classify_modes",
    "keeps_speed_limits",
    "prepare",
    "solve",
    "solve_problem",
    "solve_with_warm_start",
]


PROGRESS_PREPARED = 0.05


PROGRESS_SWEPT = 0.9
"""Progress reported to `solve(progress=...)`: after the course preparation, and after the DP
sweeps (each widening of the speed band takes its share); 1.0 once the plan is replayed."""


def solve(
    course: Course,
    rider: Rider,
    physiology: Physiology,
    *,
    conditions: Conditions = STILL_AIR,
    preset: str = "default",
    step_m: float | None = None,
    v_nodes: int | None = None,
    w_nodes: int | None = None,
    u_nodes: int | None = None,
    v0_mps: float = 1.0,
    w0_j: float | None = None,
    from_distance_m: float = 0.0,
    reserve_j: float | None = None,
    max_avg_power_w: float | None = None,
    target_time_s: float | None = None,
    progress: Callable[[float], None] | None = None,
    insights: bool = False,
    speed_limits: SpeedLimits | None = None,
    time_without_limits: bool = False,
    uncertainties: Uncertainties | None = None,
) -> PacingSolution:
    """The minimum-time pacing plan over `course` (Eq. 11-12) by dynamic programming.

    Backward sweep J_N = 0, J_k(v, w) = min_u [Δt_k + J_{k+1}(v_{k+1}, w_{k+1})] (Eq. 38-40)
    on the grid of `preset` (`PRESETS`; `step_m`, `v_nodes`, `w_nodes`, `u_nodes` override it),
    forward sweep from (from_distance_m, v, w) with v = `v0_mps` and
    w = `w0_j` (AWC when None), then an accurate replay of the plan with `simulate`.
    A re-plan from a mid-course state solves the rest of the course only; its distances count
    from the course start. Raises InputError for impossible options and for a course the
    athlete cannot finish (naming where). The first solve of a process first compiles the
    kernels (`ensure_kernels_compiled`): `compile_s`, not counted in `solve_time_s`.

    Constraints of the same DP (`constraint` of the solution records them and what the plan
    achieves; module docstring):

    * `reserve_j` R: finish with w_N ≥ R (the terminal cost is infinite below R);
    * `max_avg_power_w` P: the fastest plan whose average power W/t_f is at most P;
    * `target_time_s` T: the plan with the least work (the lowest average power) that finishes
      within T; InputError when T is faster than the unconstrained optimum, saying it.

    The last two minimise t_f + μ·W with the multiplier μ found by a bracketing search; they
    cannot be combined with each other.

    `insights`: the solution also carries the marginal values of W' and of power along the
    plan, read from the cost-to-go (`pacinglab.solver.insights`).
    `speed_limits` (`pacinglab.physics.descents.speed_limits`): a speed cap per position
    (corners and braking into them) that the DP's transitions and the replay keep by braking,
    and a spin-out speed above which the power adds no propulsion; the solution's
    `speed_limits` records the caps along the steps and where they bind.
    `uncertainties` (`pacinglab.solver.uncertainty`): the solution also carries its
    `finish_band_s`, the finish ± 1σ propagated from these standard deviations at first order
    with the sensitivities read from this solve's cost-to-go (none on the paper's grid, nor for
    a plan held to an average power or a target time, whose finish is held by the bound).
    `time_without_limits` (with `speed_limits`): also the finish without them
    (`speed_limits.time_without_s`). The problem is solved without the limits first; when that
    plan keeps every cap (`keeps_speed_limits`) it is the plan with them too (the limited
    problem's plans are among the unlimited one's, and this one is the best of those), so one
    solve gives both; otherwise the limited problem is solved as well and `solve_time_s`
    counts both solves.
    """
    return solve_with_warm_start(
        course, rider, physiology, conditions=conditions, preset=preset, step_m=step_m,
        v_nodes=v_nodes, w_nodes=w_nodes, u_nodes=u_nodes, v0_mps=v0_mps, w0_j=w0_j,
        from_distance_m=from_distance_m, reserve_j=reserve_j,
        max_avg_power_w=max_avg_power_w,
        target_time_s=target_time_s, progress=progress, insights=insights,
        speed_limits=speed_limits, time_without_limits=time_without_limits,
        uncertainties=uncertainties,
    )[0]  # fmt: skip


def solve_with_warm_start(
    course: Course,
    rider: Rider,
    physiology: Physiology,
    *,
    conditions: Conditions = STILL_AIR,
    v0_mps: float = 1.0,
    w0_j: float | None = None,
    from_distance_m: float = 0.0,
    speed_limits: SpeedLimits | None = None,
    **settings: Any,
) -> tuple[PacingSolution, WarmStart]:
    """`solve`, started from `warm_start` (a nearby problem's path and grid, see `WarmStart`)
    when given, and the `WarmStart` of this solution for the next one: the pieces made into
    their `PacingProblem` and solved (`solve_problem`, whose keywords `settings` are)."""
    start = RiderState(
        distance_m=from_distance_m,
        speed_mps=v0_mps,
        w_j=physiology.awc_j if w0_j is None else w0_j,
    )
    problem = PacingProblem(course, rider, physiology, conditions, speed_limits, start)
    return solve_problem(problem, **settings)


def solve_problem(
    problem: PacingProblem,
    *,
    preset: str = "default",
    step_m: float | None = None,
    v_nodes: int | None = None,
    w_nodes: int | None = None,
    u_nodes: int | None = None,
    reserve_j: float | None = None,
    max_avg_power_w: float | None = None,
    target_time_s: float | None = None,
    progress: Callable[[float], None] | None = None,
    warm_start: WarmStart | None = None,
    insights: bool = False,
    time_without_limits: bool = False,
    uncertainties: Uncertainties | None = None,
) -> tuple[PacingSolution, WarmStart]:
    """The minimum-time plan of `problem` (`pacinglab.solver.problem.PacingProblem`: the
    course, the rider, the athlete, the day, the road's speed limits and the start, checked
    and prepared once) on the grid of `preset` with its overrides, under the constraints given
    (`solve` says what each keyword does), started from `warm_start` when given; and the
    `WarmStart` of this solution for the next one."""
    compile_s = ensure_kernels_compiled()
    started = time.perf_counter()
    report = progress or (lambda _fraction: None)
    grid = grid_from_options(preset, step_m, v_nodes, w_nodes, u_nodes)
    solving = _problem(problem, grid, reserve_j)
    if insights and grid.scheme == "paper":
        raise InputError(
            "insights need the default or fine preset: the paper's grid rounds each next state "
            "to the nearest node, so its cost-to-go has steps in W', not a slope to read"
        )
    if max_avg_power_w is not None and target_time_s is not None:
        raise InputError(
            "give either a cap on the average power or a target time, not both: the first asks "
            "for the fastest plan, the second for the least work"
        )
    bounds = (reserve_j, max_avg_power_w, target_time_s)
    speed_limits = problem.speed_limits
    time_without_s = None
    if time_without_limits and speed_limits is not None:
        free_problem = solving._replace(
            prepared=prepare(problem.course, problem.rider, problem.conditions, grid.step_m,
                             solving.from_distance_m),
            speed_limits=None,
        )  # fmt: skip
        try:
            plan, notes, constraint, free_fastest = _solved(
                free_problem, bounds, _shared(report, 0.5), warm_start
            )
            time_without_s = plan.total_time_s
            kept = keeps_speed_limits(plan.replay, speed_limits)
        except _FasterThanFastest as refused:
            # the target beats the fastest plan without the limits, so the limited one's too:
            # the refusal names the fastest plan of the problem asked, with its limits
            free_fastest, kept = (
                refused.fastest,
                keeps_speed_limits(refused.fastest.replay, speed_limits),
            )
            if kept:
                raise
        if not kept:
            # the limited problem's fastest plan from the free fastest one, as an unbounded
            # solve starts it: one fastest time, whatever the bound
            warm = _capped_warm_start(solving, free_fastest)
            plan, notes, constraint, _ = _solved(
                solving, bounds, _shared(report, 0.5, 0.5), warm, LIMITED_SPEED_NODES
            )
    else:
        plan, notes, constraint, _ = _solved(solving, bounds, report, warm_start)
    solution = _solution(solving, plan, preset, notes, constraint, started, compile_s)
    if time_without_s is not None:
        solution = replace(
            solution, speed_limits={**solution.speed_limits, "time_without_s": time_without_s}
        )
    if insights:
        solution = replace(solution, insights=_insights(solving, plan))
    if uncertainties is not None:
        full_tank = solving.w0_j >= float(problem.physiology.awc_j)
        solution = _with_finish_band(solution, solving, plan, uncertainties, full_tank)
    report(1.0)
    low, spacing = plan.grid_bands
    return solution, WarmStart(plan.path.speed_mps.copy(), low.copy(), spacing.copy())


def _shared(
    report: Callable[[float], None], width: float, start: float = 0.0
) -> Callable[[float], None]:
    """`report` for one of two solves: its fractions mapped onto [start, start + width]."""
    return lambda fraction: report(start + width * fraction)


def _solved(
    problem: _Problem,
    bounds: tuple[float | None, float | None, float | None],
    report: Callable[[float], None],
    warm_start: WarmStart | None,
    near_nodes: int = NEAR_SPEED_NODES,
) -> tuple[_Plan, list[str], dict[str, Any], _Plan]:
    """The plan of `problem` under its `bounds` (reserve, average power cap, target time), the
    notes of its solve, the solution's `constraint` record ({} without bounds) and the fastest
    plan (μ = 0) the bounds were judged by; a warm start sweeps `near_nodes` speed nodes first
    (`_plan`). `_FasterThanFastest` (an InputError) for a target faster than that plan."""
    reserve_j, max_avg_power_w, target_time_s = bounds
    report(PROGRESS_PREPARED)
    notes: list[str] = []
    if problem.prepared.wind_ignored:
        notes.append("the course has no heading, so the wind was left out")
    bounded = max_avg_power_w is not None or target_time_s is not None
    if bounded and warm_start is None:
        plan = _fastest_for_bound(problem)
    else:
        plan = _plan(problem, 0.0, warm_start, near_nodes)
    _refuse_unfinished(problem, plan)
    report(PROGRESS_SWEPT if max_avg_power_w is None and target_time_s is None else 0.3)
    fastest = plan
    fastest_s = plan.total_time_s
    if max_avg_power_w is not None:
        plan = _capped_average_power(problem, plan, float(max_avg_power_w))
    elif target_time_s is not None:
        plan = _least_work_within(problem, plan, float(target_time_s))
    report(PROGRESS_SWEPT)
    notes.extend(plan.notes)
    constraint: dict[str, Any] = {}
    if any(bound is not None for bound in bounds):
        constraint = {
            "reserve_j": None if reserve_j is None else float(reserve_j),
            "max_avg_power_w": None if max_avg_power_w is None else float(max_avg_power_w),
            "target_time_s": None if target_time_s is None else float(target_time_s),
            "work_weight_s_per_j": plan.work_weight_s_per_j,
            "method": "fastest" if plan.work_weight_s_per_j == 0.0 else "multiplier",
            "sweeps": plan.sweeps,
            "coarse_sweeps": plan.coarse_sweeps,
            "fastest_time_s": fastest_s,
        }
        if plan.mixture_weight_s_per_j is not None:
            constraint.update(work_weight_s_per_j=plan.mixture_weight_s_per_j, method="mixture")
    return plan, notes, constraint, fastest


LIMITED_SPEED_NODES = 8
"""Speed nodes of the first warm-started sweep of a limited solve after the plan without the
limits rode above a cap: braking for the corners and accelerating out of them move the path
further from that plan's than a what-if's small change does."""


def _solution(problem, plan, preset, notes, constraint, started, compile_s) -> PacingSolution:
    """The solution of a plan: its replay at the step edges, its modes, its constraint."""
    replay, edges = plan.replay, problem.prepared.edges_m
    speed, w, elapsed = _at_edges(replay, edges)
    cut = [x for x in replay.limited if x.worst_requested_w - x.worst_available_w > LIMIT_NOTE_W]
    if cut:
        worst = max(x.worst_requested_w - x.worst_available_w for x in cut)
        notes.append(
            f"the replay held the power limit of Eq. (5) on {len(cut)} stretches where the plan "
            f"asked for up to {worst:.1f} W more"
        )
    power = plan.path.power_w
    modes = classify_modes(power, speed, w, problem.physiology)
    low, spacing = plan.bands.v_low_mps, plan.bands.v_spacing_mps
    grid_record = problem.grid.to_dict()
    grid_record["w_nodes"] = problem.w_nodes
    grid_record["steps"] = int(power.size)
    grid_record["v_band_mps"] = [
        float(low.min()),
        float((low + spacing * (plan.cost.shape[1] - 1)).max()),
    ]
    if constraint:
        constraint.update(
            reserve_left_j=float(w[-1]),
            average_power_w=plan.average_power_w,
            work_j=plan.work_j,
            finish_time_s=plan.total_time_s,
        )
    dp_work_j = float(np.sum(power * np.diff(plan.path.time_s)))
    return PacingSolution(
        distance_m=edges.copy(),
        power_w=power,
        speed_mps=speed,
        w_j=w,
        time_s=elapsed,
        mode=modes,
        total_time_s=plan.total_time_s,
        dp_time_s=float(plan.path.cost_s[0]) - plan.work_weight_s_per_j * dp_work_j,
        preset=preset,
        grid=grid_record,
        start={
            "distance_m": problem.from_distance_m,
            "v_mps": problem.v0_mps,
            "w_j": problem.w0_j,
        },
        solve_time_s=time.perf_counter() - started,
        notes=tuple(notes),
        compile_s=compile_s,
        constraint=constraint,
        speed_limits=_speed_limits_record(problem, plan),
    )


def _insights(problem: _Problem, plan: _Plan) -> Any:
    """The marginal values along the plan's DP path (`pacinglab.solver.insights`)."""
    from pacinglab.solver.insights import insights_along

    path, bands, prepared = plan.path, plan.bands, problem.prepared
    return insights_along(
        prepared.edges_m, plan.cost, bands.v_low_mps, bands.v_spacing_mps, problem.w_spacing_j,
        path.power_w, path.speed_mps, path.w_j, _pieces(prepared), problem.bike, problem.athlete,
        Numerics(problem.grid.max_substep_m, STALL_SPEED_MPS, plan.work_weight_s_per_j),
    )  # fmt: skip


def _with_finish_band(
    solution: PacingSolution,
    problem: _Problem,
    plan: _Plan,
    uncertainties: Uncertainties,
    full_tank_start: bool,
) -> PacingSolution:
    """The solution with its `finish_band_s` (`pacinglab.solver.uncertainty`), or a note saying
    why it has none."""
    if problem.grid.scheme == "paper":
        note = "no finish band on the paper's grid: its cost-to-go has steps, not slopes to read"
        return replace(solution, notes=(*solution.notes, note))
    if plan.work_weight_s_per_j > 0.0 or plan.mixture_weight_s_per_j is not None:
        note = (
            "no finish band: the plan is held to an average power or a target time, which holds "
            "its finish; the band is that of the fastest plan"
        )
        return replace(solution, notes=(*solution.notes, note))
    path, bands, prepared = plan.path, plan.bands, problem.prepared

    def pieces_of(rider: Rider) -> CoursePieces:
        changed = prepare(problem.course, rider, problem.conditions, problem.grid.step_m,
                          problem.from_distance_m, problem.speed_limits)  # fmt: skip
        return _pieces(replace(changed, extra_power_w=prepared.extra_power_w))

    costs = PathCosts(
        cost_s=plan.cost,
        v_low_mps=np.ascontiguousarray(bands.v_low_mps, dtype=np.float64),
        v_spacing_mps=np.ascontiguousarray(bands.v_spacing_mps, dtype=np.float64),
        w_spacing_j=problem.w_spacing_j,
        power_w=path.power_w,
        speed_mps=path.speed_mps,
        w_j=path.w_j,
        numerics=Numerics(
            problem.grid.max_substep_m,
            STALL_SPEED_MPS,
            plan.work_weight_s_per_j,
            prepared.spin_out_mps,
        ),
        physiology=problem.athlete,
        rider=problem.rider,
        rider_numbers_of=rider_numbers,
        pieces_of=pieces_of,
        full_tank_start=full_tank_start,
    )
    values = {name: float(getattr(problem.athlete, name)) for name in PHYSIOLOGY_PARAMETERS}
    values.update({name: float(getattr(problem.rider, name)) for name in RIDER_PARAMETERS})
    band = band_of(solution.total_time_s, values, sensitivities(costs), uncertainties)
    return replace(
        solution, finish_band_s=(band.low_s, band.high_s), finish_uncertainty=band.to_dict()
    )


BINDING_FRACTION = 1e-3
"""The replay rides at a cap where its speed is within this fraction of it."""


def _speed_limits_record(problem: _Problem, plan: _Plan) -> dict[str, Any]:
    """The solution's `speed_limits` (`pacinglab.solver.result`): the limits, the least cap on
    each step, the stretches of the replay at a cap and the distance spun out; {} without
    limits. `time_without_s` is the request's to fill (`SolveRequest.solve`)."""
    limits = problem.speed_limits
    if limits is None:
        return {}
    replay = plan.replay
    step_cap = _step_caps(problem.prepared)
    caps = limits.caps_between(replay.distance_m)
    speed = replay.speed_mps[1:]
    at_cap = speed >= caps * (1.0 - BINDING_FRACTION)
    binding = []
    for k in np.flatnonzero(at_cap):
        start, end = float(replay.distance_m[k]), float(replay.distance_m[k + 1])
        if binding and abs(binding[-1]["to_m"] - start) < 1e-6:
            binding[-1]["to_m"] = end
            binding[-1]["cap_mps"] = min(binding[-1]["cap_mps"], float(caps[k]))
        else:
            binding.append({"from_m": start, "to_m": end, "cap_mps": float(caps[k])})
    spun_m = 0.0
    if limits.spin_out_mps is not None:
        fast = speed >= limits.spin_out_mps - SPIN_OUT_TAPER_MPS
        spun_m = float(np.diff(replay.distance_m)[fast].sum())
    return {
        "lateral_accel_mps2": limits.lateral_accel_mps2,
        "braking_mps2": limits.braking_mps2,
        "spin_out_mps": limits.spin_out_mps,
        "curvature_window_m": 2.0 * CURVATURE_HALF_WINDOW_M,
        "time_s": plan.total_time_s,
        "time_without_s": None,
        "cap_mps": [float(c) if math.isfinite(c) else None for c in step_cap],
        "binding": binding,
        "spin_out_m": spun_m,
    }


def ensure_kernels_compiled() -> float:
    """Compile (or load from Numba's cache) every kernel once per process
    (`pacinglab.solver.compile_once`) by solving a 600 m course on the `default` and `paper`
    presets and riding a constant power on it; the seconds this call spent doing so or
    waiting for another thread that was (0 once they are ready)."""
    return compiled_once(_solve_a_small_course)


def _solve_a_small_course() -> None:
    distance_m = np.arange(0.0, 601.0, 50.0)
    course = Course(distance_m=distance_m, elevation_m=0.02 * distance_m)
    rider = Rider(total_mass_kg=78.0, cda_m2=0.3, crr=0.004)
    physiology = Physiology(cp_w=242.0, awc_j=7841.0, alpha_per_s=0.0441)
    for preset in ("default", "paper"):
        solve(course, rider, physiology, preset=preset, step_m=200.0, v_nodes=4, w_nodes=4,
              insights=preset == "default")  # fmt: skip
    simulate(course, rider, physiology, constant_power_plan(course, 250.0))
