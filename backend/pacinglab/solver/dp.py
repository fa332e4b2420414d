"""Numba kernels of the minimum-time dynamic programme (the paper's Eq. 35-40).

Distance is the independent variable (Section VII): the course is cut into N steps of about
Δs, and on step k the pedal power u is constant. The state at edge k is (v, w). The Bellman
recursion (Eq. 39-40) on the cost J_N = Σ Δt_k (Eq. 38) is

    J_N(v, w) = 0,
    J_k(v, w) = min over admissible u of  Δt_k(v, u) + J_{k+1}(v_{k+1}(v, u), w_{k+1}(v, w, u)),

where admissible means 0 ≤ u ≤ max_power, w_{k+1} ≥ 0 and, above CP, u ≤ CP + alpha·w_{k+1}
(Eq. 5 at the step's end: w falls during a step above CP, so the limit is lowest there and a
constant power that meets it there meets it on the whole step). The rk4 kernels plan with a
margin, u ≤ CP + alpha·w_{k+1} − `LIMIT_MARGIN_W` and w_{k+1} ≥ `RESERVE_J` after a step that
spends W', so that the plan as written and ridden by the simulator never reaches the limit.

Constrained plans (`pacinglab.solver.solve`) use the same recursion with two generalisations:
a terminal cost J_N(v, w) = INFEASIBLE_S below a finish reserve R (w_N ≥ R, on a w grid that has
R as a node, so that the bilinear rule below makes it exact), and a step cost
Δt_k·(1 + μ·u), whose sum is t_f + μ·W with W = Σ u·Δt the work (`Numerics.work_weight_s_per_j`,
the Lagrange multiplier of a bound on the work or the average power).

Two transition schemes:

* `rk4` (the `default` and `fine` presets): dt/ds = 1/v and dv/ds = f₂/v (Eq. 8-9) integrated
  with classical Runge–Kutta through every course section the step spans (the grade is the
  course's own on each piece, never averaged), sub-steps at most `max_substep_m` long and short
  enough that v changes by at most 20 % per sub-step (the start from 1 m/s) and that
  |∂(dv/ds)/∂v|·h ≤ 1 (stability near the slow equilibrium on a steep climb). w follows Eq. (10)
  exactly, w_{k+1} = min(AWC, w + f₃(u)·Δt), because u is constant on the step. J_{k+1} is
  interpolated bilinearly in (v, w) on a per-step speed grid. The admissible controls at each
  state are a uniform power grid on [0, u_cap] together with the modes of Eq. (34): u = 0,
  u = CP, the power that holds the current speed (Eq. 33) and the limit u_max(w) itself; the best
  of them is then refined by a golden-section search over the neighbouring grid interval.
* `paper` (the `paper` preset, Section VII verbatim): one explicit Euler step per Δs (Eq. 35-37)
  on the step's length-weighted force, a fixed grid of speeds and energies, the next state
  rounded to the nearest node, the limit u ≤ CP + alpha·w checked at the step's start. Because
  Δt = Δs/v does not depend on u, J_k is non-increasing in w (more energy never shrinks the
  admissible set, and w_{k+1} and the rounding are monotone in w); so of all powers that land on
  the same speed node only the one leaving the most energy can be optimal: the lowest of the
  group, or the lowest at or above CP (where Eq. 10 jumps). The kernel evaluates only those,
  about 2·n_v of the n_u powers, and returns exactly the brute-force value function.

The marginal values of a solved plan (`marginal_values`, `pacinglab.solver.insights`) are read
from the same cost-to-go along the forward path: its slope in w (the co-state λ₃ of Eq. 20)
and, by the envelope theorem, each step's cost's derivative in a power that moves the bicycle
at no cost in W' (`CoursePieces.extra_power_w`, 0 in every solve of a real ride).

Infeasible states (the tank empty, the speed below the stall floor, or below a step's speed
grid) carry the cost `INFEASIBLE_S`, a finite number, so that no NaN can arise.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from pacinglab.physics.descents import SPIN_OUT_TAPER_MPS, propulsive_power_w
from pacinglab.physics.dynamics import (
    PhysiologyNumbers,
    RiderNumbers,
    acceleration_from_forces_mps2,
)
from pacinglab.physiology.energy import energy_rate_from_power_w, power_available_from_w

__all__ = [
    "CoursePieces",
    "Numerics",
    "PhysiologyNumbers",
    "RiderNumbers",
    "backward_paper",
    "backward_rk4",
    "forward_rk4",
    "marginal_values",
]

INFEASIBLE_S = 1.0e30
"""Cost-to-go of a state from which the finish cannot be reached (s)."""

FEASIBLE_BELOW_S = 1.0e29
"""Costs at or above this are infeasible."""

LIMIT_MARGIN_W = 0.5
"""The plan stays this far below the power limit of Eq. (5) at each step's end, so that the
plan as written (powers rounded down, distances to 0.1 m) and ridden by the simulator never
asks for more than the limit: 0.5 W is about 11 J of W' at alpha = 0.044 1/s and costs about
0.01 % of the finish time."""

RESERVE_J = 10.0
"""A step that spends W' ends with at least this much left (Eq. 10 and w ≥ 0 with a margin):
without alpha the tank is the only limit, and the written plan must not empty it."""


class CoursePieces(NamedTuple):
    """The course pieces of every step (`PreparedCourse`): (N, K) lengths, resistances, ½ρCdA,
    headwinds and speed caps (∞: none; `pacinglab.physics.descents`), how many of the K
    columns each step uses, and (N) a power added at the pedals on each step that costs no W'
    (0 for a real ride; the check of `pacinglab.solver.insights` re-solves with ±5 W over one
    kilometre)."""

    length_m: np.ndarray
    resistance_n: np.ndarray
    drag_kg_m: np.ndarray
    headwind_mps: np.ndarray
    count: np.ndarray
    extra_power_w: np.ndarray
    cap_mps: np.ndarray


class SpeedGrid(NamedTuple):
    """The (v, w) nodes of one step edge: v = v_low + i·v_spacing, w = j·w_spacing."""

    v_low_mps: float
    v_spacing_mps: float
    w_spacing_j: float


class Numerics(NamedTuple):
    """The RK4 transition's longest sub-step, the stall floor of the speed and the weight μ of
    the work in the cost (s/J): each step costs Δt·(1 + μ·u), Σ = t_f + μ·W (0: the minimum
    time of Eq. 38; a positive μ is the Lagrange multiplier of a work or average-power bound);
    the spin-out speed above which pedalling adds no propulsion (∞: none)."""

    max_substep_m: float
    floor_mps: float
    work_weight_s_per_j: float = 0.0
    spin_out_mps: float = math.inf


_GOLDEN = 0.6180339887498949
_MAX_RELATIVE_SPEED_CHANGE = 0.2
_MAX_STIFFNESS_STEP = 1.0
_MIN_SUBSTEP_M = 1e-7
"""The shortest RK4 sub-step: from a standing start at 0.1 m/s at 2 kW the 20 % rule asks for
about 7e-6 m; the sub-steps then grow geometrically with the speed."""


# ---------------------------------------------------------------- transitions


@njit(cache=True, nogil=True)
def _advance(
    speed_mps,
    power_w,
    step,
    piece_length_m,
    piece_resistance_n,
    piece_drag_kg_m,
    piece_headwind_mps,
    piece_count,
    efficiency,
    effective_mass_kg,
    max_substep_m,
    floor_mps,
    piece_cap_mps,
    spin_out_mps,
):
    """RK4 in distance over step `step` at constant power: returns (v at the step's end, Δt).

    v = −1 marks a stall: the speed below `floor_mps` while slowing down (the simulator's
    rule), so a standing start below the floor that accelerates is ridden, not refused.
    A piece's speed cap is kept by braking: the speed entering it above the cap falls to the
    cap, a sub-step ending above it ends at it, and at the cap with the road still
    accelerating the rider rides the rest of the piece at the cap. The propulsion fades out
    at the spin-out speed (`propulsive_power_w`)."""
    v = speed_mps
    t = 0.0
    for p in range(piece_count[step]):
        length = piece_length_m[step, p]
        resist = piece_resistance_n[step, p]
        drag = piece_drag_kg_m[step, p]
        wind = piece_headwind_mps[step, p]
        cap = piece_cap_mps[step, p]
        if v > cap:
            v = cap
        done = 0.0
        while length - done > 1e-9:
            k1v = (
                acceleration_from_forces_mps2(
                    propulsive_power_w(power_w, v, spin_out_mps),
                    v, efficiency, effective_mass_kg, resist, drag, wind,
                )
                / v
            )  # fmt: skip
            if v < floor_mps and k1v < 0.0:
                return -1.0, t
            if v >= cap and k1v >= 0.0:
                t += (length - done) / v
                break
            h = min(length - done, max_substep_m)
            if abs(k1v) * h > _MAX_RELATIVE_SPEED_CHANGE * v:
                h = max(_MAX_RELATIVE_SPEED_CHANGE * v / abs(k1v), _MIN_SUBSTEP_M)
            # |∂(dv/ds)/∂v|·h ≤ 1 keeps RK4 stable near the slow equilibrium of a climb.
            pushed_w = propulsive_power_w(power_w, v, spin_out_mps)
            stiffness = (
                abs(-2.0 * efficiency * pushed_w / (v * v * v) + resist / (v * v) - drag)
                / effective_mass_kg
            )
            if pushed_w != power_w:  # fading out: d(propulsion)/dv = −u/taper
                stiffness += efficiency * power_w / (SPIN_OUT_TAPER_MPS * v * v) / effective_mass_kg
            if stiffness * h > _MAX_STIFFNESS_STEP:
                h = max(_MAX_STIFFNESS_STEP / stiffness, _MIN_SUBSTEP_M)
            h = min(h, length - done)
            v2 = v + 0.5 * h * k1v
            if v2 <= 0.0:
                return -1.0, t
            k2v = (
                acceleration_from_forces_mps2(
                    propulsive_power_w(power_w, v2, spin_out_mps),
                    v2, efficiency, effective_mass_kg, resist, drag, wind,
                )
                / v2
            )  # fmt: skip
            v3 = v + 0.5 * h * k2v
            if v3 <= 0.0:
                return -1.0, t
            k3v = (
                acceleration_from_forces_mps2(
                    propulsive_power_w(power_w, v3, spin_out_mps),
                    v3, efficiency, effective_mass_kg, resist, drag, wind,
                )
                / v3
            )  # fmt: skip
            v4 = v + h * k3v
            if v4 <= 0.0:
                return -1.0, t
            k4v = (
                acceleration_from_forces_mps2(
                    propulsive_power_w(power_w, v4, spin_out_mps),
                    v4, efficiency, effective_mass_kg, resist, drag, wind,
                )
                / v4
            )  # fmt: skip
            t += h / 6.0 * (1.0 / v + 2.0 / v2 + 2.0 / v3 + 1.0 / v4)
            v = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            if v <= 0.0:
                return -1.0, t
            if v > cap:
                v = cap
            done += h
    return v, t


@njit(cache=True, nogil=True)
def _advance_packed(speed_mps, power_w, step, pieces, rider, numerics):
    """`_advance` over one step, given the step's pieces (`CoursePieces`), the rider
    (`RiderNumbers`) and the numerics (`Numerics`) as the tuples the kernels carry; the step's
    `extra_power_w` moves the bicycle on top of `power_w`."""
    return _advance(
        speed_mps,
        power_w + pieces.extra_power_w[step],
        step,
        pieces.length_m,
        pieces.resistance_n,
        pieces.drag_kg_m,
        pieces.headwind_mps,
        pieces.count,
        rider.efficiency,
        rider.effective_mass_kg,
        numerics.max_substep_m,
        numerics.floor_mps,
        pieces.cap_mps,
        numerics.spin_out_mps,
    )


@njit(cache=True, nogil=True)
def _interpolate(cost_s, speed_mps, w_j, v_low_mps, v_spacing_mps, w_spacing_j):
    """J at (v, w), bilinear on the grid; infeasible below the speed grid, clamped above it and
    in w. A cell with an infeasible corner of positive weight is infeasible."""
    n_v, n_w = cost_s.shape
    x = (speed_mps - v_low_mps) / v_spacing_mps
    if x < 0.0:
        if x < -1e-9:
            return INFEASIBLE_S
        x = 0.0
    x = min(x, n_v - 1.0)
    y = min(max(w_j / w_spacing_j, 0.0), n_w - 1.0)
    i = min(int(x), n_v - 2)
    j = min(int(y), n_w - 2)
    fx = x - i
    fy = y - j
    c00 = cost_s[i, j]
    c01 = cost_s[i, j + 1]
    c10 = cost_s[i + 1, j]
    c11 = cost_s[i + 1, j + 1]
    if (
        (c00 >= FEASIBLE_BELOW_S and (1.0 - fx) * (1.0 - fy) > 0.0)
        or (c01 >= FEASIBLE_BELOW_S and (1.0 - fx) * fy > 0.0)
        or (c10 >= FEASIBLE_BELOW_S and fx * (1.0 - fy) > 0.0)
        or (c11 >= FEASIBLE_BELOW_S and fx * fy > 0.0)
    ):
        return INFEASIBLE_S
    return (1.0 - fx) * ((1.0 - fy) * c00 + fy * c01) + fx * ((1.0 - fy) * c10 + fy * c11)


@njit(cache=True, nogil=True)
def _outcome(power_w, w_j, end_speed_mps, step_time_s, physiology):
    """w at the step's end and whether u is admissible there: u ≤ max power, Eq. (10) with
    w ≤ AWC, a step that spends W' ending with at least `reserve_j`, and above CP
    u ≤ CP + alpha·w_end − `limit_margin_w` (Eq. 5 with the planning margin)."""
    p = physiology
    if end_speed_mps < 0.0 or power_w > p.max_power_w * (1.0 + 1e-12):
        return 0.0, False
    rate = energy_rate_from_power_w(power_w, p.cp_w, p.recovery_a, p.recovery_b_w)
    w_end = min(w_j + rate * step_time_s, p.awc_j)
    if w_end < -1e-9 * max(p.awc_j, 1.0):
        return 0.0, False
    w_end = max(w_end, 0.0)
    if rate < 0.0 and w_end < p.reserve_j:
        return w_end, False
    if power_w > p.cp_w and not math.isnan(p.alpha_per_s):
        limit = power_available_from_w(w_end, p.cp_w, p.alpha_per_s, math.inf) - p.limit_margin_w
        if power_w > limit * (1.0 + 1e-12) + 1e-12:
            return w_end, False
    return w_end, True


@njit(cache=True, nogil=True)
def _q_value(
    power_w, w_j, end_speed_mps, step_time_s, cost_next, grid_next, physiology, work_weight
):
    """Δt·(1 + μ·u) + J_{k+1}(v_{k+1}, w_{k+1}) for a computed transition, μ = `work_weight`
    (INFEASIBLE_S if not admissible)."""
    w_end, admissible = _outcome(power_w, w_j, end_speed_mps, step_time_s, physiology)
    if not admissible:
        return INFEASIBLE_S
    future = _interpolate(
        cost_next,
        end_speed_mps,
        w_end,
        grid_next.v_low_mps,
        grid_next.v_spacing_mps,
        grid_next.w_spacing_j,
    )
    if future >= FEASIBLE_BELOW_S:
        return INFEASIBLE_S
    return step_time_s * (1.0 + work_weight * power_w) + future


@njit(cache=True, nogil=True)
def _top_power(speed_mps, w_j, step, step_length_m, pieces, rider, physiology, numerics):
    """The largest admissible power at (v, w): min(max_power, u) with u the limit of Eq. (5) at
    the step's end less the margin m, u = CP + alpha·w_{k+1} − m with w_{k+1} = w − (u − CP)·Δt,
    so u = CP + (alpha·w − m)/(1 + alpha·Δt); without alpha the power that leaves the reserve r,
    u = CP + (w − r)/Δt; never below CP. Solved by fixed-point iteration on Δt(u) (Δt falls
    slowly with u)."""
    p = physiology
    cp_w, alpha, peak_w = p.cp_w, p.alpha_per_s, p.max_power_w
    step_time_s = step_length_m[step] / speed_mps
    power_w = peak_w
    for _ in range(6):
        if math.isnan(alpha):
            candidate = cp_w + (w_j - p.reserve_j) / max(step_time_s, 1e-9)
        else:
            candidate = cp_w + (alpha * w_j - p.limit_margin_w) / (1.0 + alpha * step_time_s)
        candidate = min(max(candidate, cp_w), peak_w)
        if abs(candidate - power_w) <= 1e-10 * max(candidate, 1.0):
            power_w = candidate
            break
        power_w = candidate
        end_speed, step_time_s = _advance_packed(speed_mps, power_w, step, pieces, rider, numerics)
        if end_speed < 0.0:
            break
    return power_w * (1.0 - 1e-10)


@njit(cache=True, nogil=True)
def _local_best(
    speed_mps,
    w_j,
    step,
    table_power_w,
    table_speed_mps,
    table_time_s,
    power_spacing_w,
    refine_iterations,
    cost_next,
    grid_next,
    step_length_m,
    pieces,
    rider,
    physiology,
    numerics,
):
    """min over u of Δt + J_{k+1} at one state (Eq. 39): the tabled powers (transitions shared by
    every w at this speed), the limit u_max(w), then golden-section refinement around the best.
    Returns (u, J_k(v, w), Δt, v_{k+1})."""
    weight = numerics.work_weight_s_per_j
    top_w = _top_power(speed_mps, w_j, step, step_length_m, pieces, rider, physiology, numerics)
    best_q = INFEASIBLE_S
    best_u = 0.0
    best_dt = 0.0
    best_v = -1.0
    for n in range(table_power_w.size):
        u = table_power_w[n]
        if u > top_w:
            continue
        q = _q_value(u, w_j, table_speed_mps[n], table_time_s[n], cost_next, grid_next, physiology,
                    weight)  # fmt: skip
        if q < best_q:
            best_q, best_u, best_dt, best_v = q, u, table_time_s[n], table_speed_mps[n]
    end_speed, step_time = _advance_packed(speed_mps, top_w, step, pieces, rider, numerics)
    q = _q_value(top_w, w_j, end_speed, step_time, cost_next, grid_next, physiology, weight)
    if q < best_q:
        best_q, best_u, best_dt, best_v = q, top_w, step_time, end_speed
    if refine_iterations <= 0 or best_q >= FEASIBLE_BELOW_S:
        return best_u, best_q, best_dt, best_v
    low = max(best_u - power_spacing_w, 0.0)
    high = min(best_u + power_spacing_w, top_w)
    if high - low <= 1e-6:
        return best_u, best_q, best_dt, best_v
    points = np.empty(2)
    values = np.empty(2)
    points[0] = high - _GOLDEN * (high - low)
    points[1] = low + _GOLDEN * (high - low)
    for n in range(2):
        end_speed, step_time = _advance_packed(speed_mps, points[n], step, pieces, rider, numerics)
        values[n] = _q_value(points[n], w_j, end_speed, step_time, cost_next, grid_next,
                             physiology, weight)  # fmt: skip
        if values[n] < best_q:
            best_q, best_u, best_dt, best_v = values[n], points[n], step_time, end_speed
    for _ in range(refine_iterations):
        if values[0] <= values[1]:
            high = points[1]
            points[1], values[1] = points[0], values[0]
            points[0] = high - _GOLDEN * (high - low)
            n = 0
        else:
            low = points[0]
            points[0], values[0] = points[1], values[1]
            points[1] = low + _GOLDEN * (high - low)
            n = 1
        end_speed, step_time = _advance_packed(speed_mps, points[n], step, pieces, rider, numerics)
        values[n] = _q_value(points[n], w_j, end_speed, step_time, cost_next, grid_next,
                             physiology, weight)  # fmt: skip
        if values[n] < best_q:
            best_q, best_u, best_dt, best_v = values[n], points[n], step_time, end_speed
    return best_u, best_q, best_dt, best_v


STEADY_TOLERANCE = 1e-3
"""Keep the previous step's power where it costs at most this fraction of the step's time more
than the best control: the cost-to-go is piecewise bilinear in w, so its argmin jumps between
grid kinks and an unsmoothed plan zig-zags (e.g. 245/309/242 W on a flat road) for no gain. The
bound keeps the whole plan within 0.1 % of the DP's own optimum (on a flat road the steady plan
costs 0.04 %)."""


@njit(cache=True, nogil=True)
def _steadier(
    previous_w,
    u,
    q,
    step_time,
    end_speed,
    speed_mps,
    w_j,
    step,
    cost_next,
    grid_next,
    step_length_m,
    pieces,
    rider,
    physiology,
    numerics,
):
    """The previous power instead of (u, q, Δt, v_next) when it is feasible and nearly as good."""
    weight = numerics.work_weight_s_per_j
    top_w = _top_power(speed_mps, w_j, step, step_length_m, pieces, rider, physiology, numerics)
    if previous_w > top_w or abs(previous_w - u) < 1e-9:
        return u, q, step_time, end_speed
    held_speed, held_time = _advance_packed(speed_mps, previous_w, step, pieces, rider, numerics)
    held_q = _q_value(previous_w, w_j, held_speed, held_time, cost_next, grid_next, physiology,
                      weight)  # fmt: skip
    if held_q <= q + STEADY_TOLERANCE * step_time:
        return previous_w, held_q, held_time, held_speed
    return u, q, step_time, end_speed


@njit(cache=True, nogil=True)
def _fill_table(
    speed_mps,
    step,
    power_grid_w,
    hold_resistance_n,
    step_drag_kg_m,
    step_headwind_mps,
    table_power_w,
    table_speed_mps,
    table_time_s,
    pieces,
    rider,
    physiology,
    numerics,
):
    """Transitions at one speed for the power grid, u = CP and the speed-holding power of
    Eq. (33), u = v·(R + ½ρCdA·v_air·|v_air|)/η with the step's length-weighted resistance."""
    efficiency = rider.efficiency
    n_grid = power_grid_w.size
    for n in range(n_grid):
        table_power_w[n] = power_grid_w[n]
    table_power_w[n_grid] = physiology.cp_w
    air = speed_mps + step_headwind_mps[step]
    hold = (
        speed_mps * (hold_resistance_n[step] + step_drag_kg_m[step] * air * abs(air)) / efficiency
    )
    table_power_w[n_grid + 1] = max(hold - pieces.extra_power_w[step], 0.0)
    for n in range(n_grid + 2):
        table_speed_mps[n], table_time_s[n] = _advance_packed(
            speed_mps, table_power_w[n], step, pieces, rider, numerics
        )


@njit(parallel=True, cache=True, nogil=True)
def backward_rk4(
    cost_s,
    v_low_mps,
    v_spacing_mps,
    w_spacing_j,
    power_grid_w,
    power_spacing_w,
    refine_iterations,
    step_length_m,
    hold_resistance_n,
    step_drag_kg_m,
    step_headwind_mps,
    pieces,
    rider,
    physiology,
    numerics,
):
    """Backward sweep (Eq. 39-40) with RK4 transitions: fills `cost_s[:N]` (N + 1, n_v, n_w)
    with J_k at the nodes v = v_low[k] + i·v_spacing[k], w = j·w_spacing, from the terminal
    cost the caller has put in `cost_s[N]` (0, or INFEASIBLE_S below a finish reserve)."""
    n_edges, n_v, n_w = cost_s.shape
    n_table = power_grid_w.size + 2
    for step in range(n_edges - 2, -1, -1):
        cost_next = cost_s[step + 1]
        grid_next = SpeedGrid(v_low_mps[step + 1], v_spacing_mps[step + 1], w_spacing_j)
        for i in prange(n_v):
            speed = v_low_mps[step] + i * v_spacing_mps[step]
            table_power = np.empty(n_table)
            table_speed = np.empty(n_table)
            table_time = np.empty(n_table)
            _fill_table(
                speed,
                step,
                power_grid_w,
                hold_resistance_n,
                step_drag_kg_m,
                step_headwind_mps,
                table_power,
                table_speed,
                table_time,
                pieces,
                rider,
                physiology,
                numerics,
            )
            for j in range(n_w):
                _, q, _, _ = _local_best(
                    speed,
                    j * w_spacing_j,
                    step,
                    table_power,
                    table_speed,
                    table_time,
                    power_spacing_w,
                    refine_iterations,
                    cost_next,
                    grid_next,
                    step_length_m,
                    pieces,
                    rider,
                    physiology,
                    numerics,
                )
                cost_s[step, i, j] = q


@njit(cache=True, nogil=True)
def forward_rk4(
    speed_mps,
    w_j,
    cost_s,
    v_low_mps,
    v_spacing_mps,
    w_spacing_j,
    power_grid_w,
    power_spacing_w,
    refine_iterations,
    step_length_m,
    hold_resistance_n,
    step_drag_kg_m,
    step_headwind_mps,
    pieces,
    rider,
    physiology,
    numerics,
    out_power_w,
    out_speed_mps,
    out_w_j,
    out_time_s,
    out_cost_s,
):
    """Forward sweep: from the exact start state, the control of the local problem (Eq. 39) with
    the interpolated J_{k+1} at each step, and the states it leads to (RK4, Eq. 10 exact).
    `out_cost_s[k]` is J_k at the state reached, so out_cost_s[0] is the DP's finish time."""
    n_steps = out_power_w.size
    n_table = power_grid_w.size + 2
    table_power = np.empty(n_table)
    table_speed = np.empty(n_table)
    table_time = np.empty(n_table)
    cp_w, awc_j = physiology.cp_w, physiology.awc_j
    recovery_a, recovery_b_w = physiology.recovery_a, physiology.recovery_b_w
    out_speed_mps[0] = speed_mps
    out_w_j[0] = w_j
    out_time_s[0] = 0.0
    out_cost_s[n_steps] = 0.0
    for step in range(n_steps):
        speed = out_speed_mps[step]
        w = out_w_j[step]
        _fill_table(
            speed,
            step,
            power_grid_w,
            hold_resistance_n,
            step_drag_kg_m,
            step_headwind_mps,
            table_power,
            table_speed,
            table_time,
            pieces,
            rider,
            physiology,
            numerics,
        )
        grid_next = SpeedGrid(v_low_mps[step + 1], v_spacing_mps[step + 1], w_spacing_j)
        u, q, step_time, end_speed = _local_best(
            speed,
            w,
            step,
            table_power,
            table_speed,
            table_time,
            power_spacing_w,
            refine_iterations,
            cost_s[step + 1],
            grid_next,
            step_length_m,
            pieces,
            rider,
            physiology,
            numerics,
        )
        if step > 0 and q < FEASIBLE_BELOW_S:
            u, q, step_time, end_speed = _steadier(
                out_power_w[step - 1], u, q, step_time, end_speed, speed, w, step,
                cost_s[step + 1], grid_next, step_length_m, pieces, rider, physiology, numerics,
            )  # fmt: skip
        out_cost_s[step] = q
        if q >= FEASIBLE_BELOW_S:
            return step
        out_power_w[step] = u
        out_speed_mps[step + 1] = end_speed
        rate = energy_rate_from_power_w(u, cp_w, recovery_a, recovery_b_w)
        out_w_j[step + 1] = min(max(w + rate * step_time, 0.0), awc_j)
        out_time_s[step + 1] = out_time_s[step] + step_time
    return n_steps


# ---------------------------------------------------------------- marginal values


@njit(cache=True, nogil=True)
def _slope_in_w(cost_s, speed_mps, w_j, grid):
    """∂J/∂w (s/J) of the bilinear J at (v, w): the centred difference over ±Δw where both lie
    on the grid, one-sided from below at the top of the grid (a full tank) and from above at
    its bottom; NaN where J is infeasible on every side."""
    n_w = cost_s.shape[1]
    h = grid.w_spacing_j
    top = (n_w - 1) * h
    here = _interpolate(cost_s, speed_mps, w_j, grid.v_low_mps, grid.v_spacing_mps, h)
    below = INFEASIBLE_S
    above = INFEASIBLE_S
    if w_j - h >= -1e-9:
        below = _interpolate(cost_s, speed_mps, w_j - h, grid.v_low_mps, grid.v_spacing_mps, h)
    if w_j + h <= top + 1e-9:
        above = _interpolate(cost_s, speed_mps, w_j + h, grid.v_low_mps, grid.v_spacing_mps, h)
    if below < FEASIBLE_BELOW_S and above < FEASIBLE_BELOW_S:
        return (above - below) / (2.0 * h)
    if here < FEASIBLE_BELOW_S and below < FEASIBLE_BELOW_S:
        return (here - below) / h
    if here < FEASIBLE_BELOW_S and above < FEASIBLE_BELOW_S:
        return (above - here) / h
    return math.nan


@njit(cache=True, nogil=True)
def _step_cost_with_extra(speed_mps, w_j, power_w, extra_w, step, cost_next, grid_next, pieces,
                          rider, physiology, numerics):  # fmt: skip
    """Δt·(1 + μ·u) + J_{k+1}(v_{k+1}, w_{k+1}) of power u on step k with `extra_w` more moving
    the bicycle (Eq. 9) and none of it spent from W' (Eq. 10 at u); INFEASIBLE_S where J_{k+1}
    is."""
    p = physiology
    end_speed, step_time = _advance_packed(speed_mps, power_w + extra_w, step, pieces, rider,
                                           numerics)  # fmt: skip
    if end_speed < 0.0:
        return INFEASIBLE_S
    rate = energy_rate_from_power_w(power_w, p.cp_w, p.recovery_a, p.recovery_b_w)
    w_end = min(max(w_j + rate * step_time, 0.0), p.awc_j)
    future = _interpolate(cost_next, end_speed, w_end, grid_next.v_low_mps,
                          grid_next.v_spacing_mps, grid_next.w_spacing_j)  # fmt: skip
    if future >= FEASIBLE_BELOW_S:
        return INFEASIBLE_S
    return step_time * (1.0 + numerics.work_weight_s_per_j * power_w) + future


@njit(cache=True, nogil=True)
def marginal_values(
    cost_s,
    v_low_mps,
    v_spacing_mps,
    w_spacing_j,
    path_power_w,
    path_speed_mps,
    path_w_j,
    extra_w,
    pieces,
    rider,
    physiology,
    numerics,
    out_s_per_j,
    out_s_per_w,
):
    """The marginal values of the DP along its forward path, from the cost-to-go `cost_s` of
    the backward sweep (N + 1, n_v, n_w) and the path's N powers and N + 1 states.

    `out_s_per_j[k]` = ∂J_k/∂w at (v_k, w_k), s/J (`_slope_in_w`): the value of a joule of W'
    at edge k with every later choice re-optimised, the co-state λ₃ of the paper's Eq. (20)
    in the DP's units (negative: more energy, less time).

    `out_s_per_w[k]` = ∂J_k/∂e at (v_k, w_k) for a power e that moves the bicycle on step k
    at no cost in W', s/W: by the envelope theorem (the later choices re-optimised change J
    only to second order) it is the derivative of Δt_k·(1 + μ·u_k) + J_{k+1}(v_{k+1}, w_{k+1})
    at the path's u_k, taken as the centred difference over e = ±`extra_w`; NaN where J_{k+1}
    is infeasible on both sides."""
    n_steps = path_power_w.size
    for step in range(n_steps):
        grid = SpeedGrid(v_low_mps[step], v_spacing_mps[step], w_spacing_j)
        speed, w = path_speed_mps[step], path_w_j[step]
        out_s_per_j[step] = _slope_in_w(cost_s[step], speed, w, grid)
        grid_next = SpeedGrid(v_low_mps[step + 1], v_spacing_mps[step + 1], w_spacing_j)
        u = path_power_w[step]
        more = _step_cost_with_extra(speed, w, u, extra_w, step, cost_s[step + 1], grid_next,
                                     pieces, rider, physiology, numerics)  # fmt: skip
        less = _step_cost_with_extra(speed, w, u, -extra_w, step, cost_s[step + 1], grid_next,
                                     pieces, rider, physiology, numerics)  # fmt: skip
        here = _step_cost_with_extra(speed, w, u, 0.0, step, cost_s[step + 1], grid_next,
                                     pieces, rider, physiology, numerics)  # fmt: skip
        if more < FEASIBLE_BELOW_S and less < FEASIBLE_BELOW_S:
            out_s_per_w[step] = (more - less) / (2.0 * extra_w)
        elif more < FEASIBLE_BELOW_S and here < FEASIBLE_BELOW_S:
            out_s_per_w[step] = (more - here) / extra_w
        else:
            out_s_per_w[step] = math.nan


@njit(cache=True, nogil=True)
def path_step_costs(
    cost_s,
    v_low_mps,
    v_spacing_mps,
    w_spacing_j,
    path_power_w,
    path_speed_mps,
    path_w_j,
    power_delta_w,
    pieces,
    rider,
    physiology,
    numerics,
    out_cost_s,
):
    """Q_k = Δt_k·(1 + μ·u) + J_{k+1}(v_{k+1}, w_{k+1}) of every step k of a forward path, the
    path's state (v_k, w_k) and power u = u_k + `power_delta_w` (spent from W', Eq. 10), on the
    given course pieces, rider and physiology but the cost-to-go `cost_s` (N + 1, n_v, n_w) of
    the backward sweep as it was: `out_cost_s[k]`, INFEASIBLE_S where J_{k+1} is.

    The sensitivities of the finish to a model parameter θ read these by the envelope theorem:
    dJ_0/dθ = Σ_k ∂Q_k/∂θ with the path held (`pacinglab.solver.uncertainty`)."""
    n_steps = path_power_w.size
    for step in range(n_steps):
        grid_next = SpeedGrid(v_low_mps[step + 1], v_spacing_mps[step + 1], w_spacing_j)
        out_cost_s[step] = _step_cost_with_extra(
            path_speed_mps[step], path_w_j[step], path_power_w[step] + power_delta_w, 0.0, step,
            cost_s[step + 1], grid_next, pieces, rider, physiology, numerics,
        )  # fmt: skip


@njit(cache=True, nogil=True)
def slope_in_w_at(cost_s, speed_mps, w_j, v_low_mps, v_spacing_mps, w_spacing_j):
    """∂J/∂w (s/J) of one edge's cost-to-go at (v, w) (`_slope_in_w`)."""
    return _slope_in_w(cost_s, speed_mps, w_j, SpeedGrid(v_low_mps, v_spacing_mps, w_spacing_j))


# ---------------------------------------------------------------- the paper's scheme


@njit(parallel=True, cache=True, nogil=True)
def backward_paper(
    cost_s,
    speed_nodes_mps,
    w_nodes_j,
    power_nodes_w,
    step_length_m,
    step_resistance_n,
    step_drag_kg_m,
    step_headwind_mps,
    rider,
    physiology,
    work_weight_s_per_j,
    step_cap_mps,
    arrive_cap_mps,
    spin_out_mps,
):
    """Backward sweep of Section VII: Euler (Eq. 35-37), nearest node, fixed grids.

    Fills `cost_s[:N]` (N + 1, n_v, n_w) from the terminal cost in `cost_s[N]`, each step
    costing Δt·(1 + μ·u) (μ = `work_weight_s_per_j`, 0 for the paper's minimum time); the next
    speed is clamped to the grid (v ≤ 16 m/s in the
    paper), a step whose Euler speed is ≤ 0 or that empties the tank is excluded, and the limit
    u ≤ CP + alpha·w is checked at the step's start. Only the powers that can be optimal are
    evaluated (module docstring: the lowest power of a group also does the least work);
    `power_nodes_w` must increase.

    Speed limits as the RK4 transition keeps them, in the Euler step's one piece: a speed node
    above the step's least cap (`step_cap_mps`, N; ∞: none) rides the step at that cap (braked
    to it), the next speed is at most the cap the next edge is reached under
    (`arrive_cap_mps`, N), and above `spin_out_mps` (∞: none) the power propels as
    `propulsive_power_w` says."""
    n_edges, n_v, n_w = cost_s.shape
    n_u = power_nodes_w.size
    efficiency, effective_mass_kg = rider.efficiency, rider.effective_mass_kg
    cp_w, awc_j = physiology.cp_w, physiology.awc_j
    recovery_a, recovery_b_w = physiology.recovery_a, physiology.recovery_b_w
    alpha, peak_w = physiology.alpha_per_s, physiology.max_power_w
    v_low = speed_nodes_mps[0]
    v_spacing = (speed_nodes_mps[n_v - 1] - v_low) / (n_v - 1)
    w_spacing = max((w_nodes_j[n_w - 1] - w_nodes_j[0]) / (n_w - 1), 1e-12)
    for step in range(n_edges - 2, -1, -1):
        for i in prange(n_v):
            speed = min(speed_nodes_mps[i], step_cap_mps[step])
            step_time = step_length_m[step] / speed
            next_index = np.empty(n_u, dtype=np.int64)
            w_change = np.empty(n_u)
            candidates = np.empty(2 * n_u, dtype=np.int64)
            n_candidates = 0
            for n in range(n_u):
                u = power_nodes_w[n]
                end_speed = speed + step_time * acceleration_from_forces_mps2(
                    propulsive_power_w(u, speed, spin_out_mps),
                    speed,
                    efficiency,
                    effective_mass_kg,
                    step_resistance_n[step],
                    step_drag_kg_m[step],
                    step_headwind_mps[step],
                )
                end_speed = min(end_speed, arrive_cap_mps[step])
                if end_speed <= 0.0:
                    next_index[n] = -1
                else:
                    x = (end_speed - v_low) / v_spacing
                    next_index[n] = min(max(math.floor(x + 0.5), 0), n_v - 1)
                w_change[n] = (
                    energy_rate_from_power_w(u, cp_w, recovery_a, recovery_b_w) * step_time
                )
                first_of_group = n == 0 or next_index[n] != next_index[n - 1]
                first_at_cp = u >= cp_w and (n == 0 or power_nodes_w[n - 1] < cp_w)
                if next_index[n] >= 0 and (first_of_group or first_at_cp):
                    candidates[n_candidates] = n
                    n_candidates += 1
            for j in range(n_w):
                w = w_nodes_j[j]
                limit = power_available_from_w(w, cp_w, alpha, peak_w)
                best = INFEASIBLE_S
                for c in range(n_candidates):
                    n = candidates[c]
                    if power_nodes_w[n] > limit:
                        break
                    w_end = w + w_change[n]
                    if w_end < 0.0:
                        continue
                    w_end = min(w_end, awc_j)
                    jw = min(math.floor((w_end - w_nodes_j[0]) / w_spacing + 0.5), n_w - 1)
                    future = cost_s[step + 1, next_index[n], jw]
                    if future >= FEASIBLE_BELOW_S:
                        continue
                    future += work_weight_s_per_j * power_nodes_w[n] * step_time
                    if future < best:
                        best = future
                if best >= FEASIBLE_BELOW_S:
                    cost_s[step, i, j] = INFEASIBLE_S
                else:
                    cost_s[step, i, j] = step_time + best
