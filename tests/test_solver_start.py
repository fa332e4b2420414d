"""Where riders start, and plans that the simulator rides as they are written.

A standing start is v0 = 0.1 m/s (the paper's lowest speed node): below the stall speed of
0.5 m/s, but accelerating, which the simulator rides and the solver must too (a stall is a
speed below it while slowing down). Every v0 in the advertised range solves, and a faster start
finishes sooner: from 1 to 5 m/s the rider gains about ½·m·(5² − 1²) = 936 J of kinetic energy
(78 kg), more than a second; from 0.1 to 0.2 m/s only ½·m·(0.2² − 0.1²) = 1.2 J, a few
milliseconds, below what the forward pass resolves (it keeps the previous power where a change
gains under 0.1 % of a step, `STEADY_TOLERANCE`, and reads the value function off a grid).
So the finish must fall by more than `RESOLUTION` where the physics says it falls by more than
that, and may never rise by more than it.
"""

import itertools
import json

import numpy as np
import pytest

from pacinglab.athlete_profile import load_athlete, physiology_of, rider_of
from pacinglab.errors import InputError
from pacinglab.io.courses import read_course
from pacinglab.io.plans import parse_power_plan
from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import PowerPlan, simulate
from pacinglab.solver.solve import solve
from pacinglab.solves.exports import plan_csv, plan_steps

from support.subjects import TABLE_II

RIDER = Rider(total_mass_kg=78.0, cda_m2=0.3, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])
SUB_14_WITHOUT_ALPHA = Physiology(**{**TABLE_II[14], "alpha_per_s": None})
START_SPEEDS_MPS = (0.1, 0.2, 0.5, 1.0, 5.0)
RESOLUTION = 5e-5
"""The forward pass's resolution, relative to the finish time (module docstring)."""


def generated_course(kind: str, length_m: float = 5000.0) -> Course:
    """flat; rolling (±4 % on a 2 km wavelength); steep (1 km flat, then 10 %)."""
    distance_m = np.arange(0.0, length_m + 1.0, 25.0)
    middle = distance_m[:-1]
    grade = {
        "flat": np.zeros(middle.size),
        "rolling": 0.04 * np.sin(2.0 * np.pi * middle / 2000.0),
        "steep": np.where(middle < 1000.0, 0.0, 0.10),
    }[kind]
    elevation_m = np.concatenate([[100.0], 100.0 + np.cumsum(grade * 25.0)])
    return Course(distance_m=distance_m, elevation_m=elevation_m)


@pytest.mark.parametrize("kind", ["flat", "rolling", "steep"])
def test_every_start_speed_solves_and_a_faster_start_finishes_sooner(kind):
    course = generated_course(kind)
    finish_s = []
    for v0_mps in START_SPEEDS_MPS:
        solution = solve(course, RIDER, SUB_14, v0_mps=v0_mps)
        assert solution.start["v_mps"] == v0_mps
        assert solution.speed_mps[0] == v0_mps
        finish_s.append(solution.total_time_s)
    for slower, faster in itertools.pairwise(finish_s):
        assert faster <= slower * (1.0 + RESOLUTION), finish_s
    by_speed = dict(zip(START_SPEEDS_MPS, finish_s, strict=True))
    # 0.1 → 1 m/s: 39 J, about 0.1 s at ~450 W; 1 → 5 m/s: over a second (module docstring)
    assert by_speed[0.1] - by_speed[1.0] > RESOLUTION * by_speed[1.0]
    assert by_speed[1.0] - by_speed[5.0] > 1.0


def test_the_solver_takes_the_start_speeds_the_request_takes():
    # One range for v0 (pacinglab.ranges, 0.1–30 m/s): the core solve refuses what the CLI and
    # the API refuse, in their words (the range, and the km/h slip it looks like); 30 m/s
    # itself solves.
    course = generated_course("flat", 2000.0)
    assert solve(course, RIDER, SUB_14, v0_mps=30.0).speed_mps[0] == 30.0
    with pytest.raises(InputError, match=r"v0_mps = 35 is outside 0\.1–30\.0 m/s; 35 km/h"):
        solve(course, RIDER, SUB_14, v0_mps=35.0)


def test_a_standing_start_below_the_stall_speed_is_ridden_on_a_dead_flat_road():
    # The reproduction: 10 km dead flat, v0 = 0.4 m/s was "too steep to climb above the stall
    # speed near 0.00 km". The first step accelerates through 0.5 m/s.
    distance_m = np.arange(0.0, 10_001.0, 100.0)
    course = Course(distance_m=distance_m, elevation_m=np.full(distance_m.size, 100.0))
    solution = solve(course, RIDER, SUB_14, v0_mps=0.4)
    assert solution.speed_mps[1] > 5.0
    # 10 km at about CP on the flat: 242 W holds 37.6 km/h, so about 16 minutes
    assert 900.0 < solution.total_time_s < 1000.0


@pytest.mark.parametrize("physiology", [SUB_14, SUB_14_WITHOUT_ALPHA], ids=["alpha", "no-alpha"])
@pytest.mark.parametrize("kind", ["rolling", "steep"])
def test_the_replay_rides_the_plan_as_planned(physiology, kind):
    # The solver and its replay hold the same power limit (Eq. 5 where alpha is known, the
    # empty tank where it is not): the replay never has to cut the plan, so the printed finish
    # is the plan shown, and the DP's estimate agrees with it within 0.1 %.
    course = generated_course(kind)
    solution = solve(course, RIDER, physiology)
    assert not [note for note in solution.notes if "held the power limit" in note]
    plan = PowerPlan(distance_m=solution.distance_m, power_w=solution.power_w)
    ride = simulate(course, RIDER, physiology, plan)
    assert ride.limited == () and ride.violations == ()
    assert ride.min_w_j >= 0.0
    np.testing.assert_allclose(ride.power_w, ride.planned_power_w, rtol=1e-3)
    assert ride.total_time_s == pytest.approx(solution.total_time_s, rel=1e-9)
    assert solution.dp_time_s == pytest.approx(solution.total_time_s, rel=1e-3)


@pytest.mark.parametrize("physiology", [SUB_14, SUB_14_WITHOUT_ALPHA], ids=["alpha", "no-alpha"])
@pytest.mark.parametrize("kind", ["flat", "rolling", "steep"])
def test_the_written_plan_is_rideable(cli, tmp_path, athlete_file, physiology, kind):
    # The per-step CSV, rounded as written (powers down to 0.1 W, distances to 0.1 m), ridden
    # by `pacinglab simulate --plan`: never above the limit, W' never below 0.
    course = generated_course(kind)
    course_path = tmp_path / "course.csv"
    rows = [f"{d:.1f},{e:.4f}" for d, e in zip(course.distance_m, course.elevation_m, strict=True)]
    course_path.write_text("distance_m,elevation_m\n" + "\n".join(rows) + "\n")
    profile = athlete_file(physiology)
    read = read_course(course_path)
    loaded = load_athlete(profile)
    solution = solve(read, rider_of(loaded), physiology_of(loaded))
    written = plan_csv(plan_steps(solution.to_dict()))
    read_plan = parse_power_plan(written)
    power_w = read_plan.power_w
    assert np.all(power_w <= solution.power_w + 1e-9)
    plan_path = tmp_path / "plan.csv"
    plan_path.write_text(written)
    code, out, err = cli(
        "simulate", "--course", course_path, "--athlete", profile, "--plan", plan_path, "--json"
    )
    assert code == 0, err
    ride = json.loads(out)
    assert ride["violations"] == [] and ride["limited"] == []
    assert ride["min_w_j"] >= 0.0
    # rounding down costs under 0.1 W on each step, 0.04 % of 250 W: on a climb, where the
    # speed is nearly proportional to the power, that is 0.04 % of the time; less on the flat
    assert ride["total_time_s"] == pytest.approx(solution.total_time_s, rel=4e-4)
    assert read_plan.start_m.size == solution.power_w.size


@pytest.fixture
def athlete_file(tmp_path):
    """An athlete.json of a Physiology, riding RIDER's 78 kg (70 kg and an 8 kg bike)."""

    def write(physiology: Physiology):
        path = tmp_path / "athlete.json"
        numbers = {
            "cp_w": physiology.cp_w,
            "awc_j": physiology.awc_j,
            "alpha_per_s": physiology.alpha_per_s,
            "recovery_a": physiology.recovery_a,
            "recovery_b_w": physiology.recovery_b_w,
            "cda_m2": RIDER.cda_m2,
        }
        path.write_text(json.dumps(numbers))
        return path

    return write
