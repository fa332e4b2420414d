"""The forward simulator against closed forms and an independent tight-tolerance integration."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import steady_speed_mps
from pacinglab.physics.parameters import (
    GRAVITY_M_S2,
    TRAINER_RESISTANCE_N,
    Conditions,
    Physiology,
    Rider,
)
from pacinglab.physics.simulate import (
    STALL_SPEED_MPS,
    PowerPlan,
    constant_power_plan,
    simulate,
)

from support.subjects import TABLE_II

RIDER = Rider(total_mass_kg=80.0, cda_m2=0.32, crr=0.004)
DRAG_KG_M = 0.5 * RIDER.air_density_kg_m3 * RIDER.cda_m2
SUB_6 = Physiology(**TABLE_II[6])
SYMMETRIC = Physiology(cp_w=269.0, awc_j=12030.0, alpha_per_s=0.037)


def straight_course(length_m: float, grade: float, points: int, **extra: np.ndarray) -> Course:
    distance = np.linspace(0.0, length_m, points)
    return Course(distance_m=distance, elevation_m=grade * distance, **extra)


def slope_force_n(grade: float, rider: Rider = RIDER) -> float:
    theta = math.atan(grade)
    return rider.total_mass_kg * GRAVITY_M_S2 * (math.sin(theta) + rider.crr * math.cos(theta))


# ---------------------------------------------------------------- closed forms


@pytest.mark.parametrize(("grade", "power_w"), [(0.0, 250.0), (0.05, 320.0), (-0.04, 120.0)])
def test_steady_start_stays_steady_and_time_is_length_over_speed(
    grade: float, power_w: float
) -> None:
    course = straight_course(5000.0, grade, 51)
    v = steady_speed_mps(power_w, grade, RIDER)
    result = simulate(
        course,
        RIDER,
        SYMMETRIC,
        constant_power_plan(course, power_w),
        v0_mps=v,
        enforce_power_limit=False,
    )
    # dv/ds = 0 exactly at the root, so every stage sees the same state: only round-off in the
    # root (~1e-16) and in summing ~50 interval times remains; 1e-12 and 1e-9 leave margin.
    assert np.max(np.abs(result.speed_mps / v - 1.0)) < 1e-12
    assert result.total_time_s == pytest.approx(5000.0 / v, rel=1e-9)
    assert result.time_s == pytest.approx(course.distance_m / v, rel=1e-9)
    assert result.finished


def test_coasting_downhill_follows_the_quadratic_drag_solution() -> None:
    grade = -0.06
    course = straight_course(600.0, grade, 31)
    v_terminal = math.sqrt(-slope_force_n(grade) / DRAG_KG_M)
    k = DRAG_KG_M / RIDER.total_mass_kg
    v0 = 0.01  # nearly from rest; the stall speed is lowered below it
    result = simulate(
        course,
        RIDER,
        SYMMETRIC,
        constant_power_plan(course, 0.0),
        v0_mps=v0,
        stall_speed_mps=1e-3,
    )
    s = course.distance_m
    # ½ d(v²)/ds = k·(v_T² − v²): v² = v_T² + (v0² − v_T²)·e^{−2ks}.
    speed = np.sqrt(v_terminal**2 + (v0**2 - v_terminal**2) * np.exp(-2 * k * s))
    # dv/dt = k·(v_T² − v²): t = (artanh(v/v_T) − artanh(v0/v_T)) / (k·v_T).
    time = (np.arctanh(speed / v_terminal) - np.arctanh(v0 / v_terminal)) / (k * v_terminal)
    # rtol 1e-8 per step; the errors of the exact solution's ~100 steps stay below 1e-8.
    assert result.speed_mps == pytest.approx(speed, rel=1e-8)
    assert result.time_s[1:] == pytest.approx(time[1:], rel=1e-8)
    assert result.speed_mps[-1] < v_terminal
    assert result.speed_mps[-1] / v_terminal > 0.97  # close to the terminal speed after 600 m


def test_flat_road_at_constant_power_approaches_the_cubic_root() -> None:
    course = straight_course(5000.0, 0.0, 101)
    result = simulate(course, RIDER, SYMMETRIC, constant_power_plan(course, 250.0), v0_mps=1.0)
    roots = np.roots([DRAG_KG_M, 0.0, slope_force_n(0.0), -250.0])
    root = float(roots[(np.abs(roots.imag) < 1e-9) & (roots.real > 0)].real[0])
    # The speed relaxes to the root over ~140 m (linearised Eq. 9), so after 5 km the
    # remaining gap is e^-35 ≈ 1e-15 of it and only the integration error (~1e-9) is left.
    assert result.speed_mps[-1] == pytest.approx(root, rel=1e-9)
    assert np.all(np.diff(result.speed_mps) >= 0)  # accelerates monotonically from 1 m/s


def test_trainer_steady_speed_is_the_drag_free_balance() -> None:
    trainer = Conditions(trainer=True)
    grade = -0.03
    course = straight_course(3000.0, grade, 31)
    theta = math.atan(grade)
    # Footnote 2: no drag, no push downhill (max(sin θ, 0) = 0), 15.5 N added.
    force = RIDER.total_mass_kg * GRAVITY_M_S2 * RIDER.crr * math.cos(theta) + TRAINER_RESISTANCE_N
    v = 200.0 / force
    result = simulate(
        course, RIDER, SYMMETRIC, constant_power_plan(course, 200.0), conditions=trainer, v0_mps=v
    )
    assert result.speed_mps == pytest.approx(np.full(31, v), rel=1e-12)
    assert result.total_time_s == pytest.approx(3000.0 / v, rel=1e-9)


def test_headwind_equal_to_the_speed_is_ridden_at_the_windy_steady_speed() -> None:
    heading = np.full(20, 90.0)
    course = straight_course(2000.0, 0.0, 21, heading_deg=heading)
    still = steady_speed_mps(250.0, 0.0, RIDER)
    wind = Conditions(wind_speed_mps=still, wind_from_deg=90.0)
    v = steady_speed_mps(250.0, 0.0, RIDER, wind, heading_deg=90.0)
    # The rider's balance with v_air = v + still: 250 = F·v + ½ρCdA·v·(v + still)².
    balance_w = slope_force_n(0.0) * v + DRAG_KG_M * v * (v + still) ** 2
    assert balance_w == pytest.approx(250.0, rel=1e-12)
    result = simulate(
        course, RIDER, SYMMETRIC, constant_power_plan(course, 250.0), conditions=wind, v0_mps=v
    )
    assert result.total_time_s == pytest.approx(2000.0 / v, rel=1e-9)
    assert not result.wind_ignored
    bare = straight_course(2000.0, 0.0, 21)
    ignored = simulate(
        bare, RIDER, SYMMETRIC, constant_power_plan(bare, 250.0), conditions=wind, v0_mps=still
    )
    assert ignored.wind_ignored
    assert ignored.total_time_s == pytest.approx(2000.0 / still, rel=1e-9)


def test_energy_above_cp_falls_linearly_in_time() -> None:
    grade, power = 0.03, 300.0
    course = straight_course(2000.0, grade, 41)
    v = steady_speed_mps(power, grade, RIDER)
    result = simulate(course, RIDER, SUB_6, constant_power_plan(course, power), v0_mps=v)
    # Eq. (10a): w(t) = AWC − (u − CP)·t, evaluated in closed form from t; t itself is exact to
    # ~1e-12 relative, so w agrees to round-off of AWC (~1e-12 J); 1e-9 J leaves margin.
    assert result.w_j == pytest.approx(SUB_6.awc_j - (power - SUB_6.cp_w) * result.time_s, abs=1e-9)
    assert result.time_s == pytest.approx(course.distance_m / v, rel=1e-9)
    assert result.min_w_at_m == 2000.0


def test_energy_below_cp_recovers_linearly_up_to_the_cap() -> None:
    power = 150.0
    course = straight_course(5000.0, 0.0, 51)
    v = steady_speed_mps(power, 0.0, RIDER)
    w0 = 6000.0
    result = simulate(course, RIDER, SUB_6, constant_power_plan(course, power), v0_mps=v, w0_j=w0)
    # Eq. (10b), Sub 6: CP − (a·u + b) = 269 − (0.1072·150 + 237.5) = 15.42 W, capped at AWC.
    rate = 269.0 - (0.1072 * power + 237.5)
    expected = np.minimum(SUB_6.awc_j, w0 + rate * course.distance_m / v)
    assert result.w_j == pytest.approx(expected, abs=1e-8)
    assert result.w_j[-1] == SUB_6.awc_j  # the cap is met inside the course and held there
    assert np.all(result.w_j <= SUB_6.awc_j)


# ---------------------------------------------------------------- independent reference


def hilly_course() -> Course:
    distance = np.linspace(0.0, 10000.0, 201)
    elevation = 30.0 * np.sin(2 * np.pi * distance / 4000.0) + 8.0 * np.sin(
        2 * np.pi * distance / 900.0 + 1.0
    )
    return Course(distance_m=distance, elevation_m=elevation)


def varying_plan() -> PowerPlan:
    # Edges off the course's 50 m grid; a hard start, long easy stretches (recovery reaches
    # the cap), efforts above CP, and one far above it.
    edges = np.array([0.0, 310.0, 1234.5, 2777.0, 3100.0, 4321.0, 5555.5, 6000.0, 7777.0, 8888.8])
    edges = np.append(edges, 10000.0)
    power = np.array([420.0, 120.0, 180.0, 350.0, 90.0, 300.0, 520.0, 200.0, 280.0, 330.0])
    return PowerPlan(distance_m=edges, power_w=power)


def reference_ride(
    course: Course,
    plan: PowerPlan,
    physiology: Physiology,
    *,
    v0_mps: float,
    enforce: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (8)-(10) in the distance domain with DOP853 at rtol 1e-12, one call per interval,
    w integrated as a state; the cap and the power limit are located as solve_ivp events."""
    cp, awc = physiology.cp_w, physiology.awc_j
    a, b = physiology.recovery_a or 1.0, physiology.recovery_b_w or 0.0
    alpha = physiology.alpha_per_s
    m, g, crr = RIDER.total_mass_kg, GRAVITY_M_S2, RIDER.crr
    points = np.union1d(course.distance_m, plan.distance_m)
    state = np.array([0.0, v0_mps, awc])
    out = [state.copy()]
    for left, right in itertools.pairwise(points):
        middle = 0.5 * (left + right)
        j = np.searchsorted(course.distance_m, middle) - 1
        theta = math.atan(
            (course.elevation_m[j + 1] - course.elevation_m[j])
            / (course.distance_m[j + 1] - course.distance_m[j])
        )
        planned = plan.power_w[np.searchsorted(plan.distance_m, middle) - 1]
        recovering = planned < cp and cp - (a * planned + b) > 0.0
        capped = recovering and state[2] >= awc
        limited = enforce and cp + alpha * state[2] < planned

        def rhs(s, y, planned, theta, capped, limited):
            v, w = y[1], y[2]
            u = cp + alpha * w if limited else planned
            accel = u / (m * v) - g * (math.sin(theta) + crr * math.cos(theta))
            accel -= DRAG_KG_M * v * v / m
            rate = 0.0 if capped else (-(u - cp) if u >= cp else cp - (a * u + b))
            return [1.0 / v, accel / v, rate / v]

        def reaches_cap(s, y, planned, theta, capped, limited):
            return y[2] - awc

        def reaches_limit(s, y, planned, theta, capped, limited):
            return cp + alpha * y[2] - planned

        reaches_cap.terminal, reaches_cap.direction = True, 1
        reaches_limit.terminal, reaches_limit.direction = True, -1
        s = left
        while s < right:
            events = []
            if not capped and not limited:
                events.append(reaches_cap)
                if enforce:
                    events.append(reaches_limit)
            solution = solve_ivp(
                rhs,
                (s, right),
                state,
                method="DOP853",
                rtol=1e-12,
                atol=1e-12,
                events=events,
                args=(planned, theta, capped, limited),
            )
            state = solution.y[:, -1].copy()
            s = solution.t[-1]
            if solution.status == 1:
                if solution.t_events[0].size:
                    capped, state[2] = True, awc
                else:
                    limited = True
        out.append(state.copy())
    table = np.array(out)
    return points, table[:, 0], table[:, 1], table[:, 2]


@pytest.mark.parametrize("physiology", [SUB_6, SYMMETRIC], ids=["table-II", "symmetric"])
@pytest.mark.parametrize("enforce", [False, True], ids=["as-planned", "limited"])
def test_matches_a_tight_reference_integration(physiology: Physiology, enforce: bool) -> None:
    course, plan = hilly_course(), varying_plan()
    result = simulate(course, RIDER, physiology, plan, v0_mps=1.0, enforce_power_limit=enforce)
    distance, time, speed, w = reference_ride(course, plan, physiology, v0_mps=1.0, enforce=enforce)
    assert result.distance_m == pytest.approx(distance, abs=1e-9)
    # The reference's own error (rtol 1e-12) is negligible; what is measured is the simulator's
    # global error at its default rtol 1e-8, a per-step tolerance: 6e-11 relative in the finish
    # time and 7e-9 in the speed (largest in the first metres, where v rises from 1 m/s).
    # The requirement is 1e-4 (0.01 %); 1e-8 and 1e-7 are asserted.
    assert result.total_time_s == pytest.approx(time[-1], rel=1e-8)
    assert result.speed_mps == pytest.approx(speed, rel=1e-7)
    # w: the simulator's is exact in t, so its error is (u − CP)·δt, a few 1e-6 J; the
    # reference integrates w to rtol 1e-12 of ~1e4 J. 1e-4 J leaves margin.
    assert result.w_j == pytest.approx(w, abs=1e-4)
    assert result.finished
    # The case covers the constraints: the hard start drains w, an easy stretch refills it to
    # the cap (held exactly), and later efforts cross the power limit.
    first_below = int(np.argmax(result.w_j < physiology.awc_j))
    assert first_below > 0 and np.any(result.w_j[first_below:] == physiology.awc_j)
    assert result.min_w_j < 0.5 * physiology.awc_j
    assert result.limited if enforce else result.violations


def test_a_tighter_tolerance_converges_to_the_reference() -> None:
    course, plan = hilly_course(), varying_plan()
    result = simulate(
        course, RIDER, SYMMETRIC, plan, v0_mps=1.0, rtol=1e-11, enforce_power_limit=False
    )
    _, time, speed, _ = reference_ride(course, plan, SYMMETRIC, v0_mps=1.0, enforce=False)
    # Three orders tighter than the default: measured 4e-14 in time and 2e-12 in speed.
    assert result.total_time_s == pytest.approx(time[-1], rel=1e-10)
    assert result.speed_mps == pytest.approx(speed, rel=1e-10)


# ---------------------------------------------------------------- power limit and stalls


def test_violation_starts_where_eq_5_falls_below_the_plan() -> None:
    grade, power = 0.02, 350.0
    course = straight_course(8000.0, grade, 81)
    v = steady_speed_mps(power, grade, RIDER)
    plan = constant_power_plan(course, power)
    result = simulate(course, RIDER, SUB_6, plan, v0_mps=v, enforce_power_limit=False)
    # At constant speed w = AWC − (u − CP)·t meets w* = (u − CP)/alpha at
    # t* = (AWC − w*)/(u − CP): Sub 6, 350 W → w* = 2189.2 J, t* = 121.5 s.
    w_limit = (power - 269.0) / 0.037
    t_limit = (SUB_6.awc_j - w_limit) / (power - 269.0)
    (stretch,) = result.violations
    # The crossing is located on the time state to ~1e-14 s, ~1e-13 m at ~6 m/s.
    assert stretch.start_m == pytest.approx(v * t_limit, abs=1e-6)
    assert stretch.end_m == 8000.0
    assert stretch.worst_requested_w == power
    assert stretch.worst_at_m == 8000.0
    expected_available = 269.0 + 0.037 * (SUB_6.awc_j - (power - 269.0) * 8000.0 / v)
    assert stretch.worst_available_w == pytest.approx(expected_available, abs=1e-6)
    assert not result.limited


def test_enforced_limit_holds_cp_plus_alpha_w_and_w_decays_exponentially() -> None:
    grade, power = 0.02, 350.0
    course = straight_course(8000.0, grade, 81)
    v = steady_speed_mps(power, grade, RIDER)
    result = simulate(
        course, RIDER, SUB_6, constant_power_plan(course, power), v0_mps=v, enforce_power_limit=True
    )
    # held at the limit, and the plan's ask beyond it still reported, over the same stretch
    assert result.violations == result.limited
    w_limit = (power - 269.0) / 0.037
    t_limit = (SUB_6.awc_j - w_limit) / (power - 269.0)
    (stretch,) = result.limited
    assert stretch.start_m == pytest.approx(v * t_limit, abs=1e-6)
    # At the limit dw/dt = −alpha·w (Eq. 5 in Eq. 10a): w = w*·exp(−alpha·(t − t*)).
    after = result.distance_m > stretch.start_m
    expected = w_limit * np.exp(-0.037 * (result.time_s[after] - t_limit))
    assert result.w_j[after] == pytest.approx(expected, rel=1e-9)
    assert np.all(result.w_j >= 0.0)
    assert np.all(result.power_w <= power + 1e-9)
    assert result.power_w[-1] < power  # the rider slowed to the limit
    assert result.total_time_s > 8000.0 / v


def test_empty_tank_without_alpha_holds_cp() -> None:
    course = straight_course(4000.0, 0.0, 41)
    no_alpha = Physiology(cp_w=269.0, awc_j=2000.0)
    result = simulate(
        course, RIDER, no_alpha, constant_power_plan(course, 400.0), enforce_power_limit=True
    )
    # 2000 J at 131 W above CP last 15.27 s; after that w stays 0 and the rider holds CP.
    assert result.min_w_j == 0.0
    assert result.w_j[-1] == 0.0
    assert result.power_w[-1] == 269.0
    assert result.speed_mps[-1] == pytest.approx(steady_speed_mps(269.0, 0.0, RIDER), rel=1e-6)


def test_plan_above_the_peak_power_is_reported() -> None:
    course = straight_course(1000.0, 0.0, 11)
    capped = Physiology(cp_w=269.0, awc_j=12030.0, max_power_w=700.0)
    plan = PowerPlan(distance_m=np.array([0.0, 150.0, 1000.0]), power_w=np.array([800.0, 250.0]))
    result = simulate(course, RIDER, capped, plan, v0_mps=5.0, enforce_power_limit=False)
    (stretch,) = result.violations
    assert (stretch.start_m, stretch.end_m) == (0.0, 150.0)
    assert (stretch.worst_requested_w, stretch.worst_available_w) == (800.0, 700.0)
    assert not result.limited
    limited = simulate(course, RIDER, capped, plan, v0_mps=5.0)
    assert limited.violations == limited.limited == (stretch,)
    assert limited.power_w[0] == 700.0


def test_coasting_up_a_climb_stalls_where_the_analytic_speed_reaches_the_stall_speed() -> None:
    grade, v0 = 0.08, 10.0
    course = straight_course(2000.0, grade, 101)
    result = simulate(course, RIDER, SUB_6, constant_power_plan(course, 0.0), v0_mps=v0)
    # ½ d(v²)/ds = −k·(v² + q), q = F/½ρCdA: v² + q = (v0² + q)·e^{−2ks}.
    k = DRAG_KG_M / RIDER.total_mass_kg
    q = slope_force_n(grade) / DRAG_KG_M
    stall_m = math.log((v0**2 + q) / (STALL_SPEED_MPS**2 + q)) / (2 * k)
    # Located by Newton on the step to ~1e-14 m/s in v; the integration error (rtol 1e-8 of
    # ~60 m) dominates: 1e-6 m.
    assert result.stalled_at_m == pytest.approx(stall_m, abs=1e-6)
    assert result.distance_m[-1] == result.stalled_at_m
    assert result.speed_mps[-1] == STALL_SPEED_MPS
    assert not result.finished and result.total_time_s == math.inf


def test_a_climb_the_power_cannot_hold_is_reported_not_hung() -> None:
    distance = np.array([0.0, 500.0, 1500.0])
    course = Course(distance_m=distance, elevation_m=np.array([0.0, 0.0, 300.0]))
    result = simulate(course, RIDER, SUB_6, constant_power_plan(course, 60.0), v0_mps=8.0)
    # At 60 W a 30 % climb holds only ~0.25 m/s, below the 0.5 m/s stall speed.
    assert steady_speed_mps(60.0, 0.3, RIDER) < STALL_SPEED_MPS
    assert result.stalled_at_m is not None and 500.0 < result.stalled_at_m < 1500.0
    assert result.speed_mps[-1] == STALL_SPEED_MPS
    assert "stalled" in result.notes[-1]


# ---------------------------------------------------------------- input checks and output


def test_bad_plans_and_start_states_are_refused() -> None:
    course = straight_course(1000.0, 0.0, 11)
    with pytest.raises(InputError, match="increase"):
        PowerPlan(distance_m=np.array([0.0, 500.0, 400.0]), power_w=np.array([200.0, 200.0]))
    with pytest.raises(InputError, match="≥ 0"):
        PowerPlan(distance_m=np.array([0.0, 1000.0]), power_w=np.array([-5.0]))
    with pytest.raises(InputError, match="finite"):
        PowerPlan(distance_m=np.array([0.0, 1000.0]), power_w=np.array([np.nan]))
    with pytest.raises(InputError, match="needs 1 powers"):
        PowerPlan(distance_m=np.array([0.0, 1000.0]), power_w=np.array([200.0, 200.0]))
    short = PowerPlan(distance_m=np.array([0.0, 800.0]), power_w=np.array([200.0]))
    with pytest.raises(InputError, match="extend the plan"):
        simulate(course, RIDER, SUB_6, short)
    plan = constant_power_plan(course, 200.0)
    with pytest.raises(InputError, match="start speed"):
        simulate(course, RIDER, SUB_6, plan, v0_mps=0.0)
    with pytest.raises(InputError, match="start energy"):
        simulate(course, RIDER, SUB_6, plan, w0_j=-1.0)
    with pytest.raises(InputError, match="start energy"):
        simulate(course, RIDER, SUB_6, plan, w0_j=SUB_6.awc_j + 1.0)
    with pytest.raises(InputError, match="not on the course"):
        simulate(course, RIDER, SUB_6, plan, start_distance_m=1000.0)


def test_a_ride_can_start_part_way_along_the_course() -> None:
    course = straight_course(3000.0, 0.01, 31)
    v = steady_speed_mps(250.0, 0.01, RIDER)
    plan = PowerPlan(distance_m=np.array([1234.0, 3000.0]), power_w=np.array([250.0]))
    result = simulate(course, RIDER, SUB_6, plan, v0_mps=v, start_distance_m=1234.0, w0_j=500.0)
    assert result.distance_m[0] == 1234.0 and result.w_j[0] == 500.0
    assert result.total_time_s == pytest.approx((3000.0 - 1234.0) / v, rel=1e-9)


def test_result_is_json_ready() -> None:
    course = straight_course(1000.0, 0.0, 11)
    result = simulate(course, RIDER, SUB_6, constant_power_plan(course, 300.0))
    data = json.loads(json.dumps(result.to_dict()))
    assert data["total_time_s"] == result.total_time_s
    assert len(data["distance_m"]) == 11 and len(data["power_w"]) == 10
    assert data["steps"] > 0 and data["evaluations"] >= 6 * data["steps"]
