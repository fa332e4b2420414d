"""Stopping to recover on a steep climb is never optimal in the model (docs/steep-climbs.md).

The paper's rider stops pedalling for 400 s on the Leysin course (11 % average, 20 % maximum).
With an accurate step and a speed grid that resolves low speeds, the optimum rides the 20 %
ramps at CP (about 1.75 m/s) after an effort above it, and never stops: a second stopped earns
only CP − b = 19.5 J of W' (Eq. 10 at 0 W), which saves at most 19.5 / CP = 0.08 s when spent on
a climb at a power of CP or more.
"""

import numpy as np
import pytest

from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import energy_rate_w, steady_speed_mps
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.solver.solve import solve

from support.subjects import TABLE_II

GRADES = np.array([8, 12, 20, 10, 6, 20, 9, 5]) / 100  # 500 m each: mean 11.25 %, max 20 %
SECTION_M = 500.0
RIDER = Rider(total_mass_kg=70.0, cda_m2=0.32, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])


@pytest.fixture(scope="module")
def leysin_like():
    distance_m = np.arange(0.0, GRADES.size * SECTION_M + 1.0, 25.0)
    grade = GRADES[(distance_m[:-1] // SECTION_M).astype(int)]
    elevation_m = np.concatenate([[400.0], 400.0 + np.cumsum(grade * 25.0)])
    return Course(distance_m=distance_m, elevation_m=elevation_m), grade


@pytest.fixture(scope="module")
def solutions(leysin_like):
    course, _ = leysin_like
    return {preset: solve(course, RIDER, SUB_14, preset=preset) for preset in ("paper", "default")}


def test_the_optimum_never_stops_or_coasts_on_the_climbs(leysin_like, solutions):
    course, grade = leysin_like
    solution = solutions["default"]
    middle_m = 0.5 * (solution.distance_m[:-1] + solution.distance_m[1:])
    climbing = np.interp(middle_m, 0.5 * (course.distance_m[:-1] + course.distance_m[1:]), grade)
    power = np.asarray(solution.power_w)
    # on every step steeper than 4 % the power is CP or more: no coasting, no recovering
    assert power[climbing > 0.04].min() >= SUB_14.cp_w - 1.0
    # never below the steady speed at CP on 20 % (after the standing start): no stop
    floor_mps = steady_speed_mps(SUB_14.cp_w, 0.20, RIDER)
    assert floor_mps == pytest.approx(1.75, abs=0.02)
    assert np.min(solution.speed_mps[1:]) >= floor_mps - 0.02
    assert "coast" not in solution.mode and "recover" not in solution.mode


def test_a_second_stopped_is_worth_less_than_a_tenth_of_a_second():
    # The model's refill at 0 W (Eq. 10: CP − b = 19.5 J/s for Sub 14, with the tank half
    # empty so the cap does not apply), spent at a climbing power P ≥ CP, saves at most 1/P
    # seconds per joule (on a gravity-bound climb time ∝ 1/P): (CP − b)/CP per second stopped.
    refill_w = energy_rate_w(0.0, SUB_14.awc_j / 2, SUB_14)
    assert refill_w == pytest.approx(SUB_14.cp_w - SUB_14.recovery_b_w)
    assert refill_w / SUB_14.cp_w == pytest.approx(0.0806, abs=1e-4)
    # and a full tank does not refill at all: stopping with W' unspent buys nothing
    assert energy_rate_w(0.0, SUB_14.awc_j, SUB_14) == 0.0


def test_the_papers_grid_misjudges_slow_climbs(solutions):
    # The paper's Euler step over 100 m at ~2 m/s is far off: its own estimate of the finish
    # differs from the accurate replay of its plan by more than 10 %, where ours agrees to 0.1 %
    paper, default = solutions["paper"], solutions["default"]
    assert abs(paper.dp_time_s / paper.total_time_s - 1) > 0.10
    assert default.dp_time_s == pytest.approx(default.total_time_s, rel=1e-3)
    assert default.total_time_s < paper.total_time_s
