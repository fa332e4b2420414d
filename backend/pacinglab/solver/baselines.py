"""The best constant power: the baseline every pacing plan is measured against.

Riding one power from start to finish is what most time-trialists aim for, and on flat and
moderately graded courses the paper finds it close to optimal (Section VIII-A: "start with
maximum power and then try to pedal in a close proximity of CP ... the key factor is selecting
the right power level for the course"). This module selects that level: the highest constant
pedal power P the athlete can hold over the whole course, checked on the accurate simulator
(`pacinglab.physics.simulate`).

P is feasible when, ridden as given (no power limit enforced),

- the rider reaches the finish (does not stall on a climb),
- the energy balance of Eq. (10), dw/dt = −(P − CP) above CP and CP − (a·P + b) below it,
  w capped at AWC, never falls below 0, and
- P never exceeds the power limit min(CP + alpha·w, max_power) of Eq. (5).

Above CP the tank only drains, so both energy conditions bind at the finish: with alpha known,
P ≤ CP + alpha·w_finish means w_finish ≥ (P − CP)/alpha, and on a flat course ridden above CP
throughout the best power solves (P − CP)·(T(P) + 1/alpha) = AWC (T the finish time); without
alpha it is (P − CP)·T(P) = AWC, the tank empty exactly at the finish. The spend (P − CP)·T(P)
grows with P wherever a power increase shortens the ride by less than it raises the rate, which
holds on every grade (time falls at most in proportion to power, on a steep climb), so
feasibility above CP is an interval and bisection finds its upper end.

Riding at CP itself never costs energy (rate 0 in Eq. 10), so CP is always feasible unless the
rider stalls. Stalling is the one way a constant power can be too low: at a constant power the
speed at every point of the course increases with the power, so there is a lowest power that
finishes, and it is found by bisection too when CP stalls (a steep climb, a weak athlete). The
bracket for the best power is then [lowest power that finishes, power limit]; when the lowest
power that finishes already empties the tank, no constant power rides the course and the error
names the climb (the optimal pacing can still do it, coasting to refill between all-out efforts,
as in the paper's Leysin course, Fig. 9). A start from rest (v0 = 1 m/s) needs no special case:
at any power the rider accelerates from there.

On a CompuTrainer ride (the paper's Greenville test, footnote 2) pass
`Conditions(trainer=True)`: no drag, no push downhill, a constant 15.5 N resistance instead.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.descents import SpeedLimits
from pacinglab.physics.dynamics import STILL_AIR, power_limit_w
from pacinglab.physics.parameters import Conditions, Physiology, Rider
from pacinglab.physics.simulate import SimulationResult, constant_power_plan, simulate
from pacinglab.solver.problem import PacingProblem
from pacinglab.text import clock_text

POWER_TOLERANCE_W = 0.01
"""The bisection stops when the feasible and infeasible powers are this close (W)."""

_DOUBLINGS = 30
"""Without alpha or a maximum power the upper bracket is found by doubling, at most this often."""

LIMITS = ("w_prime", "power_limit", "max_power", "average_power_cap", "target_time")
"""What stops a higher constant power: the tank empties (Eq. 10, w < 0), the power limit
CP + alpha·w (Eq. 5) falls below the power, or the power exceeds the athlete's maximum; or,
held to a solve's bound (`constant_power_within`), the average-power cap or the target time."""


@dataclass(frozen=True)
class ConstantPowerBaseline:
    """The highest constant power that rides the course, and its ride.

    `power_w` is feasible; `power_w` + `tolerance_w` is not (or is the maximum power itself,
    `limited_by` "max_power", when that rides the whole course). `total_time_s` is the finish
    time at `power_w`, `min_w_j` the least energy left and `min_w_at_m` where (at the finish
    whenever `power_w` > CP). `limited_by` is one of `LIMITS`. `lowest_finishing_power_w` is set
    only where CP stalls: the lowest constant power that gets the rider over the course.
    `simulations` counts the simulator runs of the search.
    """

    power_w: float
    total_time_s: float
    tolerance_w: float
    min_w_j: float
    min_w_at_m: float
    limited_by: str
    lowest_finishing_power_w: float | None
    simulations: int
    simulation: SimulationResult

    @property
    def mean_speed_mps(self) -> float:
        """Course length over finish time."""
        length_m = float(self.simulation.distance_m[-1] - self.simulation.distance_m[0])
        return length_m / self.total_time_s

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form, the simulated ride included."""
        return {
            "power_w": self.power_w,
            "total_time_s": self.total_time_s,
            "mean_speed_mps": self.mean_speed_mps,
            "tolerance_w": self.tolerance_w,
            "min_w_j": self.min_w_j,
            "min_w_at_m": self.min_w_at_m,
            "limited_by": self.limited_by,
            "lowest_finishing_power_w": self.lowest_finishing_power_w,
            "simulations": self.simulations,
            "simulation": self.simulation.to_dict(),
        }


def best_constant_power_of(
    problem: PacingProblem, *, tolerance_w: float = POWER_TOLERANCE_W
) -> ConstantPowerBaseline:
    """The best constant power of `problem` (`best_constant_power`), ridden on the road and
    day the solve was solved on and from its start speed and W' (a ride from the course start:
    InputError for a re-plan, which a constant power from the start does not describe)."""
    if problem.is_replan:
        raise InputError(
            f"the problem starts at {problem.start_m / 1000:.2f} km, and a constant power rides "
            "from the course start"
        )
    return best_constant_power(
        problem.course,
        problem.rider,
        problem.physiology,
        conditions=problem.conditions,
        v0_mps=problem.start.speed_mps,
        w0_j=problem.start.w_j,
        tolerance_w=tolerance_w,
        speed_limits=problem.speed_limits,
    )


def constant_power_within(
    problem: PacingProblem,
    *,
    max_avg_power_w: float | None = None,
    target_time_s: float | None = None,
    tolerance_w: float = POWER_TOLERANCE_W,
) -> tuple[ConstantPowerBaseline, str | None]:
    """The constant power held to the bound a solve was held to, so that it compares with that
    solve's plan: under an average-power cap, the best constant power or the cap itself where
    it is lower (a constant power averages itself); within a target time, the lowest constant
    power that finishes within it (the least work at one power, as the plan is the least work
    overall), by bisection to `tolerance_w`. Without a bound, `best_constant_power_of`. The
    second value is a note where the bound cannot be met at a constant power (the fastest
    constant power is slower than the target: it is returned)."""
    best = best_constant_power_of(problem, tolerance_w=tolerance_w)
    if max_avg_power_w is not None and best.power_w > max_avg_power_w:
        plan = constant_power_plan(problem.course, float(max_avg_power_w))
        capped = problem.ride(plan, enforce_power_limit=False)
        return _baseline(
            float(max_avg_power_w), capped, tolerance_w, "average_power_cap", None, 1
        ), None
    if target_time_s is None or max_avg_power_w is not None:
        return best, None
    if best.total_time_s > target_time_s:
        return best, (
            f"no constant power finishes within {clock_text(target_time_s)}: the best, "
            f"{best.power_w:.0f} W, takes {clock_text(best.total_time_s)}"
        )

    def ride(power_w: float) -> SimulationResult:
        return problem.ride(constant_power_plan(problem.course, power_w), enforce_power_limit=False)

    def within(result: SimulationResult) -> bool:
        return _feasible(result) and result.total_time_s <= target_time_s

    high_w, high = best.power_w, best.simulation
    low_w, count = 0.5 * high_w, 0
    low = ride(low_w)
    count += 1
    while within(low) and low_w > 1.0:  # the target is slack even at half the power
        high_w, high = low_w, low
        low_w *= 0.5
        low = ride(low_w)
        count += 1
    while high_w - low_w > tolerance_w:
        middle_w = 0.5 * (low_w + high_w)
        middle = ride(middle_w)
        count += 1
        if within(middle):
            high_w, high = middle_w, middle
        else:
            low_w = middle_w
    return _baseline(high_w, high, tolerance_w, "target_time", None, count), None


def best_constant_power(
    course: Course,
    rider: Rider,
    physiology: Physiology,
    *,
    conditions: Conditions = STILL_AIR,
    v0_mps: float = 1.0,
    w0_j: float | None = None,
    tolerance_w: float = POWER_TOLERANCE_W,
    speed_limits: SpeedLimits | None = None,
) -> ConstantPowerBaseline:
    """The highest constant pedal power that rides `course` within Eq. (5) and Eq. (10).

    `speed_limits` (`pacinglab.physics.descents`): the corner caps and spin-out the optimal plan
    keeps, kept by this ride too (braking where it would go faster), so the two compare on one
    road.

    Bisection on the accurate simulator (`simulate`, plan ridden as given) between a feasible
    and an infeasible power until they are `tolerance_w` apart (module docstring). The upper
    bracket is the power limit with the starting tank, min(CP + alpha·w0, max_power) (Eq. 5;
    587.8 W for the paper's Sub 14, CP 242 W, alpha 0.0441 /s, AWC 7841 J), found by doubling
    when neither is known. Raises InputError when no constant power gets over the course.
    """
    if not (math.isfinite(tolerance_w) and tolerance_w > 0):
        raise InputError(f"power tolerance is {tolerance_w} W; give a positive number of watts")
    w_start_j = physiology.awc_j if w0_j is None else float(w0_j)
    count = 0

    def ride(power_w: float) -> SimulationResult:
        nonlocal count
        count += 1
        return simulate(
            course,
            rider,
            physiology,
            constant_power_plan(course, power_w),
            conditions=conditions,
            v0_mps=v0_mps,
            w0_j=w0_j,
            enforce_power_limit=False,
            speed_limits=speed_limits,
        )

    cap_w = power_limit_w(w_start_j, physiology)
    low_w = min(physiology.cp_w, cap_w)
    low = ride(low_w)
    lowest_finishing_w = None
    if not low.finished:
        low_w, low, stalled = _lowest_finishing(ride, low_w, low, cap_w, tolerance_w, course)
        lowest_finishing_w = low_w
        if not _within_limits(low):
            raise InputError(_no_constant_power_message(course, physiology, low_w, low, stalled))
    elif not _within_limits(low):
        raise InputError(
            f"{low_w:.0f} W cannot be held from the start: the athlete's maximum power is below "
            "CP; check CP and the maximum power"
        )

    if math.isfinite(cap_w):
        high_w, high = cap_w, ride(cap_w)
        if _feasible(high):
            peak_w = physiology.max_power_w
            at_peak = "max_power" if peak_w is not None and cap_w >= peak_w else "power_limit"
            return _baseline(high_w, high, tolerance_w, at_peak, lowest_finishing_w, count)
    else:
        high_w, high = _doubled(ride, low_w, physiology.cp_w)
    while high_w - low_w > tolerance_w:
        middle_w = 0.5 * (low_w + high_w)
        middle = ride(middle_w)
        if _feasible(middle):
            low_w, low = middle_w, middle
        else:
            high_w, high = middle_w, middle
    return _baseline(low_w, low, tolerance_w, _limit(high, physiology), lowest_finishing_w, count)


def _within_limits(result: SimulationResult) -> bool:
    """Eq. (10) and Eq. (5) hold along the ride: w ≥ 0 and the power never above the limit."""
    return result.min_w_j >= 0.0 and not result.violations


def _feasible(result: SimulationResult) -> bool:
    return result.finished and _within_limits(result)


def _lowest_finishing(
    ride: Callable[[float], SimulationResult],
    stalled_w: float,
    stalled: SimulationResult,
    cap_w: float,
    tolerance_w: float,
    course: Course,
) -> tuple[float, SimulationResult, SimulationResult]:
    """Bisect between a power that stalls and one that finishes.

    Returns the lowest power that finishes (within `tolerance_w`), its ride, and the ride of
    the power just below it, which stalls.
    """
    if math.isfinite(cap_w):
        high_w, high = cap_w, ride(cap_w)
    else:
        high_w, high = stalled_w, stalled
        for _ in range(_DOUBLINGS):
            if high.finished:
                break
            stalled_w, stalled = high_w, high
            high_w *= 2.0
            high = ride(high_w)
    if not high.finished:
        where_m = float(high.stalled_at_m)
        raise InputError(
            f"even {high_w:.0f} W, the athlete's power limit, stalls on the climb at "
            f"{where_m / 1000:.2f} km ({_grade_at(course, where_m):.0%}); no constant power "
            "rides this course"
        )
    low_w = stalled_w
    while high_w - low_w > tolerance_w:
        middle_w = 0.5 * (low_w + high_w)
        middle = ride(middle_w)
        if middle.finished:
            high_w, high = middle_w, middle
        else:
            low_w, stalled = middle_w, middle
    return high_w, high, stalled


def _doubled(
    ride: Callable[[float], SimulationResult], feasible_w: float, cp_w: float
) -> tuple[float, SimulationResult]:
    """The first infeasible power of CP + 2^k·(feasible − CP, at least 100 W)."""
    step_w = max(feasible_w - cp_w, 100.0)
    for _ in range(_DOUBLINGS):
        power_w = cp_w + step_w
        result = ride(power_w)
        if not _feasible(result):
            return power_w, result
        step_w *= 2.0
    raise InputError(
        f"{power_w:.0f} W can still be held over the whole course: give the athlete's "
        "power limit (alpha) or maximum power"
    )


def _limit(infeasible: SimulationResult, physiology: Physiology) -> str:
    """Which of `LIMITS` the first power above the best one breaks."""
    if infeasible.violations:
        worst = min(infeasible.violations, key=lambda stretch: stretch.worst_available_w)
        peak_w = physiology.max_power_w
        if peak_w is not None and worst.worst_available_w >= peak_w * (1.0 - 1e-9):
            return "max_power"
        if physiology.alpha_per_s is not None:
            return "power_limit"
    return "w_prime"


def _grade_at(course: Course, distance_m: float) -> float:
    """Grade of the course section holding `distance_m` (fraction)."""
    section = int(np.searchsorted(course.distance_m, distance_m, side="right")) - 1
    return float(course.grade[min(max(section, 0), course.points - 2)])


def _no_constant_power_message(
    course: Course,
    physiology: Physiology,
    lowest_w: float,
    lowest: SimulationResult,
    stalled: SimulationResult,
) -> str:
    stall_m = float(stalled.stalled_at_m)
    at_m = lowest.violations[0].start_m if lowest.violations else lowest.min_w_at_m
    if _limit(lowest, physiology) == "w_prime":
        reason = f"empties the tank (Eq. 10) at {at_m / 1000:.2f} km"
    else:
        reason = f"reaches the power limit (Eq. 5) at {at_m / 1000:.2f} km"
    return (
        f"no constant power rides this course: below {lowest_w:.1f} W the rider stalls on the "
        f"climb at {stall_m / 1000:.2f} km ({_grade_at(course, stall_m):.0%}), and "
        f"{lowest_w:.1f} W {reason}; the optimal pacing may still ride it, coasting to refill "
        "W' before the climb"
    )


def _baseline(
    power_w: float,
    result: SimulationResult,
    tolerance_w: float,
    limited_by: str,
    lowest_finishing_w: float | None,
    simulations: int,
) -> ConstantPowerBaseline:
    return ConstantPowerBaseline(
        power_w=float(power_w),
        total_time_s=float(result.total_time_s),
        tolerance_w=float(tolerance_w),
        min_w_j=float(result.min_w_j),
        min_w_at_m=float(result.min_w_at_m),
        limited_by=limited_by,
        lowest_finishing_power_w=lowest_finishing_w,
        simulations=simulations,
        simulation=result,
    )
