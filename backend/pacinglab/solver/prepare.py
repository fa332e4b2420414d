"""A pacing problem prepared for the DP: the course cut into steps at the grid's spacing, the
forces of Eq. (9) on every piece of each step, the speed caps on them, the speed band of each
edge and the powers to try, and the start state checked by the rules every request is checked by
(`pacinglab.ranges`).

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
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.descents import SpeedLimits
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
from pacinglab.physics.simulate import STALL_SPEED_MPS
from pacinglab.ranges import (
    check_reserve,
    check_start_energy,
    check_start_point,
    check_start_speed,
)
from pacinglab.solver.dp import (
    LIMIT_MARGIN_W,
    RESERVE_J,
    CoursePieces,
)
from pacinglab.solver.grid import (
    EDGE_SNAP_FRACTION,
    HIGH_SPEED_FACTOR,
    HIGH_SPEED_MARGIN_MPS,
    LOW_SPEED_FACTOR,
    SPEED_WINDOW_M,
    SolverGrid,
    SpeedBand,
    _energy_grid,
    _paper_powers,
)
from pacinglab.solver.problem import PacingProblem

LIMIT_NOTE_W = 1.0
"""Cuts by the replay's power limit smaller than this are not noted."""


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
    v0_mps: float
    w0_j: float
    from_distance_m: float
    w_spacing_j: float
    w_nodes: int
    reserve_node: int
    speed_limits: SpeedLimits | None = None


def _problem(problem: PacingProblem, grid: SolverGrid, reserve_j: float | None) -> _Problem:
    """`problem` checked (by the rules every request is checked by, `pacinglab.ranges`) and
    prepared on `grid` with the finish reserve `reserve_j`: InputError for what the solver
    cannot take."""
    course, rider, physiology = problem.course, problem.rider, problem.physiology
    check_physiology(physiology)
    course_m = np.asarray(course.distance_m, dtype=np.float64)
    if course_m.ndim != 1 or course_m.size < 2 or np.any(np.diff(course_m) <= 0):
        raise InputError("a course needs at least two points with increasing distance")
    start = problem.start
    from_distance_m = check_start_point(start.distance_m, float(course_m[0]), float(course_m[-1]))
    v0_mps = check_start_speed(start.speed_mps)
    awc_j = float(physiology.awc_j)
    w0_j = check_start_energy(start.w_j, awc_j)
    if reserve_j is not None:
        check_reserve(reserve_j, awc_j)
    prepared = prepare(
        course, rider, problem.conditions, grid.step_m, from_distance_m, problem.speed_limits
    )
    w_spacing, n_w, reserve_node = _energy_grid(awc_j, grid.w_nodes, reserve_j)
    return _Problem(
        course=course,
        rider=rider,
        physiology=physiology,
        conditions=problem.conditions,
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
        v0_mps=v0_mps,
        w0_j=w0_j,
        from_distance_m=from_distance_m,
        w_spacing_j=w_spacing,
        w_nodes=n_w,
        reserve_node=reserve_node,
        speed_limits=problem.speed_limits,
    )


def _paper_band(prepared: PreparedCourse, grid: SolverGrid) -> SpeedBand:
    n = prepared.edges_m.size
    spacing = (grid.paper_v_max_mps - grid.paper_v_min_mps) / (grid.v_nodes - 1)
    return SpeedBand(np.full(n, grid.paper_v_min_mps), np.full(n, spacing), grid.v_nodes)


def _step_caps(prepared: PreparedCourse) -> np.ndarray:
    """The least cap of each step's pieces (∞: none)."""
    used = np.arange(prepared.piece_cap_mps.shape[1]) < prepared.piece_count[:, None]
    return np.where(used, prepared.piece_cap_mps, np.inf).min(axis=1)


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
