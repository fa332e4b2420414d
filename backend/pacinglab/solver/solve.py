"""The minimum-time pacing problem (Eq. 11-12) solved by dynamic programming (Eq. 36-40).

    minimise  t_f = ∫ ds / v   subject to Eq. (8)-(10),  0 ≤ w ≤ AWC,
              0 ≤ u ≤ u_max(w) = min(CP + alpha·w, max_power)  (Eq. 5), v above the stall floor.

`solve` sweeps backward over N distance steps (Bellman, Eq. 39-40, kernels in
`pacinglab.solver.dp`), then forward from the exact start state, choosing at each step the
power that minimises Δt + J_{k+1} with the interpolated cost-to-go, and finally replays the
chosen plan with the accurate simulator (`pacinglab.physics.simulate.simulate`), whose finish
time is the one reported (`total_time_s`; the DP's own estimate is `dp_time_s`).

The PMP analysis (Section VI) says the optimal power takes only the values of Eq. (34):
u_max (the limit), u_{v̇=0} (the singular arc of constant speed, Eq. 33), CP, or 0. Each step
of the solution is labelled with one of them (`mode`): `max` within 1 % of the limit,
`coast` below 1 % of CP, `cp` within 1 % of CP, `singular` when the speed changes by less than
2 % over the step, and otherwise `recover` below CP or, above it, whichever of `max` and
`singular` (the speed-holding power) is nearer.

Grids (`PRESETS`):

* `paper`: Section VII exactly: Δs = 100 m, 32 speeds 0.1-16 m/s, 100 energies 0-AWC,
  298 powers 0-594 W, Euler, nearest node. Kept to compare with the paper; v ≤ 16 m/s is what
  makes it coast on descents. Its forward sweep is the common RK4 one on its value function.
* `default`: Δs = 100 m, 25 speeds per step on an adaptive band, 33 energies, 33 powers plus the
  Eq. (34) modes and golden-section refinement, RK4 through every course section.
* `fine`: Δs = 50 m, 41 speeds, 49 energies, 49 powers, more refinement.

The speed band of each step comes from the grade around it (±500 m): from half the steady
speed at min(CP, u_cap) on the steepest part to 1.1 × the steady speed at u_cap on the
fastest part + 1 m/s (u_cap the largest power the athlete can produce), so a 20 % climb at
2 m/s and a descent at 22 m/s both sit inside it. Below the band a state counts as infeasible;
above it J is clamped (pessimistic). When the forward path runs within half a node of a band
edge the band is widened by 50 % there and the problem solved again (at most twice).

Constrained plans are constraints of the same DP: a finish reserve w_N ≥ R is a terminal cost
infinite below R (on a W' grid with R as a node); a cap on the average power and a target time
minimise t_f + μ·W (W the work) with the multiplier μ found by a search, exact by Everett's
theorem (the plan of μ is the fastest with no more work, and the least work in no more time).
A warm start (`WarmStart`: a nearby solution's path and speed grid, as for the what-ifs of
`pacinglab.solver.whatif` and the search's later μ) sweeps a narrow band of speed nodes around
that path, widening it where the new path leaves it.

Speed limits (`pacinglab.physics.descents`: corner caps from the course's curvature with
braking into them, and a spin-out speed) are a cap on every course piece that the RK4
transitions keep by braking, so every reached state is at most the cap and none is refused for
being too fast; each edge's speed band stops at the cap it is reached under. The replay keeps
the same caps, and the solution's `speed_limits` records them and where they bind.
`time_without_limits` also gives the finish without the limits: the unlimited problem is
solved first, and its plan, when its replay keeps every cap, is the limited problem's plan too
(one solve); else the limited problem is solved again, warm-started from that plan.

Course preprocessing (step edges, the forces on every piece) is made for each solve; the
kernels are compiled once (`cache=True`; `pacinglab.solver.warmup` fills the cache at install
and reports the compile time apart from the solve time).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.descents import CURVATURE_HALF_WINDOW_M, SPIN_OUT_TAPER_MPS, SpeedLimits
from pacinglab.physics.dynamics import (
    STILL_AIR,
    PhysiologyNumbers,
    RiderNumbers,
    physiology_numbers,
    power_limit_w,
    rider_numbers,
    section_forces,
    steady_speed_from_forces_mps,
)
from pacinglab.physics.parameters import Conditions, Physiology, Rider, check_physiology
from pacinglab.physics.simulate import STALL_SPEED_MPS, PowerPlan, simulate
from pacinglab.ranges import (
    check_field,
    check_nodes,
    check_preset,
    check_reserve,
    check_start_energy,
    check_start_point,
    check_start_speed,
)
from pacinglab.solver.dp import (
    FEASIBLE_BELOW_S,
    INFEASIBLE_S,
    LIMIT_MARGIN_W,
    RESERVE_J,
    CoursePieces,
    Numerics,
    backward_paper,
    backward_rk4,
    forward_rk4,
)
from pacinglab.solver.result import PacingSolution
from pacinglab.solver.uncertainty import (
    PHYSIOLOGY_PARAMETERS,
    RIDER_PARAMETERS,
    PathCosts,
    Uncertainties,
    band_of,
    sensitivities,
)
from pacinglab.solver.warmup import ensure_kernels_compiled
from pacinglab.text import clock_text


@dataclass(frozen=True)
class SolverGrid:
    """A DP grid: step length, nodes in v, w and u, and the transition scheme.

    `scheme` is "rk4" (RK4 through the course sections, bilinear cost-to-go) or "paper" (Euler,
    nearest node, fixed v grid `paper_v_min_mps`-`paper_v_max_mps` and u grid 0-`paper_u_max_w`).
    `refine_iterations` golden-section steps refine the best tabled power (rk4 only).
    """

    step_m: float
    v_nodes: int
    w_nodes: int
    u_nodes: int
    scheme: str = "rk4"
    refine_iterations: int = 4
    max_substep_m: float = 25.0
    paper_v_min_mps: float = 0.1
    paper_v_max_mps: float = 16.0
    paper_u_max_w: float = 594.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "step_m": self.step_m,
            "v_nodes": self.v_nodes,
            "w_nodes": self.w_nodes,
            "u_nodes": self.u_nodes,
            "scheme": self.scheme,
            "refine_iterations": self.refine_iterations,
            "max_substep_m": self.max_substep_m,
        }


PRESETS: dict[str, SolverGrid] = {
    "paper": SolverGrid(100.0, 32, 100, 298, scheme="paper", refine_iterations=0),
    "default": SolverGrid(100.0, 25, 33, 33, refine_iterations=4),
    "fine": SolverGrid(50.0, 41, 49, 49, refine_iterations=6),
}

SPEED_WINDOW_M = 500.0
"""The speed band at an edge covers the steady speeds within this distance either side."""

LOW_SPEED_FACTOR = 0.5
HIGH_SPEED_FACTOR = 1.1
HIGH_SPEED_MARGIN_MPS = 1.0
PROGRESS_PREPARED = 0.05
PROGRESS_SWEPT = 0.9
"""Progress reported to `solve(progress=...)`: after the course preparation, and after the DP
sweeps (each widening of the speed band takes its share); 1.0 once the plan is replayed."""

BAND_WIDENING = 1.5
MAX_BAND_WIDENINGS = 2
EDGE_SNAP_FRACTION = 0.25
"""A step edge moves to a course point within this fraction of the step length."""

LIMIT_NOTE_W = 1.0
"""Cuts by the replay's power limit smaller than this are not noted."""

MODE_LIMIT_FRACTION = 0.01
MODE_CP_FRACTION = 0.01
MODE_SINGULAR_SPEED_FRACTION = 0.02


# ---------------------------------------------------------------- course preparation


@dataclass(frozen=True)
class PreparedCourse:
    """The course cut into DP steps, with the forces of Eq. (9) on every piece.

    `edges_m` (N + 1) are the step edges on the whole course; `piece_*` (N, K) the pieces of
    each step between course points (length, resistance, ½ρCdA, headwind, speed cap) and
    `piece_count` (N) how many there are; `step_*` (N) their length-weighted means (the paper's
    single grade per step and the speed-holding power of Eq. 33). `piece_cap_mps` (N, K) and
    `edge_cap_mps` (N + 1: the cap the speed arriving at each edge keeps, ∞ at the start) are
    ∞ without speed limits; `spin_out_mps` the spin-out speed (∞: none). `extra_power_w` (N,
    None: 0) a power that moves the bicycle on each step at no cost in W'
    (`pacinglab.solver.insights`).
    """

    edges_m: np.ndarray
    piece_length_m: np.ndarray
    piece_resistance_n: np.ndarray
    piece_drag_kg_m: np.ndarray
    piece_headwind_mps: np.ndarray
    piece_count: np.ndarray
    step_resistance_n: np.ndarray
    step_drag_kg_m: np.ndarray
    step_headwind_mps: np.ndarray
    wind_ignored: bool
    piece_cap_mps: np.ndarray
    edge_cap_mps: np.ndarray
    spin_out_mps: float
    extra_power_w: np.ndarray | None = None


def _course_edges(course_m: np.ndarray, step_m: float) -> np.ndarray:
    start, end = float(course_m[0]), float(course_m[-1])
    count = max(1, round((end - start) / step_m))
    targets = np.linspace(start, end, count + 1)
    nearest = np.clip(np.searchsorted(course_m, targets), 1, course_m.size - 1)
    left = course_m[nearest - 1]
    right = course_m[nearest]
    closest = np.where(targets - left <= right - targets, left, right)
    snapped = np.where(np.abs(closest - targets) <= EDGE_SNAP_FRACTION * step_m, closest, targets)
    snapped[0], snapped[-1] = start, end
    return np.unique(snapped)


def prepare(
    course: Course,
    rider: Rider,
    conditions: Conditions = STILL_AIR,
    step_m: float = 100.0,
    start_m: float = 0.0,
    speed_limits: SpeedLimits | None = None,
) -> PreparedCourse:
    """Step edges and piece forces of `course` from `start_m`.

    The edges are those of the whole course (about `step_m` apart, each moved onto a course
    point within a quarter step), so that a re-plan from an edge sees the same steps; a re-plan
    from between two edges starts a step there and drops the next edge when it is within a
    quarter step. `speed_limits` (`pacinglab.physics.descents`) gives each piece its speed cap,
    the least along it, and the spin-out speed.
    """
    step_m, start_m = float(step_m), float(start_m)
    forces = section_forces(course, rider, conditions)
    course_m = np.asarray(course.distance_m, dtype=np.float64)
    edges = _course_edges(course_m, step_m)
    later = edges[edges > start_m + 1e-9]
    if later.size > 1 and later[0] - start_m < EDGE_SNAP_FRACTION * step_m:
        later = later[1:]
    edges = np.concatenate(([start_m], later))
    n_steps = edges.size - 1
    cuts = np.unique(
        np.concatenate((edges, course_m[(course_m > start_m) & (course_m < edges[-1])]))
    )
    middle = 0.5 * (cuts[:-1] + cuts[1:])
    section = np.clip(np.searchsorted(course_m, middle, side="right") - 1, 0, course_m.size - 2)
    owner = np.clip(np.searchsorted(edges, middle, side="right") - 1, 0, n_steps - 1)
    counts = np.bincount(owner, minlength=n_steps).astype(np.int64)
    width = int(counts.max())
    first = np.concatenate(([0], np.cumsum(counts)[:-1]))
    column = np.arange(middle.size) - first[owner]
    shape = (n_steps, width)
    length = np.zeros(shape)
    resistance = np.zeros(shape)
    drag = np.zeros(shape)
    wind = np.zeros(shape)
    length[owner, column] = np.diff(cuts)
    resistance[owner, column] = forces.resistance_n[section]
    drag[owner, column] = forces.drag_factor_kg_m[section]
    wind[owner, column] = forces.headwind_mps[section]
    step_length = length.sum(axis=1)
    cap = np.full(shape, np.inf)
    spin_out_mps = math.inf
    if speed_limits is not None:
        cap[owner, column] = speed_limits.caps_between(cuts)
        if speed_limits.spin_out_mps is not None:
            spin_out_mps = speed_limits.spin_out_mps
    arriving = cap[np.arange(n_steps), counts - 1]
    return PreparedCourse(
        edges_m=edges,
        piece_length_m=length,
        piece_resistance_n=resistance,
        piece_drag_kg_m=drag,
        piece_headwind_mps=wind,
        piece_count=counts,
        step_resistance_n=(resistance * length).sum(axis=1) / step_length,
        step_drag_kg_m=(drag * length).sum(axis=1) / step_length,
        step_headwind_mps=(wind * length).sum(axis=1) / step_length,
        wind_ignored=forces.wind_ignored,
        piece_cap_mps=cap,
        edge_cap_mps=np.concatenate(([np.inf], arriving)),
        spin_out_mps=spin_out_mps,
    )


# ---------------------------------------------------------------- validation


def _grid_from_options(
    preset: str,
    step_m: float | None,
    v_nodes: int | None,
    w_nodes: int | None,
    u_nodes: int | None,
) -> SolverGrid:
    """The grid of `preset` with its overrides, checked by the rules of every solve request
    (`pacinglab.ranges`: the same words as the API's and the CLI's)."""
    grid = PRESETS[check_preset(preset, PRESETS)]
    if step_m is not None:
        grid = replace(grid, step_m=check_field("step_m", step_m))
    for name, value in (("v_nodes", v_nodes), ("w_nodes", w_nodes), ("u_nodes", u_nodes)):
        if value is not None:
            grid = replace(grid, **{name: check_nodes(name, value)})
    return grid


# ---------------------------------------------------------------- the solve


class WarmStart(NamedTuple):
    """What a later solve of a nearby problem (a what-if) starts from: the speed at every step
    edge of a solved plan and the speed grid of each edge it was solved on (lowest node and
    spacing). A warm-started solve keeps only `NEAR_SPEED_NODES` of those nodes around the
    path; where its own path comes near that narrow band's edge it sweeps once more on a band
    twice as wide around that path (`NEAR_ATTEMPTS`), and then on the whole grid."""

    speed_mps: np.ndarray
    v_low_mps: np.ndarray
    v_spacing_mps: np.ndarray


NEAR_SPEED_NODES = 4
"""Speed nodes of a warm-started sweep: the base grid's nodes nearest the base path (the path's
cell in the middle and one more node either side); about 0.1 of a whole sweep of 25 nodes."""

NEAR_ATTEMPTS = 2
"""A warm-started sweep whose path comes near its narrow band's edge is swept again on a band
twice as wide around that path, once; then on the whole band."""

FINISH_RESERVE_MARGIN_J = 10.0
"""A finish reserve R is planned as R + this, so that the plan as ridden by the simulator
(which integrates Eq. 10 more finely than the DP's steps) still ends with at least R."""

MAX_MULTIPLIER_SWEEPS = 12
"""The most sweeps the search for the multiplier μ of a work bound may take."""

AVERAGE_POWER_TOLERANCE_W = 1.0
TARGET_TIME_TOLERANCE_S = 0.5
TARGET_TIME_TOLERANCE_FRACTION = 1e-3
"""The search for μ stops at a plan within this of the bound, on its side: an average power in
[cap − 1 W, cap], a finish time in [T − max(0.5 s, 0.1 % of T), T]. The DP itself is accurate
to about 0.1 % of the time (`pacinglab.solver.dp.STEADY_TOLERANCE`), and its (t, W) move in
small jumps as μ changes, so a tighter bound only costs sweeps."""


class _Problem(NamedTuple):
    """Everything a sweep needs that does not change with μ or the speed band."""

    course: Course
    rider: Rider
    physiology: Physiology
    conditions: Conditions
    grid: SolverGrid
    prepared: PreparedCourse
    power_grid: np.ndarray
    bike: RiderNumbers
    athlete: PhysiologyNumbers
    speed0: float
    w_start: float
    from_distance_m: float
    w_spacing_j: float
    w_nodes: int
    reserve_node: int
    speed_limits: SpeedLimits | None = None


class _Plan(NamedTuple):
    """One solved μ: its DP path, grid and cost, its replay by the simulator (None when the
    path did not reach the finish), the replay's time at the edges and how many sweeps it took."""

    path: ForwardPath
    bands: SpeedBand
    grid_bands: tuple[np.ndarray, np.ndarray]
    cost: np.ndarray
    replay: Any
    edge_time_s: np.ndarray
    work_weight_s_per_j: float
    sweeps: int
    notes: tuple[str, ...]
    coarse_sweeps: int = 0
    mixture_weight_s_per_j: float | None = None
    """For a mixture of two plans (`_mixed`): the multiplier of the segment between them,
    |Δt/ΔW|; None for the plan of one μ."""

    @property
    def total_time_s(self) -> float:
        return float(self.replay.total_time_s)

    @property
    def work_j(self) -> float:
        """W = Σ u_k·Δt_k, the plan's powers over the replay's step times."""
        return float(np.sum(self.path.power_w * np.diff(self.edge_time_s)))

    @property
    def average_power_w(self) -> float:
        return self.work_j / max(self.total_time_s, 1e-9)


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
    warm_start: WarmStart | None = None,
    insights: bool = False,
    speed_limits: SpeedLimits | None = None,
    time_without_limits: bool = False,
    uncertainties: Uncertainties | None = None,
) -> tuple[PacingSolution, WarmStart]:
    """`solve`, started from `warm_start` (a nearby problem's path and grid, see `WarmStart`)
    when given, and the `WarmStart` of this solution for the next one."""
    compile_s = ensure_kernels_compiled()
    started = time.perf_counter()
    report = progress or (lambda _fraction: None)
    problem = _problem(
        course, rider, physiology, conditions, preset, step_m, v_nodes, w_nodes, u_nodes,
        v0_mps, w0_j, from_distance_m, reserve_j,
        speed_limits,
    )  # fmt: skip
    if insights and problem.grid.scheme == "paper":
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
    time_without_s = None
    if time_without_limits and speed_limits is not None:
        free_problem = problem._replace(
            prepared=prepare(course, rider, conditions, problem.grid.step_m,
                             float(from_distance_m)),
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
            warm = _capped_warm_start(problem, free_fastest)
            plan, notes, constraint, _ = _solved(
                problem, bounds, _shared(report, 0.5, 0.5), warm, LIMITED_SPEED_NODES
            )
    else:
        plan, notes, constraint, _ = _solved(problem, bounds, report, warm_start)
    solution = _solution(problem, plan, preset, notes, constraint, started, compile_s)
    if time_without_s is not None:
        solution = replace(
            solution, speed_limits={**solution.speed_limits, "time_without_s": time_without_s}
        )
    if insights:
        solution = replace(solution, insights=_insights(problem, plan))
    if uncertainties is not None:
        solution = _with_finish_band(solution, problem, plan, uncertainties, w0_j is None)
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

CAP_KEPT_FRACTION = 1e-9
"""A replay keeps a cap where its speed is at most the cap times 1 + this (float rounding)."""


def keeps_speed_limits(replay: Any, limits: SpeedLimits) -> bool:
    """True when a replay ridden without `limits` never goes above their caps nor into the
    spin-out taper: the same ride with them then brakes nowhere and pedals at full propulsion,
    so it is the same ride. The replay's speeds at its breakpoints are checked against the cap
    of each interval between them (the simulator's caps, `caps_between`): the speed within an
    interval moves monotonically between its ends (one power, one grade)."""
    distance, speed = replay.distance_m, replay.speed_mps
    caps = limits.caps_between(distance) * (1.0 + CAP_KEPT_FRACTION)
    if np.any(speed[:-1] > caps) or np.any(speed[1:] > caps):
        return False
    if limits.spin_out_mps is None:
        return True
    return bool(speed.max() <= limits.spin_out_mps - SPIN_OUT_TAPER_MPS)


def _capped_warm_start(problem: _Problem, free: _Plan) -> WarmStart | None:
    """The limited solve's start from the plan without limits that rode above a cap: the
    limited problem's own speed grid (`_speed_band`, its nodes stopping at the caps), and the
    free plan's speeds at the edges kept inside it (at most each edge's cap). The warm-started
    sweeps widen around the new path where it leaves the narrow band, then take the whole
    grid (`_plan`). None for the paper's grid, which has no warm start."""
    if problem.grid.scheme == "paper":
        return None
    bands = _speed_band(problem.prepared, problem.grid, problem.rider, problem.physiology,
                        problem.power_grid[-1], problem.speed0,
                        np.ones(problem.prepared.edges_m.size))  # fmt: skip
    high = bands.v_low_mps + bands.v_spacing_mps * (bands.nodes - 1)
    braked = _replayed(problem, free.path, bands, bands, free.cost, 0.0, 0, ()).replay
    speed = _at_edges(braked, problem.prepared.edges_m)[0]
    speed = np.clip(speed, bands.v_low_mps, high)
    return WarmStart(speed, bands.v_low_mps, bands.v_spacing_mps)


def _problem(
    course, rider, physiology, conditions, preset, step_m, v_nodes, w_nodes, u_nodes, v0_mps,
    w0_j, from_distance_m, reserve_j, speed_limits=None,
) -> _Problem:  # fmt: skip
    """Check the options and prepare the course: InputError for what the solver cannot take."""
    grid = _grid_from_options(preset, step_m, v_nodes, w_nodes, u_nodes)
    check_physiology(physiology)
    course_m = np.asarray(course.distance_m, dtype=np.float64)
    if course_m.ndim != 1 or course_m.size < 2 or np.any(np.diff(course_m) <= 0):
        raise InputError("a course needs at least two points with increasing distance")
    from_distance_m = check_start_point(from_distance_m, float(course_m[0]), float(course_m[-1]))
    speed0 = check_start_speed(v0_mps)
    awc_j = float(physiology.awc_j)
    w_start = awc_j if w0_j is None else check_start_energy(w0_j, awc_j)
    if reserve_j is not None:
        check_reserve(reserve_j, awc_j)
    prepared = prepare(course, rider, conditions, grid.step_m, float(from_distance_m), speed_limits)
    w_spacing, n_w, reserve_node = _energy_grid(awc_j, grid.w_nodes, reserve_j)
    return _Problem(
        course=course,
        rider=rider,
        physiology=physiology,
        conditions=conditions,
        grid=grid,
        prepared=prepared,
        power_grid=(
            _paper_powers(grid)
            if grid.scheme == "paper"
            else _power_grid(grid, physiology, prepared, rider)
        ),
        bike=rider_numbers(rider),
        athlete=physiology_numbers(
            physiology, limit_margin_w=LIMIT_MARGIN_W, reserve_j=min(RESERVE_J, awc_j)
        ),
        speed0=speed0,
        w_start=w_start,
        from_distance_m=float(from_distance_m),
        w_spacing_j=w_spacing,
        w_nodes=n_w,
        reserve_node=reserve_node,
        speed_limits=speed_limits,
    )


def _energy_grid(awc_j: float, w_nodes: int, reserve_j: float | None) -> tuple[float, int, int]:
    """The W' nodes w = j·Δw, j < n, and the first node of the finish reserve: Δw = AWC/(n − 1)
    without a reserve; with one, Δw as near that as makes R + `FINISH_RESERVE_MARGIN_J` a node
    (so that J_N = ∞ below it is exact under bilinear interpolation) and the top node ≥ AWC."""
    spacing = max(awc_j / (w_nodes - 1), 1e-12)
    if not reserve_j:
        return spacing, w_nodes, 0
    planned = min(float(reserve_j) + FINISH_RESERVE_MARGIN_J, awc_j)
    node = max(1, round(planned / spacing))
    spacing = planned / node
    return spacing, math.ceil(awc_j / spacing - 1e-9) + 1, node


def _terminal_cost(problem: _Problem, n_v: int) -> np.ndarray:
    """J_N(v, w): 0 at and above the finish reserve's node, infeasible below it."""
    terminal = np.zeros((n_v, problem.w_nodes))
    terminal[:, : problem.reserve_node] = INFEASIBLE_S
    return terminal


def _plan(
    problem: _Problem,
    work_weight: float,
    warm_start: WarmStart | None,
    near_nodes: int = NEAR_SPEED_NODES,
) -> _Plan:
    """The DP plan at multiplier μ = `work_weight` and its replay: on a narrow band around
    `warm_start`'s path when given (the whole grid where the path comes near that band's
    edge), else on the whole band, widened where the path reaches it."""
    grid, prepared = problem.grid, problem.prepared
    if grid.scheme == "paper":
        bands = _paper_band(prepared, grid)
        cost = _solve_paper(prepared, grid, problem.bike, problem.athlete, problem, work_weight)
        path = _forward(problem, bands, cost, work_weight)
        return _replayed(problem, path, bands, bands, cost, work_weight, 1, ())
    sweeps = 0
    if warm_start is not None and warm_start.v_low_mps.size == prepared.edges_m.size:
        grid_bands = (warm_start.v_low_mps, warm_start.v_spacing_mps)
        near = warm_start
        for attempt in range(NEAR_ATTEMPTS):
            bands = _near_band(near, grid.v_nodes, near_nodes * 2**attempt)
            cost = _solve_rk4(problem, bands, work_weight)
            path = _forward(problem, bands, cost, work_weight)
            sweeps += 1
            if path.reached < path.power_w.size:
                near = warm_start  # fell below the band: wider, around the base path
                continue
            if not _touching_near_band(path, bands, grid_bands, grid.v_nodes).any():
                return _replayed(problem, path, bands, grid_bands, cost, work_weight, sweeps, ())
            near = WarmStart(path.speed_mps, *grid_bands)  # follow the path, on a wider band
    notes: list[str] = []
    widen = np.ones(prepared.edges_m.size)
    for attempt in range(MAX_BAND_WIDENINGS + 1):
        bands = _speed_band(prepared, grid, problem.rider, problem.physiology,
                            problem.power_grid[-1], problem.speed0, widen)  # fmt: skip
        cost = _solve_rk4(problem, bands, work_weight)
        path = _forward(problem, bands, cost, work_weight)
        sweeps += 1
        touching = _touching_band(path, bands, prepared.edge_cap_mps)
        stopped = path.reached < path.power_w.size
        if not touching.any() or attempt == MAX_BAND_WIDENINGS or stopped:
            break
        grow = np.convolve(touching.astype(float), np.ones(2 * 5 + 1), mode="same") > 0
        widen = np.where(grow, widen * BAND_WIDENING, widen)
        notes.append(
            f"the speed band was widened at {int(touching.sum())} step edges where the "
            "optimal path reached it"
        )
    return _replayed(problem, path, bands, bands, cost, work_weight, sweeps, tuple(notes))


def _near_band(warm_start: WarmStart, v_nodes: int, count: int) -> SpeedBand:
    """`count` nodes of the warm start's grid at each edge, its path's cell in the middle."""
    low, spacing = warm_start.v_low_mps, warm_start.v_spacing_mps
    count = min(count, v_nodes)
    below = np.floor((warm_start.speed_mps - low) / spacing)
    first = np.clip(below - (count // 2 - 1), 0, v_nodes - count)
    return SpeedBand(low + first * spacing, spacing.copy(), count)


def _replayed(problem, path, bands, grid_bands, cost, work_weight, sweeps, notes) -> _Plan:
    """The plan of a forward path, replayed by the accurate simulator."""
    replay, edge_time = None, np.zeros(path.time_s.size)
    if path.reached == path.power_w.size:
        replay = simulate(
            problem.course,
            problem.rider,
            problem.physiology,
            PowerPlan(distance_m=problem.prepared.edges_m.copy(), power_w=path.power_w.copy()),
            conditions=problem.conditions,
            v0_mps=problem.speed0,
            w0_j=problem.w_start,
            start_distance_m=problem.from_distance_m,
            enforce_power_limit=True,
            speed_limits=problem.speed_limits,
        )
        edge_time = _at_edges(replay, problem.prepared.edges_m)[2]
    whole = (grid_bands[0], grid_bands[1])
    return _Plan(path, bands, whole, cost, replay, edge_time, float(work_weight), sweeps, notes)


def _refuse_unfinished(problem: _Problem, plan: _Plan) -> None:
    """InputError naming where the athlete cannot finish (or the reserve cannot be kept)."""
    physiology = problem.physiology
    if plan.path.reached < plan.path.power_w.size:
        if problem.reserve_node > 0:
            raise InputError(
                f"no plan finishes this course with the W' reserve asked for "
                f"({problem.reserve_node * problem.w_spacing_j - FINISH_RESERVE_MARGIN_J:.0f} J "
                f"of AWC {physiology.awc_j:g} J); ask for less"
            )
        where_m = _unfinishable_at(problem.prepared, plan.cost, plan.path.reached)
        raise InputError(
            f"the athlete cannot finish this course: near {where_m / 1000:.2f} km the road is too "
            "steep to climb above the stall speed with the available power "
            f"(CP {physiology.cp_w:g} W, AWC {physiology.awc_j:g} J)"
        )
    if not plan.replay.finished:
        raise InputError(
            f"the athlete cannot finish this course: the best plan stalls at "
            f"{plan.replay.stalled_at_m / 1000:.2f} km"
        )


def _capped_average_power(problem: _Problem, free: _Plan, cap_w: float) -> _Plan:
    """The fastest plan whose average power is at most `cap_w`: the unconstrained one when it
    keeps to it (the bound is slack, μ = 0); else the least μ whose plan keeps to it.

    Exact by Everett's theorem: the plan minimises t + μ·W, so no plan with t' < t has
    W' ≤ W, and none with t' < t has an average W'/t' ≤ W/t (that would give W' < W). Where
    the average of the plan of μ jumps past the cap's window, the mixture of the plans either
    side (`_mixture`); a plan that still averages more than `AVERAGE_POWER_TOLERANCE_W` below
    the cap says so in its notes."""
    if free.average_power_w <= cap_w:
        return free

    def excess(plan: _Plan) -> float:
        return plan.average_power_w - cap_w

    def rescaled(price_w: float, plan: _Plan) -> float:  # the average grows as x^β
        return price_w * (cap_w / max(plan.average_power_w, 1.0)) ** (1.0 / PRICE_EXPONENT)

    def finish_s(plan: _Plan) -> float:
        return plan.total_time_s

    start_w = _first_price_w(cap_w, free.average_power_w)
    found = _search_multiplier(problem, free, excess, rescaled, start_w,
                               tolerance=AVERAGE_POWER_TOLERANCE_W, objective=finish_s)  # fmt: skip
    if found is None:
        raise InputError(
            f"no plan finishes this course at an average of {cap_w:g} W or less; the least "
            "work that finishes needs more (raise --max-avg-power-w)"
        )
    below_w = -excess(found)
    if below_w > AVERAGE_POWER_TOLERANCE_W:
        found = found._replace(notes=(*found.notes, (
            f"the plan averages {below_w:.1f} W below the cap: the DP's grid found no plan "
            "nearer to it (the average of the plan of each multiplier jumps there)"
        )))  # fmt: skip
    return found


class _FasterThanFastest(InputError):
    """A target time faster than the fastest plan (`fastest`, the plan it was judged by)."""

    def __init__(self, message: str, fastest: _Plan) -> None:
        super().__init__(message)
        self.fastest = fastest


def _least_work_within(problem: _Problem, free: _Plan, target_s: float) -> _Plan:
    """The plan with the least work that finishes within `target_s`: the largest μ whose plan
    t(μ) ≤ T (to within `TARGET_TIME_TOLERANCE_S`). InputError when T is faster than the
    unconstrained optimum t(0) (`_FasterThanFastest`, carrying that plan). Exact as
    `_capped_average_power` is: no plan with t' ≤ t has less work. Where the finish of the plan
    of μ jumps past the window, the mixture of the plans either side (`_mixture`); a plan that
    still finishes more than the tolerance early says so in its notes."""
    fastest_s = free.total_time_s
    tolerance = max(TARGET_TIME_TOLERANCE_S, TARGET_TIME_TOLERANCE_FRACTION * target_s)
    if target_s < fastest_s - tolerance:
        raise _FasterThanFastest(
            f"target time {clock_text(target_s)} ({target_s:.1f} s) is faster than the fastest "
            f"plan on this course, {clock_text(fastest_s)} ({fastest_s:.1f} s); give at least "
            f"{math.ceil(fastest_s)} s",
            free,
        )
    if target_s <= fastest_s + tolerance:
        return free

    def late(plan: _Plan) -> float:
        return plan.total_time_s - target_s

    def rescaled(price_w: float, plan: _Plan) -> float:  # t ∝ P^(−1/3), P ∝ x^β
        return price_w * (plan.total_time_s / target_s) ** (3.0 / PRICE_EXPONENT)

    # steady riding: the average power that finishes at T is P·(t_fastest/T)³
    wanted_w = free.average_power_w * (fastest_s / target_s) ** 3

    def work_j(plan: _Plan) -> float:
        return plan.work_j

    start_w = _first_price_w(wanted_w, free.average_power_w)
    found = _search_multiplier(problem, free, late, rescaled, start_w, tolerance=tolerance,
                               objective=work_j)  # fmt: skip
    if found is None:  # the fastest plan is among the candidates and finishes in time
        found = free
    early_s = -late(found)
    if early_s > tolerance:
        found = found._replace(notes=(*found.notes, (
            f"the plan finishes {early_s:.1f} s before the target: the DP's grid found no plan "
            "nearer to it (the finish of the plan of each multiplier jumps there)"
        )))  # fmt: skip
    return found


PRICE_EXPONENT = 0.35
"""How the average power of the plan of μ grows with x = 1/(2μ), P ∝ x^β, near the bound: β is
1 for steady riding on the flat, and about 0.2–0.4 on the generated 5 and 25 km courses, where
the plan also keeps W' it would spend at μ = 0."""

PRICE_HEADROOM = 0.02
"""The search's first x for an average P wanted, where the fastest plan averages P₀:
x = P·(1 + 0.02/(P₀/P − 1)); the closer P is to P₀, the more x exceeds P (on the generated
courses x/P − 1 ≈ 0.012–0.03 divided by P₀/P − 1)."""


SEARCH_SPEED_NODES = 6
"""Speed nodes of the warm-started sweeps of the search for μ (two either side of the path's
cell): its steps move the path more than a what-if's small change does."""


def _first_price_w(wanted_w: float, fastest_w: float) -> float:
    excess = max(fastest_w / wanted_w - 1.0, 1e-3)
    return wanted_w * min(1.0 + PRICE_HEADROOM / excess, 3.0)


def _search_multiplier(
    problem: _Problem,
    free: _Plan,
    gap: Callable[[_Plan], float],
    rescaled: Callable[[float, _Plan], float],
    start_w: float,
    *,
    tolerance: float,
    objective: Callable[[_Plan], float],
) -> _Plan | None:
    """The plan of the multiplier μ = 1/(2·x) where `gap` crosses 0 from above, on its
    feasible side (−tolerance ≤ gap ≤ 0), or else the mixture of two plans that is.

    x is the power that μ prices: on a flat road t + μ·W is least riding steadily at P = x
    (t ∝ P^(−1/3), W = P·t), so the bound is met near x = the average power wanted. The search
    runs twice. First on a coarse grid (`_coarse_problem`: a sweep costs about 1/15 of one on
    the `default` grid) from `start_w`, to `COARSE_TOLERANCE` times the tolerance; then on the
    problem's own grid from the coarse search's x, each sweep on a narrow band around a path
    already near it: the coarse plan's speeds at this grid's edges for the first (on
    `COARSE_PATH_SPEED_NODES`), the last plan's for the others (`SEARCH_SPEED_NODES`). Until the
    bound is bracketed the coarse search steps by a power-law model (`rescaled`,
    `PRICE_EXPONENT`), then by the secant through its last two plans (at most four times the
    last step; twice it where the same plan came again), and the fine search by the slope of
    the gap in log x that the coarse search's last two plans measured, each step at least
    `MIN_PRICE_STEP`; then both by regula falsi (Illinois), all in log x, aiming at
    the middle of the window, until the bracket is narrower than `MIN_PRICE_BRACKET`. Without
    a coarse answer (the `paper` scheme) the fine search starts at `start_w` on the whole band,
    as the coarse one does.

    The finish (and the work) of the plan of μ jumps as μ changes: t + μ·W is flat along the
    plans that are optimal for nearby bounds (the gap between two of them is of second order
    in their difference), so the DP's own error, about 0.1 % of the time, picks among plans
    seconds apart, and no μ may give a plan within the window. Then the answer is the mixture
    of two plans found (`_mixture`), one on each side of the bound, or the best plan found on
    its feasible side (`objective` least: the work for a target, the time for a cap) where no
    mixture beats it. None when no plan found keeps to the bound."""
    coarse = _coarse_problem(problem)
    coarse_sweeps, warm, slope = 0, None, None
    if coarse is not None:
        found, coarse_sweeps, seen, tried = _search_on(
            coarse, gap, rescaled, start_w, tolerance=COARSE_TOLERANCE * tolerance, warm=None,
            slope=None,
        )  # fmt: skip
        found = found or _nearest_feasible(tried, gap)
        if found is not None:
            start_w = 0.5 / found.work_weight_s_per_j
            speed = _at_edges(found.replay, problem.prepared.edges_m)[0]
            warm = WarmStart(speed, *free.grid_bands)
            if len(seen) >= 2 and seen[-1][0] != seen[-2][0]:
                slope = (seen[-1][1] - seen[-2][1]) / (seen[-1][0] - seen[-2][0])
    found, sweeps, _, tried = _search_on(
        problem, gap, rescaled, start_w, tolerance=tolerance, warm=warm, slope=slope
    )
    if found is None:
        found = _mixture(problem, [free, *tried], gap, objective, tolerance)
    if found is None:
        return None
    return found._replace(
        sweeps=free.sweeps + sweeps, coarse_sweeps=free.coarse_sweeps + coarse_sweeps
    )


MIN_PRICE_STEP = 0.01
"""The least step in log x (1 %) of the search before the bound is bracketed: the finish of the
plan of μ is flat between its jumps, and a shorter step (a slope measured across a jump is
steep) would sweep the same plan again."""

MIN_PRICE_BRACKET = 0.005
"""The search stops once its bracket is narrower than this in log x (0.5 %): the plans either
side of a jump of the finish stay where they are however close their μ, and what lies between
them is their mixture (`_mixture`)."""

MIXTURE_ITERATIONS = 8
"""Replays the search for the mixture's share may take (regula falsi on the share)."""


def _nearest_feasible(plans: list[_Plan], gap: Callable[[_Plan], float]) -> _Plan | None:
    """The plan on the bound's feasible side (gap ≤ 0) nearest to it; None when none is."""
    feasible = [plan for plan in plans if gap(plan) <= 0.0]
    return max(feasible, key=gap) if feasible else None


def _mixture(
    problem: _Problem,
    plans: list[_Plan],
    gap: Callable[[_Plan], float],
    objective: Callable[[_Plan], float],
    tolerance: float,
) -> _Plan | None:
    """The best plan on the bound's feasible side that `plans` (each finished and replayed)
    give: a mixture of two of them, or one.

    Every plan found is a point (t, W) a rider can ride. Where a feasible plan a (gap ≤ 0) and
    an infeasible one b (gap > 0, a better `objective`) lie either side of the bound, the
    mixture u_k(λ) = (1 − λ)·u_k^a + λ·u_k^b of their powers rides between them: on the flat
    at a steady power between theirs, which is itself the least work for its time, and on a
    course, for two plans of nearby μ, near the segment from a to b, whose points every
    μ-plan's convex hull of (t, W) holds (the multiplier prices any point of it no worse than
    its ends). The pair chosen is the one whose segment, cut where the gap (interpolated
    linearly) is 0, has the best objective; λ is then found by regula falsi on the mixture's
    replayed gap, aiming at the middle of the window (`MIXTURE_ITERATIONS` replays at most).
    The mixture is kept where it beats the best feasible plan; its notes name both plans and λ,
    and its `mixture_weight_s_per_j` is the segment's own multiplier |Δt/ΔW|. None when no plan
    is feasible."""
    plans = [plan for plan in plans if plan.replay is not None and plan.replay.finished]
    feasible = [plan for plan in plans if gap(plan) <= 0.0]
    if not feasible:
        return None
    best = min(feasible, key=objective)
    pair, pair_value = None, objective(best)
    for a in feasible:
        for b in plans:
            gap_a, gap_b = gap(a), gap(b)
            if gap_b <= 0.0 or objective(b) >= objective(a):
                continue
            share = -gap_a / (gap_b - gap_a)
            value = (1.0 - share) * objective(a) + share * objective(b)
            if value < pair_value:
                pair, pair_value = (a, b), value
    if pair is None:
        return best
    a, b = pair
    low, gap_low = 0.0, gap(a) + 0.5 * tolerance
    high, gap_high = 1.0, gap(b) + 0.5 * tolerance
    kept, mixed = 0, None
    share = -gap_low / (gap_high - gap_low)
    for _ in range(MIXTURE_ITERATIONS):
        plan = _mixed(problem, a, b, share)
        if plan.replay is None or not plan.replay.finished:
            break
        raw = gap(plan)
        kept_reserve = _keeps_reserve(problem, plan)
        if raw <= 0.0 and kept_reserve and (mixed is None or objective(plan) < objective(mixed)):
            mixed = plan
        if -tolerance <= raw <= 0.0:
            break
        value = raw + 0.5 * tolerance
        if value <= 0.0:
            if kept == -1:
                gap_high *= 0.5
            low, gap_low, kept = share, value, -1
        else:
            if kept == 1:
                gap_low *= 0.5
            high, gap_high, kept = share, value, 1
        share = low + (high - low) * (-gap_low) / (gap_high - gap_low)
    if mixed is None or objective(mixed) >= objective(best):
        return best
    return mixed


def _keeps_reserve(problem: _Problem, plan: _Plan) -> bool:
    """True when the plan's replay ends with at least the finish reserve asked for (always
    without one): a mixture's W' at the finish is not held by the DP's terminal cost, as each
    plan's is (`_terminal_cost`), since W' balance (Eq. 10) is not linear in the power."""
    if problem.reserve_node == 0:
        return True
    reserve_j = problem.reserve_node * problem.w_spacing_j - FINISH_RESERVE_MARGIN_J
    return bool(_at_edges(plan.replay, problem.prepared.edges_m)[1][-1] >= reserve_j)


def _mixed(problem: _Problem, a: _Plan, b: _Plan, share: float) -> _Plan:
    """The plan of the powers (1 − share)·u^a + share·u^b, replayed. Its DP states and estimate
    of the finish are the same mixture of theirs; its cost-to-go, bands and multiplier those of
    the plan with the larger share (for the insights)."""
    near = a if share <= 0.5 else b
    path_a, path_b = a.path, b.path

    def mix(first: np.ndarray, second: np.ndarray) -> np.ndarray:
        return (1.0 - share) * first + share * second

    def dp_time_s(plan: _Plan) -> float:
        path = plan.path
        work = float(np.sum(path.power_w * np.diff(path.time_s)))
        return float(path.cost_s[0]) - plan.work_weight_s_per_j * work

    power, elapsed = mix(path_a.power_w, path_b.power_w), mix(path_a.time_s, path_b.time_s)
    cost = np.zeros(elapsed.size)
    cost[0] = mix(dp_time_s(a), dp_time_s(b)) + near.work_weight_s_per_j * float(
        np.sum(power * np.diff(elapsed))
    )
    path = ForwardPath(power, mix(path_a.speed_mps, path_b.speed_mps),
                       mix(path_a.w_j, path_b.w_j), elapsed, cost, power.size)  # fmt: skip
    plan = _replayed(problem, path, near.bands, near.grid_bands, near.cost,
                     near.work_weight_s_per_j, 0, near.notes)  # fmt: skip
    if plan.replay is None or not plan.replay.finished:
        return plan
    work_a, work_b = a.work_j, b.work_j
    segment = abs(b.total_time_s - a.total_time_s) / max(abs(work_a - work_b), 1e-9)
    return plan._replace(
        mixture_weight_s_per_j=float(segment),
        notes=(*near.notes, (
            f"the plan mixes two plans of the DP, {100 * (1 - share):.0f} % of one's power and "
            f"{100 * share:.0f} % of the other's at every step (finishing in "
            f"{a.total_time_s:.1f} s at {a.average_power_w:.1f} W and {b.total_time_s:.1f} s "
            f"at {b.average_power_w:.1f} W): between their multipliers the finish of the plan "
            "of each multiplier jumps past the bound on the DP's grid"
        )),
    )  # fmt: skip


def _fastest_for_bound(problem: _Problem) -> _Plan:
    """The fastest plan (μ = 0) of a problem with a cap or a target, on a narrow band: first on
    the coarse grid (`_coarse_problem`, about 1/15 of a sweep), then on the problem's own grid
    on `COARSE_PATH_SPEED_NODES` around the coarse plan's path (its replay's speeds at this
    grid's edges), widened where the path leaves that band as the search's sweeps are: about
    0.4 of a whole sweep. The whole band's sweep instead (`_plan` without a warm start) where
    there is no coarse grid, where the coarse plan does not finish, or where the fine path
    comes within half a node of the whole band's own edge (where the whole band would be
    widened). The bound's decision, `fastest_time_s` and the plan of a slack bound are this
    plan's, as the search's are plans on narrow bands: on the test courses and the generated
    ones it is the whole band's plan, power for power."""
    coarse = _coarse_problem(problem)
    if coarse is None:
        return _plan(problem, 0.0, None)
    rough = _plan(coarse, 0.0, None)
    if rough.replay is None or not rough.replay.finished:
        return _plan(problem, 0.0, None)._replace(coarse_sweeps=rough.sweeps)
    prepared = problem.prepared
    unwidened = np.ones(prepared.edges_m.size)
    whole = _speed_band(prepared, problem.grid, problem.rider, problem.physiology,
                        problem.power_grid[-1], problem.speed0, unwidened)  # fmt: skip
    speed = _at_edges(rough.replay, prepared.edges_m)[0]
    warm = WarmStart(speed, whole.v_low_mps, whole.v_spacing_mps)
    plan = _plan(problem, 0.0, warm, COARSE_PATH_SPEED_NODES)
    touching = plan.replay is None or not plan.replay.finished
    if touching or _touching_band(plan.path, whole, prepared.edge_cap_mps).any():
        whole_plan = _plan(problem, 0.0, None)
        return whole_plan._replace(
            sweeps=plan.sweeps + whole_plan.sweeps, coarse_sweeps=rough.sweeps
        )
    return plan._replace(coarse_sweeps=rough.sweeps)


COARSE_STEP_FACTOR = 2.0
COARSE_NODES = {"v_nodes": 9, "w_nodes": 9, "u_nodes": 17}
"""The grid of the first search for μ: steps twice as long, 9 speed, 9 W' and 17 power nodes
(at most the problem's own). On the generated courses its μ is within about 5 % of the
`default` grid's, so the fine search starts near the answer and on a narrow band."""


COARSE_TOLERANCE = 3.0
"""The coarse search stops within this many times the tolerance: its μ is only where the fine
search starts, a few per cent from the fine grid's own."""

COARSE_PATH_SPEED_NODES = 10
"""Speed nodes of the first sweep of the fine search, around the coarse plan's path: that path
is within a node of the fine one at most edges, but two or three nodes off at a few (the start,
the finish, the crests)."""

MAX_SLOPE_STEP = 0.3
"""The largest step in log x that the coarse search's slope may take (a factor of 1.35)."""


def _coarse_problem(problem: _Problem) -> _Problem | None:
    """The problem on the coarse grid of `COARSE_NODES`; None for the `paper` scheme, or where
    the coarse grid cannot take the problem."""
    grid = problem.grid
    if grid.scheme == "paper":
        return None
    nodes = {name: min(count, getattr(grid, name)) for name, count in COARSE_NODES.items()}
    coarse = replace(grid, step_m=grid.step_m * COARSE_STEP_FACTOR, **nodes)
    reserve_j = None
    if problem.reserve_node > 0:
        reserve_j = problem.reserve_node * problem.w_spacing_j - FINISH_RESERVE_MARGIN_J
    try:
        prepared = prepare(problem.course, problem.rider, problem.conditions, coarse.step_m,
                           problem.from_distance_m, problem.speed_limits)  # fmt: skip
    except InputError:
        return None
    w_spacing, n_w, reserve_node = _energy_grid(problem.physiology.awc_j, coarse.w_nodes, reserve_j)
    return problem._replace(
        grid=coarse,
        prepared=prepared,
        power_grid=_power_grid(coarse, problem.physiology, prepared, problem.rider),
        w_spacing_j=w_spacing,
        w_nodes=n_w,
        reserve_node=reserve_node,
    )


def _search_on(
    problem: _Problem,
    gap: Callable[[_Plan], float],
    rescaled: Callable[[float, _Plan], float],
    start_w: float,
    *,
    tolerance: float,
    warm: WarmStart | None,
    slope: float | None,
) -> tuple[_Plan | None, int, list[tuple[float, float]], list[_Plan]]:
    """One search of `_search_multiplier` on `problem`'s grid, its first sweep on a narrow band
    around `warm` (the whole band when None), stepping by `slope` (the gap per unit of log x)
    when given: the plan found within the window (None when none was, after
    `MAX_MULTIPLIER_SWEEPS` sweeps or once the bracket is narrower than `MIN_PRICE_BRACKET`),
    the sweeps taken, the (log x, gap) of each plan and the plans that finished."""
    sweeps = 0
    feasible: tuple[float, float] | None = None
    infeasible: tuple[float, float] | None = None
    kept = 0
    price_w = start_w
    seen: list[tuple[float, float]] = []
    tried: list[_Plan] = []
    nodes = SEARCH_SPEED_NODES if warm is None else COARSE_PATH_SPEED_NODES
    for _ in range(MAX_MULTIPLIER_SWEEPS):
        plan = _plan(problem, 0.5 / price_w, warm, nodes)
        nodes = SEARCH_SPEED_NODES
        sweeps += plan.sweeps
        if plan.replay is None or not plan.replay.finished:
            price_w *= 1.5  # crawling until it stalls: too much weight on the work
            continue
        tried.append(plan)
        warm = _warm_start_of(plan)
        raw = gap(plan)
        value = raw + 0.5 * tolerance  # aim at the middle of the window
        seen.append((math.log(price_w), value))
        if -tolerance <= raw <= 0.0:
            return plan, sweeps, seen, tried
        if value <= 0.0:
            if feasible is not None and kept == -1 and infeasible is not None:
                infeasible = (infeasible[0], 0.5 * infeasible[1])
            feasible, kept = (math.log(price_w), value), -1
        else:
            if infeasible is not None and kept == 1 and feasible is not None:
                feasible = (feasible[0], 0.5 * feasible[1])
            infeasible, kept = (math.log(price_w), value), 1
        if feasible is None or infeasible is None:
            model = towards = math.log(rescaled(price_w, plan))
            if slope is not None and slope * (model - seen[-1][0]) * value < 0:
                # the coarse search's slope, where it agrees with the model's direction: the
                # fine plans' gaps jump by about the window's width between near x, too much
                # for a secant through two of them
                step = -value / slope
                model = seen[-1][0] + math.copysign(min(abs(step), MAX_SLOPE_STEP), step)
            elif len(seen) >= 2 and seen[-1][0] != seen[-2][0]:
                (x_0, g_0), (x_1, g_1) = seen[-2], seen[-1]
                # the secant's step; on a plateau of the gap (the same plan again) twice the last
                step = -g_1 * (x_1 - x_0) / (g_1 - g_0) if g_1 != g_0 else 2.0 * (x_1 - x_0)
                # at least the model's step in its direction, at most four times the last (a
                # longer secant step, where the gap hardly moves, is cut to that, not dropped)
                if (model - x_1) * step > 0.0:
                    step = math.copysign(min(abs(step), 4.0 * abs(x_1 - x_0)), step)
                    model = x_1 + (step if abs(step) > abs(model - x_1) else model - x_1)
            step = model - seen[-1][0]
            if abs(step) < MIN_PRICE_STEP:
                # a slope across a jump of the gap is steep: step at least past the plan's own
                direction = step if step != 0.0 else towards - seen[-1][0]
                model = seen[-1][0] + math.copysign(MIN_PRICE_STEP, direction)
            price_w = math.exp(model)
            continue
        (x_ok, g_ok), (x_bad, g_bad) = feasible, infeasible
        if abs(x_bad - x_ok) < MIN_PRICE_BRACKET:
            break
        price_w = math.exp(x_ok + (x_bad - x_ok) * (-g_ok) / (g_bad - g_ok))
    return None, sweeps, seen, tried


def _warm_start_of(plan: _Plan) -> WarmStart:
    low, spacing = plan.grid_bands
    return WarmStart(plan.path.speed_mps, low, spacing)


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
            "v_mps": problem.speed0,
            "w_j": problem.w_start,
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


def _paper_powers(grid: SolverGrid) -> np.ndarray:
    return np.linspace(0.0, grid.paper_u_max_w, grid.u_nodes)


def _paper_band(prepared: PreparedCourse, grid: SolverGrid) -> SpeedBand:
    n = prepared.edges_m.size
    spacing = (grid.paper_v_max_mps - grid.paper_v_min_mps) / (grid.v_nodes - 1)
    return SpeedBand(np.full(n, grid.paper_v_min_mps), np.full(n, spacing), grid.v_nodes)


def _solve_paper(
    prepared, grid, rider_numbers, physiology_numbers, problem=None, work_weight=0.0
) -> np.ndarray:
    """The paper's backward sweep; the W' grid and finish reserve of `problem` when given."""
    n = prepared.edges_m.size
    if problem is None:
        w_nodes = np.linspace(0.0, physiology_numbers.awc_j, grid.w_nodes)
        cost = np.empty((n, grid.v_nodes, grid.w_nodes))
        cost[-1] = 0.0
    else:
        w_nodes = np.arange(problem.w_nodes) * problem.w_spacing_j
        cost = np.empty((n, grid.v_nodes, problem.w_nodes))
        cost[-1] = _terminal_cost(problem, grid.v_nodes)
    backward_paper(
        cost,
        np.linspace(grid.paper_v_min_mps, grid.paper_v_max_mps, grid.v_nodes),
        w_nodes,
        _paper_powers(grid),
        np.diff(prepared.edges_m),
        prepared.step_resistance_n,
        prepared.step_drag_kg_m,
        prepared.step_headwind_mps,
        rider_numbers,
        physiology_numbers,
        float(work_weight),
        _step_caps(prepared),
        prepared.edge_cap_mps[1:].copy(),
        float(prepared.spin_out_mps),
    )
    return cost


def _step_caps(prepared: PreparedCourse) -> np.ndarray:
    """The least cap of each step's pieces (∞: none)."""
    used = np.arange(prepared.piece_cap_mps.shape[1]) < prepared.piece_count[:, None]
    return np.where(used, prepared.piece_cap_mps, np.inf).min(axis=1)


def _solve_rk4(problem: _Problem, bands, work_weight: float) -> np.ndarray:
    """The RK4 backward sweep on `bands` from the terminal cost (`_terminal_cost`)."""
    prepared, grid, power_grid = problem.prepared, problem.grid, problem.power_grid
    n_v = bands.nodes
    cost = np.empty((prepared.edges_m.size, n_v, problem.w_nodes))
    cost[-1] = _terminal_cost(problem, n_v)
    backward_rk4(
        cost,
        bands[0],
        bands[1],
        problem.w_spacing_j,
        power_grid,
        float(power_grid[1] - power_grid[0]),
        grid.refine_iterations,
        np.diff(prepared.edges_m),
        prepared.step_resistance_n,
        prepared.step_drag_kg_m,
        prepared.step_headwind_mps,
        _pieces(prepared),
        problem.bike,
        problem.athlete,
        Numerics(grid.max_substep_m, STALL_SPEED_MPS, float(work_weight), prepared.spin_out_mps),
    )
    return cost


class SpeedBand(NamedTuple):
    """The speed nodes of every step edge k: v = v_low[k] + i·v_spacing[k], i < `nodes`."""

    v_low_mps: np.ndarray
    v_spacing_mps: np.ndarray
    nodes: int


def _power_grid(
    grid: SolverGrid, physiology: Physiology, prepared: PreparedCourse, rider: Rider
) -> np.ndarray:
    """Uniform powers on [0, u_cap]: u_cap = min(max_power, CP + alpha·AWC), or without alpha
    the power that would empty a full tank on the fastest step."""
    if physiology.alpha_per_s is not None:
        cap = power_limit_w(physiology.awc_j, physiology)
    else:
        fastest = 25.0 / float(np.min(np.diff(prepared.edges_m)))
        cap = physiology.cp_w + physiology.awc_j * fastest
        if physiology.max_power_w is not None:
            cap = min(cap, physiology.max_power_w)
    cap = max(cap, physiology.cp_w * 1.05) if physiology.max_power_w is None else cap
    return np.linspace(0.0, cap, grid.u_nodes)


def _speed_band(
    prepared: PreparedCourse,
    grid: SolverGrid,
    rider: Rider,
    physiology: Physiology,
    cap_w: float,
    speed0: float,
    widen: np.ndarray,
) -> SpeedBand:
    """Per-edge speed grids (low, spacing) from the steady speeds within ±SPEED_WINDOW_M."""
    n_steps = prepared.edges_m.size - 1
    efficiency = rider.drivetrain_efficiency
    slow = np.empty(n_steps)
    fast = np.empty(n_steps)
    low_power = min(physiology.cp_w, cap_w)
    for k in range(n_steps):
        count = prepared.piece_count[k]
        slow_k, fast_k = math.inf, 0.0
        for p in range(count):
            args = (
                efficiency,
                prepared.piece_resistance_n[k, p],
                prepared.piece_drag_kg_m[k, p],
                prepared.piece_headwind_mps[k, p],
            )
            slow_k = min(slow_k, steady_speed_from_forces_mps(low_power, *args))
            fast_k = max(fast_k, steady_speed_from_forces_mps(cap_w, *args))
        slow[k], fast[k] = slow_k, min(fast_k, 60.0)
    middle = 0.5 * (prepared.edges_m[:-1] + prepared.edges_m[1:])
    low = np.empty(n_steps + 1)
    high = np.empty(n_steps + 1)
    for k, edge in enumerate(prepared.edges_m):
        near = np.abs(middle - edge) <= SPEED_WINDOW_M + 0.5 * grid.step_m
        near[min(k, n_steps - 1)] = True
        low[k] = max(STALL_SPEED_MPS, LOW_SPEED_FACTOR * slow[near].min())
        high[k] = HIGH_SPEED_FACTOR * fast[near].max() + HIGH_SPEED_MARGIN_MPS
    centre = 0.5 * (low + high)
    half = 0.5 * (high - low) * widen
    low = np.maximum(STALL_SPEED_MPS, centre - half)
    high = centre + half
    # no node above the speed cap an edge is reached at, and room below it to slow into it
    high = np.minimum(high, prepared.edge_cap_mps)
    low = np.maximum(STALL_SPEED_MPS, np.minimum(low, LOW_SPEED_FACTOR * prepared.edge_cap_mps))
    low[0] = min(low[0], speed0)
    high[0] = max(high[0], speed0)
    high = np.maximum(high, low + 1.0)
    return SpeedBand(low, (high - low) / (grid.v_nodes - 1), grid.v_nodes)


def _pieces(prepared: PreparedCourse) -> CoursePieces:
    return CoursePieces(
        length_m=prepared.piece_length_m,
        resistance_n=prepared.piece_resistance_n,
        drag_kg_m=prepared.piece_drag_kg_m,
        headwind_mps=prepared.piece_headwind_mps,
        count=prepared.piece_count,
        extra_power_w=(
            np.zeros(prepared.piece_count.size)
            if prepared.extra_power_w is None
            else prepared.extra_power_w
        ),
        cap_mps=prepared.piece_cap_mps,
    )


class ForwardPath(NamedTuple):
    """The forward sweep from the start state: N powers, the N + 1 edge states it leads to
    (speed, W' balance, elapsed time, the DP's cost-to-go there), and how many steps it reached
    (N when it finished)."""

    power_w: np.ndarray
    speed_mps: np.ndarray
    w_j: np.ndarray
    time_s: np.ndarray
    cost_s: np.ndarray
    reached: int


def _forward(
    problem: _Problem, bands: SpeedBand, cost: np.ndarray, work_weight: float
) -> ForwardPath:
    """The forward sweep from the start state on the cost-to-go `cost`."""
    prepared, grid, powers = problem.prepared, problem.grid, problem.power_grid
    n_steps = prepared.edges_m.size - 1
    power = np.zeros(n_steps)
    speed = np.zeros(n_steps + 1)
    w = np.zeros(n_steps + 1)
    elapsed = np.zeros(n_steps + 1)
    cost_along = np.zeros(n_steps + 1)
    refine = grid.refine_iterations if grid.scheme == "rk4" else 0
    reached = forward_rk4(
        problem.speed0,
        problem.w_start,
        cost,
        bands.v_low_mps,
        bands.v_spacing_mps,
        problem.w_spacing_j,
        powers,
        float(powers[1] - powers[0]),
        refine,
        np.diff(prepared.edges_m),
        prepared.step_resistance_n,
        prepared.step_drag_kg_m,
        prepared.step_headwind_mps,
        _pieces(prepared),
        problem.bike,
        problem.athlete,
        Numerics(grid.max_substep_m, STALL_SPEED_MPS, float(work_weight), prepared.spin_out_mps),
        power,
        speed,
        w,
        elapsed,
        cost_along,
    )
    return ForwardPath(power, speed, w, elapsed, cost_along, int(reached))


def _touching_near_band(
    path: ForwardPath, bands: SpeedBand, grid_bands: tuple[np.ndarray, np.ndarray], v_nodes: int
) -> np.ndarray:
    """`_touching_band` for a narrow band cut from a grid of `v_nodes`: an edge of the narrow
    band that is the grid's own edge does not count (the whole grid ends there too)."""
    speed = path.speed_mps
    low, spacing = bands.v_low_mps, bands.v_spacing_mps
    first = np.round((low - grid_bands[0]) / spacing)
    high = low + spacing * (bands.nodes - 1)
    below = (speed < low + 0.5 * spacing) & (first > 0)
    above = (speed > high - 0.5 * spacing) & (first + bands.nodes < v_nodes)
    touching = below | above
    touching[0] = False
    return touching


def _touching_band(path: ForwardPath, bands: SpeedBand, edge_cap_mps: np.ndarray) -> np.ndarray:
    """Edges (after the start) where the forward path lies within half a node of its band (the
    top of a band at the edge's speed cap does not count: no speed lies above it)."""
    speed = path.speed_mps
    low, spacing = bands.v_low_mps, bands.v_spacing_mps
    high = low + spacing * (bands.nodes - 1)
    below_cap = high < edge_cap_mps * (1.0 - 1e-9)
    touching = (speed < low + 0.5 * spacing) | ((speed > high - 0.5 * spacing) & below_cap)
    touching[0] = False
    return touching


def _unfinishable_at(prepared: PreparedCourse, cost: np.ndarray, reached: int) -> float:
    """Where the finish becomes unreachable: the last edge at which every state is infeasible,
    else the steepest piece after the point the forward path reached."""
    blocked = np.flatnonzero((cost >= FEASIBLE_BELOW_S).all(axis=(1, 2)))
    step = int(blocked.max()) if blocked.size else reached
    step = min(step, prepared.piece_count.size - 1)
    steepest = int(np.argmax(prepared.piece_resistance_n[step, : prepared.piece_count[step]]))
    return float(prepared.edges_m[step] + prepared.piece_length_m[step, :steepest].sum())


def _at_edges(replay, edges_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    at = np.searchsorted(replay.distance_m, edges_m - 1e-6)
    at = np.clip(at, 0, replay.distance_m.size - 1)
    return replay.speed_mps[at].copy(), replay.w_j[at].copy(), replay.time_s[at].copy()


def classify_modes(
    power_w: np.ndarray, speed_mps: np.ndarray, w_j: np.ndarray, physiology: Physiology
) -> tuple[str, ...]:
    """The Eq. (34) mode of every step (module docstring) from its power and edge states."""
    cp = physiology.cp_w
    modes = []
    for k, u in enumerate(power_w):
        limit = power_limit_w(min(w_j[k], w_j[k + 1]), physiology)
        change = abs(speed_mps[k + 1] - speed_mps[k]) / max(
            0.5 * (speed_mps[k + 1] + speed_mps[k]), 1e-9
        )
        if u >= (1.0 - MODE_LIMIT_FRACTION) * limit:
            modes.append("max")
        elif u <= MODE_CP_FRACTION * cp:
            modes.append("coast")
        elif abs(u - cp) <= MODE_CP_FRACTION * cp:
            modes.append("cp")
        elif change <= MODE_SINGULAR_SPEED_FRACTION:
            modes.append("singular")
        elif u < cp:
            modes.append("recover")
        else:
            modes.append("max" if limit - u < u - cp else "singular")
    return tuple(modes)
