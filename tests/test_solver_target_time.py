"""Target times and average-power caps where the finish time of the plan of μ jumps on the
DP's grid: the least-work plan that finishes by the target (the fastest plan within the cap)
must still be found, and a target faster than the fastest plan refused naming that plan's
time, with its corner caps."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from pacinglab.athlete_profile import AthleteProfile, physiology_of, rider_of
from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import STILL_AIR
from pacinglab.physics.parameters import GRAVITY_M_S2
from pacinglab.physics.simulate import constant_power_plan, simulate
from pacinglab.solver.constraints import (
    AVERAGE_POWER_TOLERANCE_W,
    TARGET_TIME_TOLERANCE_FRACTION,
    TARGET_TIME_TOLERANCE_S,
)
from pacinglab.solver.grid import PRESETS
from pacinglab.solver.prepare import _problem
from pacinglab.solver.problem import PacingProblem, RiderState
from pacinglab.solver.solve import solve
from pacinglab.solver.sweeps import _plan

from support.subjects import TABLE_II

# Table II subject 14 as `pacinglab athlete init` writes it: 70 kg and an 8 kg bike, CdA 0.32,
# Crr 0.004, ρ 1.225 (the profile's defaults)
PROFILE = AthleteProfile(**TABLE_II[14])
RIDER = rider_of(PROFILE)
SUB_14 = physiology_of(PROFILE)
FLAT_M = 10_000.0

# The `default` preset's stated accuracy: its finish within 0.2 % of the optimum (docs/solver.md)
DP_ACCURACY = 2e-3


def target_tolerance_s(target_s: float) -> float:
    """How early a plan for a target may finish: max(0.5 s, 0.1 % of T), the DP's accuracy."""
    return max(TARGET_TIME_TOLERANCE_S, TARGET_TIME_TOLERANCE_FRACTION * target_s)


@pytest.fixture(scope="module")
def flat() -> Course:
    """10 km at 100 m, a point every 100 m."""
    distance_m = np.arange(0.0, FLAT_M + 1.0, 100.0)
    return Course(distance_m, np.full(distance_m.size, 100.0), name="flat")


@pytest.fixture(scope="module")
def fastest(flat):
    return solve(flat, RIDER, SUB_14)


@pytest.fixture(scope="module")
def plan_for(flat):
    """plan_for(T): the solve for target T on the flat, solved once for the module's tests."""
    plans = {}

    def plan(target_s: float):
        if target_s not in plans:
            plans[target_s] = solve(flat, RIDER, SUB_14, target_time_s=target_s)
        return plans[target_s]

    return plan


def steady_power_w(speed_mps: float) -> float:
    """P = (½ρCdA·v² + Crr·m·g)·v: riding at a steady speed on the flat (Eq. 9, v̇ = 0)."""
    drag_n = 0.5 * RIDER.air_density_kg_m3 * RIDER.cda_m2 * speed_mps**2
    return (drag_n + RIDER.crr * RIDER.total_mass_kg * GRAVITY_M_S2) * speed_mps


def steady_speed_mps(power_w: float) -> float:
    low, high = 0.1, 30.0
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if steady_power_w(middle) < power_w else (low, middle)
    return low


def constant_power_time_s(course: Course, power_w: float) -> float:
    return simulate(course, RIDER, SUB_14, constant_power_plan(course, power_w)).total_time_s


def constant_power_for_time_w(course: Course, time_s: float) -> float:
    low, high = 100.0, 400.0
    for _ in range(40):
        middle = 0.5 * (low + high)
        late = constant_power_time_s(course, middle) > time_s
        low, high = (middle, high) if late else (low, middle)
    return high


@pytest.mark.parametrize("target_s", [1000.0, 1020.0, 1040.0])
def test_a_target_on_the_flat_is_met_at_the_constant_power_it_takes(
    flat, fastest, plan_for, target_s
):
    # The least work that covers 10 km in T on the flat lies between two answers one can write
    # down. Below: riding v = 10 km / T steadily from the gun, P = (½ρCdA·v² + Crr·m·g)·v
    # (the drag work ∫½ρCdA·v² ds at a given time is least at a constant speed, by Jensen's
    # inequality; the start at 1 m/s only adds to it): 226.6, 214.7 and 203.7 W for 1000,
    # 1020 and 1040 s. Above: one constant power that finishes at T from the rolling start
    # (the simulator's), 232.2, 219.9 and 208.6 W, a plan the optimum can only beat (to within
    # the DP's accuracy). The finish lies within the target's tolerance before T (0.1 %),
    # never after it; where no multiplier's plan does, the plan mixes two and says so
    plan = plan_for(target_s)
    assert target_s - target_tolerance_s(target_s) <= plan.total_time_s <= target_s
    if plan.constraint["method"] == "mixture":
        assert any("mixes two plans of the DP" in note for note in plan.notes), plan.notes
    average_w = plan.constraint["average_power_w"]
    analytic_w = steady_power_w(FLAT_M / target_s)
    assert analytic_w <= average_w <= constant_power_for_time_w(flat, target_s) * (1 + DP_ACCURACY)
    assert average_w == pytest.approx(analytic_w, rel=0.03)
    # less work than the fastest plan, which spends its W' (243.4 kJ)
    fastest_work_j = float(np.sum(fastest.power_w * np.diff(fastest.time_s)))
    assert plan.constraint["work_j"] < fastest_work_j


@pytest.fixture(scope="module")
def multipliers_plans(flat):
    """(finish, work) of the plan of each multiplier μ = 1/(2x) for x from 165 to 235 W, each
    swept on the whole band: the plans a search for a target of 1000-1040 s chooses among."""
    start = RiderState(distance_m=0.0, speed_mps=1.0, w_j=SUB_14.awc_j)
    asked = PacingProblem(flat, RIDER, SUB_14, STILL_AIR, None, start)
    problem = _problem(asked, PRESETS["default"], None)
    plans = [_plan(problem, 0.5 / x, None) for x in np.geomspace(165.0, 235.0, 9)]
    return [(plan.total_time_s, plan.work_j) for plan in plans if plan.replay.finished]


@pytest.mark.parametrize("target_s", [1000.0, 1020.0, 1040.0])
def test_no_multipliers_plan_that_finishes_by_the_target_has_less_work(
    plan_for, multipliers_plans, target_s
):
    # Every plan of a multiplier is a plan a rider can ride: the least-work plan for T has no
    # more work than any of them that finishes by T (to within the DP's 0.1 %). The finish of
    # the plan of μ jumps on the grid here (x = 190 W finishes in 1006 s, 195 W in 1026 s), so
    # the plan of one μ may finish seconds early, with more work than needed
    plan = plan_for(target_s)
    in_time_j = [work_j for time_s, work_j in multipliers_plans if time_s <= target_s]
    assert in_time_j, multipliers_plans
    assert plan.constraint["work_j"] <= min(in_time_j) * (1.0 + 1e-3)


def test_a_target_with_a_reserve_is_met_keeping_the_reserve(flat):
    # a plan that mixes two plans' powers keeps the W' reserve each of them keeps
    plan = solve(flat, RIDER, SUB_14, target_time_s=1020.0, reserve_j=3000.0)
    assert 1020.0 - target_tolerance_s(1020.0) <= plan.total_time_s <= 1020.0
    assert plan.constraint["reserve_left_j"] >= 3000.0


@pytest.mark.parametrize("cap_w", [245.0, 248.0])
def test_a_cap_just_below_the_fastest_plans_average_is_ridden_at_the_cap(flat, fastest, cap_w):
    # The fastest plan averages 250.5 W, spending its W' above CP (242 W). A cap a few watts
    # below it binds: the plan averages at the cap (to within 1 W), finishing between the
    # fastest plan and one constant power at the cap from the rolling start (where the average
    # of the plan of μ hardly moves as μ grows, the search must still step far enough)
    plan = solve(flat, RIDER, SUB_14, max_avg_power_w=cap_w)
    assert cap_w - AVERAGE_POWER_TOLERANCE_W <= plan.constraint["average_power_w"] <= cap_w
    constant_s = constant_power_time_s(flat, cap_w)
    assert fastest.total_time_s < plan.total_time_s <= constant_s * (1.0 + DP_ACCURACY)


@pytest.mark.parametrize("cap_w", [200.0, 215.0, 230.0])
def test_a_cap_on_the_flat_is_ridden_at_the_cap(flat, cap_w):
    # The fastest plan averaging at most P on the flat: no faster than riding steadily at P
    # from the gun (1047.0, 1019.5 and 994.6 s; the same Jensen bound), no slower than riding P
    # from the rolling start (1056.2, 1028.5 and 1003.4 s), to within the DP's accuracy
    plan = solve(flat, RIDER, SUB_14, max_avg_power_w=cap_w)
    achieved = plan.constraint["average_power_w"]
    assert cap_w - AVERAGE_POWER_TOLERANCE_W <= achieved <= cap_w
    steady_s = FLAT_M / steady_speed_mps(cap_w)
    constant_s = constant_power_time_s(flat, cap_w)
    assert steady_s <= plan.total_time_s <= constant_s * (1.0 + DP_ACCURACY)


NUITS_GEVREY = "tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin.geojson"
REFUSAL = re.compile(r"faster than the fastest plan on this course, [0-9:]+ \(([0-9.]+) s\)")


def test_a_target_refused_on_a_real_course_names_the_fastest_plan_with_its_corners(
    cli, shared_data, tmp_path
):
    # Nuits-St-Georges – Gevrey-Chambertin (25.2 km) has corners whose caps slow the fastest
    # plan by about a minute (0:46:04 with them, 0:45:03 without). A refused target names the
    # fastest plan of the problem asked, the one `solve` prints, the same whatever the target
    course = shared_data / "courses" / NUITS_GEVREY
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps(TABLE_II[14]))
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "--json")
    assert code == 0, err
    fastest_s = json.loads(out)["total_time_s"]
    for target_s in (2000.0, 2730.0):
        code, out, err = cli("solve", "--course", course, "--athlete", athlete,
                             "--target-time-s", target_s, "--json")  # fmt: skip
        if target_s < fastest_s * (1.0 - 1e-3):
            assert code == 2, out
            named = REFUSAL.search(err)
            assert named, err
            assert float(named.group(1)) == pytest.approx(fastest_s, rel=1e-3)
        else:
            assert code == 0, err
            assert json.loads(out)["total_time_s"] <= target_s


def test_a_target_faster_than_the_fastest_plan_is_refused_on_the_flat(flat, fastest):
    with pytest.raises(InputError, match=rf"\({fastest.total_time_s:.1f} s\)"):
        solve(flat, RIDER, SUB_14, target_time_s=900.0)
