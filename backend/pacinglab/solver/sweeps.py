"""The DP's sweeps behind typed wrappers: the backward sweep (Bellman, Eq. 39-40, the kernels of
`pacinglab.solver.dp`: the paper's Euler and nearest node, or RK4 on an adaptive band), the
forward sweep from the exact start state, the replay of the chosen plan with the accurate
simulator (`pacinglab.physics.simulate.simulate`) and the warm starts that sweep a narrow band
around a nearby path.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.descents import SPIN_OUT_TAPER_MPS, SpeedLimits
from pacinglab.physics.simulate import STALL_SPEED_MPS, PowerPlan, simulate
from pacinglab.solver.dp import (
    FEASIBLE_BELOW_S,
    INFEASIBLE_S,
    Numerics,
    backward_paper,
    backward_rk4,
    forward_rk4,
)
from pacinglab.solver.grid import (
    BAND_WIDENING,
    FINISH_RESERVE_MARGIN_J,
    MAX_BAND_WIDENINGS,
    SpeedBand,
    _paper_powers,
)
from pacinglab.solver.prepare import (
    PreparedCourse,
    _paper_band,
    _pieces,
    _Problem,
    _speed_band,
    _step_caps,
)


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
                        problem.power_grid[-1], problem.v0_mps,
                        np.ones(problem.prepared.edges_m.size))  # fmt: skip
    high = bands.v_low_mps + bands.v_spacing_mps * (bands.nodes - 1)
    braked = _replayed(problem, free.path, bands, bands, free.cost, 0.0, 0, ()).replay
    speed = _at_edges(braked, problem.prepared.edges_m)[0]
    speed = np.clip(speed, bands.v_low_mps, high)
    return WarmStart(speed, bands.v_low_mps, bands.v_spacing_mps)


def _terminal_cost(problem: _Problem, n_v: int) -> np.ndarray:
    """J_N(v, w): 0 at and above the finish reserve's node, infeasible below it."""
    terminal = np.zeros((n_v, problem.w_nodes))
    terminal[:, : problem.reserve_node] = INFEASIBLE_S
    return terminal


def _plan(
    problem: _Problem,
    work_weight_s_per_j: float,
    warm_start: WarmStart | None,
    near_nodes: int = NEAR_SPEED_NODES,
) -> _Plan:
    """The DP plan at multiplier μ = `work_weight_s_per_j` and its replay: on a narrow band around
    `warm_start`'s path when given (the whole grid where the path comes near that band's
    edge), else on the whole band, widened where the path reaches it."""
    grid, prepared = problem.grid, problem.prepared
    if grid.scheme == "paper":
        bands = _paper_band(prepared, grid)
        cost = _solve_paper(problem, work_weight_s_per_j)
        path = _forward(problem, bands, cost, work_weight_s_per_j)
        return _replayed(problem, path, bands, bands, cost, work_weight_s_per_j, 1, ())
    sweeps = 0
    if warm_start is not None and warm_start.v_low_mps.size == prepared.edges_m.size:
        grid_bands = (warm_start.v_low_mps, warm_start.v_spacing_mps)
        near = warm_start
        for attempt in range(NEAR_ATTEMPTS):
            bands = _near_band(near, grid.v_nodes, near_nodes * 2**attempt)
            cost = _solve_rk4(problem, bands, work_weight_s_per_j)
            path = _forward(problem, bands, cost, work_weight_s_per_j)
            sweeps += 1
            if path.reached < path.power_w.size:
                near = warm_start  # fell below the band: wider, around the base path
                continue
            if not _touching_near_band(path, bands, grid_bands, grid.v_nodes).any():
                return _replayed(
                    problem, path, bands, grid_bands, cost, work_weight_s_per_j, sweeps, ()
                )
            near = WarmStart(path.speed_mps, *grid_bands)  # follow the path, on a wider band
    notes: list[str] = []
    widen = np.ones(prepared.edges_m.size)
    for attempt in range(MAX_BAND_WIDENINGS + 1):
        bands = _speed_band(prepared, grid, problem.rider, problem.physiology,
                            problem.power_grid[-1], problem.v0_mps, widen)  # fmt: skip
        cost = _solve_rk4(problem, bands, work_weight_s_per_j)
        path = _forward(problem, bands, cost, work_weight_s_per_j)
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
    return _replayed(problem, path, bands, bands, cost, work_weight_s_per_j, sweeps, tuple(notes))


def _near_band(warm_start: WarmStart, v_nodes: int, count: int) -> SpeedBand:
    """`count` nodes of the warm start's grid at each edge, its path's cell in the middle."""
    low, spacing = warm_start.v_low_mps, warm_start.v_spacing_mps
    count = min(count, v_nodes)
    below = np.floor((warm_start.speed_mps - low) / spacing)
    first = np.clip(below - (count // 2 - 1), 0, v_nodes - count)
    return SpeedBand(low + first * spacing, spacing.copy(), count)


def _replayed(problem, path, bands, grid_bands, cost, work_weight_s_per_j, sweeps, notes) -> _Plan:
    """The plan of a forward path, replayed by the accurate simulator."""
    replay, edge_time = None, np.zeros(path.time_s.size)
    if path.reached == path.power_w.size:
        replay = simulate(
            problem.course,
            problem.rider,
            problem.physiology,
            PowerPlan(distance_m=problem.prepared.edges_m.copy(), power_w=path.power_w.copy()),
            conditions=problem.conditions,
            v0_mps=problem.v0_mps,
            w0_j=problem.w0_j,
            start_distance_m=problem.from_distance_m,
            enforce_power_limit=True,
            speed_limits=problem.speed_limits,
        )
        edge_time = _at_edges(replay, problem.prepared.edges_m)[2]
    whole = (grid_bands[0], grid_bands[1])
    return _Plan(
        path, bands, whole, cost, replay, edge_time, float(work_weight_s_per_j), sweeps, notes
    )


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


def _warm_start_of(plan: _Plan) -> WarmStart:
    low, spacing = plan.grid_bands
    return WarmStart(plan.path.speed_mps, low, spacing)


def _solve_paper(problem: _Problem, work_weight_s_per_j: float = 0.0) -> np.ndarray:
    """The paper's backward sweep (Euler, nearest node, Section VII) on `problem`'s W' grid from
    its terminal cost (`_terminal_cost`: the finish reserve)."""
    prepared, grid = problem.prepared, problem.grid
    n = prepared.edges_m.size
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
        problem.bike,
        problem.athlete,
        float(work_weight_s_per_j),
        _step_caps(prepared),
        prepared.edge_cap_mps[1:].copy(),
        float(prepared.spin_out_mps),
    )
    return cost


def _solve_rk4(problem: _Problem, bands, work_weight_s_per_j: float) -> np.ndarray:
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
        *_course_and_rider(problem, work_weight_s_per_j),
    )
    return cost


def _course_and_rider(problem: _Problem, work_weight_s_per_j: float) -> tuple:
    """The arguments both RK4 sweeps (`backward_rk4`, `forward_rk4`) take after their grid:
    the steps and their forces, the course pieces, the rider's and the athlete's numbers and
    the numerics at the multiplier μ."""
    prepared, grid = problem.prepared, problem.grid
    return (
        np.diff(prepared.edges_m),
        prepared.step_resistance_n,
        prepared.step_drag_kg_m,
        prepared.step_headwind_mps,
        _pieces(prepared),
        problem.bike,
        problem.athlete,
        Numerics(
            grid.max_substep_m, STALL_SPEED_MPS, float(work_weight_s_per_j), prepared.spin_out_mps
        ),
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
    problem: _Problem, bands: SpeedBand, cost: np.ndarray, work_weight_s_per_j: float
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
        problem.v0_mps,
        problem.w0_j,
        cost,
        bands.v_low_mps,
        bands.v_spacing_mps,
        problem.w_spacing_j,
        powers,
        float(powers[1] - powers[0]),
        refine,
        *_course_and_rider(problem, work_weight_s_per_j),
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
