"""The best constant power against the closed forms of Eq. (5) and Eq. (10)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.parameters import GRAVITY_M_S2, Physiology, Rider
from pacinglab.physics.simulate import STALL_SPEED_MPS, constant_power_plan, simulate
from pacinglab.solver.baselines import POWER_TOLERANCE_W, best_constant_power

from support.subjects import TABLE_II

RIDER = Rider(total_mass_kg=70.0, cda_m2=0.28, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])
SUB_14_WITHOUT_ALPHA = Physiology(cp_w=242.0, awc_j=7841.0, recovery_a=0.0772, recovery_b_w=222.5)


def flat_course(length_m: float) -> Course:
    distance = np.linspace(0.0, length_m, 51)
    return Course(distance_m=distance, elevation_m=np.zeros_like(distance))


def climb_course(climb_m: float, grade: float) -> Course:
    """1 km flat, then a straight climb."""
    distance = np.concatenate(
        (np.linspace(0.0, 1000.0, 21), 1000.0 + np.linspace(10.0, climb_m, 20))
    )
    return Course(distance_m=distance, elevation_m=np.maximum(distance - 1000.0, 0.0) * grade)


def test_on_a_long_flat_course_the_tank_empties_at_the_finish_without_alpha():
    # Above CP there is no recovery (Eq. 10: dw/dt = −(P − CP)), so riding P* > CP for T(P*)
    # seconds spends (P* − CP)·T(P*); the best P* spends exactly AWC. The bisection returns a
    # feasible P* with P* + tol infeasible, and T decreases with P, so the residual
    # AWC − (P* − CP)·T(P*) lies in [0, tol·T(P*)] (9.3 J for tol 0.01 W and T ≈ 930 s).
    best = best_constant_power(flat_course(10_000.0), RIDER, SUB_14_WITHOUT_ALPHA)
    residual_j = SUB_14_WITHOUT_ALPHA.awc_j - (best.power_w - 242.0) * best.total_time_s
    assert 0.0 <= residual_j <= POWER_TOLERANCE_W * best.total_time_s
    assert best.limited_by == "w_prime"
    assert best.min_w_at_m == pytest.approx(10_000.0)
    # P* = CP + AWC/T: 7841 J over about 930 s is 8.4 W above CP
    assert best.power_w == pytest.approx(242.0 + 7841.0 / best.total_time_s, abs=0.01)


@pytest.mark.parametrize("length_m", [100.0, 1000.0, 10_000.0])
def test_with_alpha_the_power_limit_binds_at_the_finish(length_m: float):
    # Eq. (5): u ≤ CP + alpha·w. Above CP w only falls, so the limit binds at the finish:
    # w(T) = AWC − (P − CP)·T ≥ (P − CP)/alpha, i.e. (P* − CP)·(T + 1/alpha) = AWC, and the
    # residual lies in [0, tol·(T + 1/alpha)] as above (1/alpha = 22.7 s for Sub 14).
    best = best_constant_power(flat_course(length_m), RIDER, SUB_14)
    horizon_s = best.total_time_s + 1.0 / SUB_14.alpha_per_s
    residual_j = SUB_14.awc_j - (best.power_w - SUB_14.cp_w) * horizon_s
    assert 0.0 <= residual_j <= POWER_TOLERANCE_W * horizon_s
    assert best.limited_by == "power_limit"


def test_the_shorter_the_course_the_closer_to_the_power_limit():
    # As T → 0, P* = CP + AWC/(T + 1/alpha) → CP + alpha·AWC = 242 + 0.0441·7841 = 587.8 W,
    # the power limit with a full tank; it is never reached (any time above CP spends some w).
    limit_w = 242.0 + 0.0441 * 7841.0
    powers = [
        best_constant_power(flat_course(m), RIDER, SUB_14).power_w for m in (10_000, 1000, 100)
    ]
    assert powers == sorted(powers)
    assert powers[-1] < limit_w
    # 100 m from 1 m/s takes about 12.6 s: P* = 242 + 7841/(12.6 + 22.7), about 464 W
    assert 455.0 < powers[-1] < 475.0


def test_the_best_power_is_feasible_and_five_hundredths_of_a_watt_more_is_not():
    course = flat_course(3000.0)
    best = best_constant_power(course, RIDER, SUB_14)
    ridden = simulate(course, RIDER, SUB_14, constant_power_plan(course, best.power_w))
    assert ridden.min_w_j >= 0.0 and not ridden.violations
    assert ridden.total_time_s == best.total_time_s
    more = simulate(course, RIDER, SUB_14, constant_power_plan(course, best.power_w + 0.05))
    assert more.violations  # 0.05 W is five bisection tolerances above the best power
    json.dumps(best.to_dict(), allow_nan=False)


def test_the_maximum_power_binds_on_a_short_course():
    # 400 W over 200 m takes about 22 s and spends 158·22 ≈ 3.5 kJ: the Eq. (5) limit at the
    # finish is still 242 + 0.0441·4.3 kJ ≈ 434 W, so the athlete's 400 W maximum binds first.
    capped = Physiology(**TABLE_II[14], max_power_w=400.0)
    best = best_constant_power(flat_course(200.0), RIDER, capped)
    assert best.power_w == 400.0
    assert best.limited_by == "max_power"


def test_a_steep_climb_stalls_low_powers_and_sets_the_lowest_power_that_finishes():
    # A weak athlete (CP 60 W) on a 25 % climb: CP stalls there. At constant power the rider
    # settles within centimetres to the climbing speed where P = v·(R + ½ρCdA·v²), so the lowest
    # power that finishes holds exactly the stall speed 0.5 m/s:
    # P = 0.5·(70·g·(sin θ + Crr·cos θ) + ½·1.225·0.28·0.25) = 84.60 W.
    theta = math.atan(0.25)
    resistance_n = (
        RIDER.total_mass_kg * GRAVITY_M_S2 * (math.sin(theta) + RIDER.crr * math.cos(theta))
    )
    drag_n = 0.5 * RIDER.air_density_kg_m3 * RIDER.cda_m2 * STALL_SPEED_MPS**2
    stall_w = STALL_SPEED_MPS * (resistance_n + drag_n)
    weak = Physiology(cp_w=60.0, awc_j=30_000.0)
    best = best_constant_power(climb_course(200.0, 0.25), RIDER, weak)
    assert 0.0 <= best.lowest_finishing_power_w - stall_w <= POWER_TOLERANCE_W + 1e-6
    # above the stall power the tank sets the best power: (P* − CP)·T(P*) = AWC again
    residual_j = weak.awc_j - (best.power_w - weak.cp_w) * best.total_time_s
    assert 0.0 <= residual_j <= POWER_TOLERANCE_W * best.total_time_s
    assert best.power_w > best.lowest_finishing_power_w


def test_no_constant_power_rides_a_climb_that_stalls_what_the_tank_allows():
    # With 10 kJ the same climb cannot be ridden: at 84.6 W, 24.6 W above CP, the 1 km of flat
    # takes 150 s (3.7 kJ) and the climb 380 s at about 0.5 m/s (9.3 kJ), 13 kJ in all.
    weak = Physiology(cp_w=60.0, awc_j=10_000.0)
    with pytest.raises(InputError, match=r"stalls on the climb at 1\.0\d km \(25%\)"):
        best_constant_power(climb_course(200.0, 0.25), RIDER, weak)


# ---------------------------------------------------------------- held to a solve's bound


def _flat_problem(length_m: float = 10000.0):
    from pacinglab.physics.dynamics import STILL_AIR
    from pacinglab.solver.problem import PacingProblem, RiderState

    start = RiderState(distance_m=0.0, speed_mps=1.0, w_j=SUB_14.awc_j)
    return PacingProblem(flat_course(length_m), RIDER, SUB_14, STILL_AIR, None, start)


def test_within_a_target_the_constant_power_is_the_lowest_that_makes_it():
    """Held to a target time, the constant power beside the plan is the least that finishes
    within it: its finish is the target to within the bisection's 0.01 W (a few ms here), and
    its work is no less than the least-work plan's, which is the least work of any ride within
    the target (the solve's own claim, to the DP's 0.2 %)."""
    from pacinglab.solver.baselines import constant_power_within
    from pacinglab.solver.solve import solve_problem

    problem = _flat_problem()
    fastest, _ = constant_power_within(problem)
    target_s = fastest.total_time_s + 60.0
    held, note = constant_power_within(problem, target_time_s=target_s)
    assert note is None and held.limited_by == "target_time"
    assert target_s - 0.05 <= held.total_time_s <= target_s
    assert held.power_w < fastest.power_w - 10.0
    slower = problem.ride(constant_power_plan(problem.course, held.power_w - 0.1))
    assert slower.total_time_s > target_s  # the lowest: a tenth of a watt less is too slow
    plan, _ = solve_problem(problem, target_time_s=target_s)
    plan_work_j = float(np.sum(plan.power_w * np.diff(plan.time_s)))
    assert held.power_w * held.total_time_s >= plan_work_j * (1.0 - 0.002)


def test_under_a_cap_the_constant_power_is_the_cap_and_a_target_too_fast_says_so():
    from pacinglab.solver.baselines import constant_power_within

    problem = _flat_problem()
    fastest, _ = constant_power_within(problem)
    capped, note = constant_power_within(problem, max_avg_power_w=fastest.power_w - 20.0)
    assert note is None and capped.limited_by == "average_power_cap"
    assert capped.power_w == pytest.approx(fastest.power_w - 20.0)
    assert capped.total_time_s > fastest.total_time_s
    loose, _ = constant_power_within(problem, max_avg_power_w=fastest.power_w + 50.0)
    assert loose.power_w == fastest.power_w  # a cap above the best binds nothing
    too_fast, note = constant_power_within(problem, target_time_s=fastest.total_time_s - 30.0)
    assert too_fast.power_w == fastest.power_w
    assert note is not None and note.startswith("no constant power finishes within")
