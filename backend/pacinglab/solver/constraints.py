"""The constrained plans (`reserve_j`, `max_avg_power_w`, `target_time_s`) as constraints of the
same DP.

Constrained plans are constraints of the same DP: a finish reserve w_N ≥ R is a terminal cost
infinite below R (on a W' grid with R as a node); a cap on the average power and a target time
minimise t_f + μ·W (W the work) with the multiplier μ found by a search, exact by Everett's
theorem (the plan of μ is the fastest with no more work, and the least work in no more time).
A warm start (`WarmStart`: a nearby solution's path and speed grid, as for the what-ifs of
`pacinglab.solver.sensitivity` and the search's later μ) sweeps a narrow band of speed nodes around
that path, widening it where the new path leaves it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from pacinglab.errors import InputError
from pacinglab.solver.grid import (
    FINISH_RESERVE_MARGIN_J,
    _energy_grid,
)
from pacinglab.solver.prepare import (
    _power_grid,
    _Problem,
    _speed_band,
    prepare,
)
from pacinglab.solver.sweeps import (
    ForwardPath,
    WarmStart,
    _at_edges,
    _Plan,
    _plan,
    _replayed,
    _touching_band,
    _warm_start_of,
)
from pacinglab.text import clock_text

MAX_MULTIPLIER_SWEEPS = 12
"""The most sweeps the search for the multiplier μ of a work bound may take."""


AVERAGE_POWER_TOLERANCE_W = 1.0


TARGET_TIME_TOLERANCE_S = 0.5


TARGET_TIME_TOLERANCE_FRACTION = 1e-3
"""The search for μ stops at a plan within this of the bound, on its side: an average power in
[cap − 1 W, cap], a finish time in [T − max(0.5 s, 0.1 % of T), T]. The DP itself is accurate
to about 0.1 % of the time (`pacinglab.solver.dp.STEADY_TOLERANCE`), and its (t, W) move in
small jumps as μ changes, so a tighter bound only costs sweeps."""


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
                        problem.power_grid[-1], problem.v0_mps, unwidened)  # fmt: skip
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
