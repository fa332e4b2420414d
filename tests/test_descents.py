"""Speed limits on descents: corner caps from the course's curvature, braking into them and the
spin-out speed, kept by the DP, the simulator and the replay; off, today's results bit for bit."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from pacinglab.analysis.corners import sharpest_corners
from pacinglab.analysis.replay import replay_ride
from pacinglab.athlete_profile import parse_athlete
from pacinglab.errors import FieldError
from pacinglab.io import read_activity
from pacinglab.io.courses import read_course
from pacinglab.physics.course import Course
from pacinglab.physics.descents import (
    DEFAULT_BRAKING_MPS2,
    DEFAULT_LATERAL_ACCEL_MPS2,
    MIN_TURN_RADIUS_M,
    SPIN_OUT_TAPER_MPS,
    braking_cap_mps,
    propulsive_power_w,
    speed_limits,
    spin_out_speed_mps,
    turn_radius_m,
)
from pacinglab.physics.dynamics import rider_numbers
from pacinglab.physics.simulate import STALL_SPEED_MPS, PowerPlan, constant_power_plan, simulate
from pacinglab.solver.dp import Numerics, _advance_packed
from pacinglab.solver.prepare import _pieces
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.solve import prepare, solve
from pacinglab.solves.schemas import SolveOptions

from support.course_rides import COURSE as WINDING
from support.course_rides import RIDER as WINDING_RIDER
from support.course_rides import SUB_14 as WINDING_SUB_14
from support.course_rides import recorded_ride
from support.descents import course_of_path, hairpin_descent, path
from support.subjects import RIDER, SUB_14, TABLE_II


def circle_course(radius_m: float, laps: float = 1.0, spacing_m: float = 1.0) -> Course:
    """A flat road round a circle of `radius_m` (points `spacing_m` apart along the arc)."""
    angle = np.arange(0.0, laps * 2.0 * math.pi * radius_m + 0.5, spacing_m) / radius_m
    x, y = radius_m * np.sin(angle), radius_m * (1.0 - np.cos(angle))
    return course_of_path(x, y, np.zeros(angle.size), spacing_m)


# ---------------------------------------------------------------- curvature and caps


def test_a_circle_gives_its_radius_and_a_straight_none() -> None:
    # Three points on a circle have that circle as their circumcircle, whatever their spacing:
    # the radius comes back to the accuracy of the local plane (1e-9 over 100 m).
    course = circle_course(40.0)
    radius = turn_radius_m(
        course.distance_m, course.latitude_deg, course.longitude_deg, course.distance_m
    )
    inner = radius[1:-1]
    np.testing.assert_allclose(inner, 40.0, rtol=1e-6)
    assert radius[-1] == math.inf  # at the end the window folds onto one point
    x, _ = path([(500.0, 0.0)])
    straight = course_of_path(x * 0 + 1.0, x, np.zeros(x.size), 5.0)  # due north
    assert np.all(speed_limits(straight).cap_mps == math.inf)


def test_an_out_and_back_turnaround_is_the_tightest_turn() -> None:
    # 1 km north and straight back down the same line: the positions fold onto one line, which
    # no circle passes through; the turn is a U-turn of MIN_TURN_RADIUS_M.
    y = np.r_[np.arange(0.0, 1000.0, 5.0), np.arange(1000.0, -1.0, -5.0)]
    course = course_of_path(np.zeros(y.size), y, np.zeros(y.size), 5.0)
    limits = speed_limits(course)
    turn = int(np.argmin(limits.radius_m))
    assert course.distance_m[turn] == pytest.approx(1000.0, abs=15.0)
    assert limits.radius_m[turn] == MIN_TURN_RADIUS_M
    assert limits.cap_mps[turn] == pytest.approx(math.sqrt(4.0 * 3.0))
    assert np.sum(limits.radius_m < math.inf) <= 7  # only the points whose window folds


def test_the_window_keeps_gps_noise_from_making_hairpins() -> None:
    # A straight road with 1 m of GPS scatter across it: three neighbouring points 5 m apart
    # read hairpins, the 30 m window reads corners an order of magnitude wider (R ≈ h²/2δ).
    rng = np.random.default_rng(7)
    y = np.arange(0.0, 2000.0, 5.0)
    x = rng.normal(0.0, 1.0, y.size)
    course = course_of_path(x, y, np.zeros(y.size), 5.0)
    args = (course.distance_m, course.latitude_deg, course.longitude_deg, course.distance_m)
    windowed = turn_radius_m(*args)[1:-1]
    neighbours = turn_radius_m(*args, half_window_m=5.0)[1:-1]
    assert neighbours.min() < 10.0  # false hairpins
    assert windowed.min() > 4.0 * neighbours.min()
    assert windowed.min() > 25.0


def test_braking_into_a_corner_follows_v_squared_falling_linearly() -> None:
    # v(s)² = v_c² + 2·a·(s_c − s) before a corner at s_c; two corners: the lesser of the two.
    distance = np.arange(0.0, 1001.0, 10.0)
    corner = np.full(distance.size, math.inf)
    corner[50] = 5.0  # at 500 m
    corner[100] = 12.0  # at 1000 m
    cap = braking_cap_mps(distance, corner, 3.0)
    ahead = np.maximum(500.0 - distance, 0.0)
    expected = np.where(distance <= 500.0, np.sqrt(25.0 + 6.0 * ahead), math.inf)
    expected = np.minimum(expected, np.sqrt(144.0 + 6.0 * (1000.0 - distance)))
    np.testing.assert_allclose(cap, expected, rtol=1e-12)
    assert cap[50] == 5.0 and cap[100] == 12.0


def test_the_hairpin_caps_at_the_grip_and_brakes_before_it() -> None:
    course = hairpin_descent()
    limits = speed_limits(course)
    # the arc's radius, read through a 30 m window that takes in the straights either side
    apex = int(np.argmin(limits.radius_m))
    assert 15.0 <= limits.radius_m[apex] < 15.5
    assert limits.cap_mps[apex] == pytest.approx(math.sqrt(4.0 * limits.radius_m[apex]))
    # every cap is the spec's minimum over the corners ahead, computed the slow way
    s, corner = course.distance_m, limits.corner_mps
    slow = [
        np.min(np.sqrt(corner[i:] ** 2 + 2.0 * DEFAULT_BRAKING_MPS2 * (s[i:] - s[i])))
        for i in range(s.size)
    ]
    np.testing.assert_allclose(limits.cap_mps, slow, rtol=1e-12)
    assert limits.cap_mps[apex - 40] > 30.0  # 200 m before it: braking room
    # the caps between two course points are the least at their ends and inside
    caps = limits.caps_between(np.array([0.0, course.distance_m[apex] - 2.5, 3000.0]))
    assert caps[1] == limits.cap_mps[apex]
    assert caps[0] == pytest.approx(limits.cap_mps[apex - 1], rel=0.02)


def test_spin_out_speed_of_a_gear_and_the_power_that_propels() -> None:
    # 53×11 at 120 rpm on a 2.1 m wheel: 2 rev/s × 4.818 × 2.1 m = 20.24 m/s
    assert spin_out_speed_mps(53, 11, 120, 2.1) == pytest.approx(20.236, abs=1e-3)
    assert propulsive_power_w(300.0, 10.0, 15.0) == 300.0
    assert propulsive_power_w(300.0, 15.0 - SPIN_OUT_TAPER_MPS / 2, 15.0) == pytest.approx(150.0)
    assert propulsive_power_w(300.0, 15.0, 15.0) == 0.0
    assert propulsive_power_w(300.0, 25.0, 15.0) == 0.0
    assert propulsive_power_w(300.0, 25.0, math.inf) == 300.0


# ---------------------------------------------------------------- the simulator


def test_a_constant_cap_on_a_flat_road_rides_at_the_cap() -> None:
    # Round a flat circle of 25 m at 4 m/s² the cap is √(4·25) = 10 m/s everywhere; from 10 m/s
    # at 300 W (which would go faster) the rider rides at 10 m/s: t = L / 10 m/s exactly.
    course = circle_course(25.0)
    limits = speed_limits(course)
    result = simulate(
        course, RIDER, SUB_14, constant_power_plan(course, 300.0), v0_mps=10.0,
        speed_limits=limits,
    )  # fmt: skip
    assert result.total_time_s == pytest.approx(course.length_m / 10.0, rel=1e-6)
    free = simulate(course, RIDER, SUB_14, constant_power_plan(course, 300.0), v0_mps=10.0)
    assert free.speed_mps.max() > 10.5


def test_the_simulator_never_rides_above_the_cap_and_brakes_for_the_hairpin() -> None:
    course = hairpin_descent()
    limits = speed_limits(course)
    plan = constant_power_plan(course, 300.0)
    capped = simulate(course, RIDER, SUB_14, plan, v0_mps=5.0, speed_limits=limits)
    caps = limits.caps_between(capped.distance_m)
    assert np.all(capped.speed_mps[1:] <= caps * (1.0 + 1e-12))
    apex_m = course.distance_m[int(np.argmin(limits.radius_m))]
    at_apex = np.interp(apex_m, capped.distance_m, capped.speed_mps)
    assert at_apex <= limits.cap_mps.min() * (1.0 + 1e-9)
    free = simulate(course, RIDER, SUB_14, plan, v0_mps=5.0)
    assert free.speed_mps.max() > 16.0 and capped.total_time_s > free.total_time_s + 3.0


def test_spinning_out_on_the_flat_holds_the_spin_out_speed() -> None:
    # 1000 W on a flat road would go far above 12 m/s; at spin-out the power stops propelling,
    # so the ride settles inside the taper below it.
    distance = np.arange(0.0, 2001.0, 25.0)
    course = Course(distance_m=distance, elevation_m=np.zeros(distance.size))
    limits = speed_limits(course, None, 12.0)
    result = simulate(
        course, RIDER, SUB_14, constant_power_plan(course, 1000.0), v0_mps=5.0,
        enforce_power_limit=False, speed_limits=limits,
    )  # fmt: skip
    assert result.speed_mps.max() <= 12.0
    assert result.speed_mps[-1] > 12.0 - SPIN_OUT_TAPER_MPS


def test_above_spin_out_the_power_makes_no_difference() -> None:
    # Down 10 % from 20 m/s with spin-out at 15 m/s the speed only grows: 0 W and 500 W ride
    # the same (to the integrator's round-off: the W' events of 500 W cut its steps).
    distance = np.arange(0.0, 1001.0, 25.0)
    course = Course(distance_m=distance, elevation_m=-0.1 * distance)
    limits = speed_limits(course, None, 15.0)
    rides = [
        simulate(
            course,
            RIDER,
            SUB_14,
            constant_power_plan(course, power_w),
            v0_mps=20.0,
            speed_limits=limits,
        )
        for power_w in (0.0, 500.0)
    ]
    assert rides[0].total_time_s == pytest.approx(rides[1].total_time_s, rel=1e-12)
    without = simulate(course, RIDER, SUB_14, constant_power_plan(course, 500.0), v0_mps=20.0)
    assert without.total_time_s < rides[1].total_time_s


# ---------------------------------------------------------------- the DP


def test_the_plan_keeps_every_cap_and_loses_time_to_the_hairpin() -> None:
    course = hairpin_descent()
    limits = speed_limits(course)
    free = solve(course, RIDER, SUB_14)
    capped = solve(course, RIDER, SUB_14, speed_limits=limits)
    # the speed at each step edge is at most the cap it arrives under (the replay's, and the
    # DP's own path is replayed from the same powers)
    arriving = [limits.caps_between(np.array([e - 1e-6, e]))[0] for e in capped.distance_m[1:]]
    assert np.all(capped.speed_mps[1:] <= np.array(arriving) * (1.0 + 1e-9))
    record = capped.speed_limits
    assert record["binding"] and record["lateral_accel_mps2"] == DEFAULT_LATERAL_ACCEL_MPS2
    tightest = min(stretch["cap_mps"] for stretch in record["binding"])
    assert tightest == pytest.approx(limits.cap_mps.min(), rel=1e-9)
    # braking from ~17 m/s to under 8 m/s and back costs seconds, not minutes
    assert 3.0 < capped.total_time_s - free.total_time_s < 30.0
    assert capped.dp_time_s == pytest.approx(capped.total_time_s, rel=0.005)
    assert not any("widened" in note for note in capped.notes)


def test_no_dp_transition_ends_above_the_cap() -> None:
    # The DP's own transition (RK4 through the step's pieces) from every speed of 1–25 m/s at
    # powers of 0–1000 W ends each step at most at the cap it arrives under: braking is always
    # allowed, so no state is lost for being too fast, and none lands above a cap.
    course = hairpin_descent()
    limits = speed_limits(course, spin_out_mps=16.0)
    prepared = prepare(course, RIDER, step_m=100.0, speed_limits=limits)
    pieces, rider = _pieces(prepared), rider_numbers(RIDER)
    numerics = Numerics(25.0, STALL_SPEED_MPS, 0.0, prepared.spin_out_mps)
    assert prepared.edge_cap_mps.min() < 8.0
    for step in range(prepared.piece_count.size):
        for speed in np.linspace(1.0, 25.0, 13):
            for power_w in (0.0, 250.0, 1000.0):
                end, elapsed = _advance_packed(speed, power_w, step, pieces, rider, numerics)
                assert 0.0 < end <= prepared.edge_cap_mps[step + 1] * (1.0 + 1e-12)
                assert elapsed > 0.0


def test_the_plan_on_a_circle_at_the_cap_takes_length_over_cap() -> None:
    course = circle_course(25.0, laps=4.0, spacing_m=5.0)
    limits = speed_limits(course)
    cap = float(np.median(limits.cap_mps))
    assert cap == pytest.approx(10.0, rel=1e-3)
    plan = solve(course, RIDER, SUB_14, v0_mps=cap, speed_limits=limits)
    assert plan.total_time_s == pytest.approx(course.length_m / cap, rel=1e-6)
    assert plan.speed_mps.max() <= cap * (1.0 + 1e-9)


def test_the_paper_sweep_keeps_the_cap_on_a_circle() -> None:
    # The paper's backward sweep rides a node above a step's cap at the cap and ends no step
    # above the cap it arrives under: on the circle at a 10 m/s cap its own estimate of the
    # finish is length/cap, give or take the speed node below the cap that the nearest-node
    # rounding lands on (nodes 0.513 m/s apart). Without the caps in its sweep it planned
    # ~12 m/s, some 20 % faster than the replay can ride.
    course = circle_course(25.0, laps=4.0, spacing_m=5.0)
    limits = speed_limits(course)
    cap = float(np.median(limits.cap_mps))
    plan = solve(course, RIDER, SUB_14, v0_mps=cap, speed_limits=limits, preset="paper")
    spacing = (16.0 - 0.1) / 31
    assert course.length_m / cap <= plan.dp_time_s <= course.length_m / (cap - spacing)
    assert plan.total_time_s == pytest.approx(course.length_m / cap, rel=1e-6)


def test_off_is_todays_solve_bit_for_bit() -> None:
    # Figures of the solver before the speed limits existed (commit e624d80), on the winding
    # 5 km course with positions: no limits, and limits whose caps are all infinite, give them.
    # The figures of then agree to 1e-12 (the last bits move with the CPU's vector width and
    # the compiled kernels' order of sums); in one process, no limits and endless caps agree to
    # the bit.
    today = (470.5395829883641, 470.2957270469753)
    plain = solve(WINDING, WINDING_RIDER, WINDING_SUB_14, step_m=250.0)
    assert (plain.total_time_s, plain.dp_time_s) == pytest.approx(today, rel=1e-12)
    limits = speed_limits(WINDING)
    endless = dataclasses.replace(limits, cap_mps=np.full(limits.cap_mps.size, np.inf))
    unlimited = solve(WINDING, WINDING_RIDER, WINDING_SUB_14, step_m=250.0, speed_limits=endless)
    assert (unlimited.total_time_s, unlimited.dp_time_s) == (plain.total_time_s, plain.dp_time_s)
    ride = simulate(WINDING, WINDING_RIDER, WINDING_SUB_14, constant_power_plan(WINDING, 260.0))
    assert ride.total_time_s == pytest.approx(474.0849762310404, rel=1e-12)


# ---------------------------------------------------------------- the request, CLI and API


def test_the_request_has_the_limits_on_by_default_and_null_turns_them_off() -> None:
    course = hairpin_descent()
    profile = parse_athlete({**TABLE_II[14], "mass_kg": 62.0})
    default = SolveRequest.from_options(course, profile, {}).validate()
    assert default.lateral_accel_mps2 == DEFAULT_LATERAL_ACCEL_MPS2
    assert default.speed_limits.capped and default.speed_limits.spin_out_mps is None
    off = SolveRequest.from_options(course, profile, {"lateral_accel_mps2": None}).validate()
    assert off.speed_limits is None
    assert off.options()["lateral_accel_mps2"] is None
    spun = SolveRequest.from_options(
        course, profile, {"lateral_accel_mps2": None, "spin_out_mps": 18.0}
    ).validate()
    assert not spun.speed_limits.capped and spun.speed_limits.spin_out_mps == 18.0
    for name, value in (("lateral_accel_mps2", 40.0), ("spin_out_mps", 2.0)):
        with pytest.raises(FieldError, match=name):
            SolveRequest.from_options(course, profile, {name: value}).validate()
    # the API's options: absent is the default, null is off
    assert SolveOptions.model_validate({}).lateral_accel_mps2 == DEFAULT_LATERAL_ACCEL_MPS2
    assert SolveOptions.model_validate({"lateral_accel_mps2": None}).lateral_accel_mps2 is None
    # a course without positions has no corners to cap
    flat = Course(distance_m=np.arange(0.0, 1001.0, 25.0), elevation_m=np.zeros(41))
    assert SolveRequest.from_options(flat, profile, {}).validate().speed_limits is None


def test_the_request_reports_the_time_with_and_without_the_limits() -> None:
    course = hairpin_descent()
    profile = parse_athlete({**TABLE_II[14], "mass_kg": 62.0})
    solution = SolveRequest.from_options(course, profile, {"step_m": 250.0}).solve()
    record = solution.to_dict()["speed_limits"]
    off = SolveRequest.from_options(
        course, profile, {"step_m": 250.0, "lateral_accel_mps2": None}
    ).solve()
    assert "speed_limits" not in off.to_dict()
    assert record["time_without_s"] == off.total_time_s
    assert record["time_s"] == solution.total_time_s > off.total_time_s
    assert len(record["cap_mps"]) == solution.power_w.size


def test_cli_flags(cli, tmp_path, athlete) -> None:
    course = hairpin_descent()
    csv = tmp_path / "hairpin.csv"
    rows = ["distance_m,elevation_m,latitude,longitude"] + [
        f"{d},{e},{float(lat)!r},{float(lon)!r}"
        for d, e, lat, lon in zip(
            course.distance_m,
            course.elevation_m,
            course.latitude_deg,
            course.longitude_deg,
            strict=True,
        )
    ]
    csv.write_text("\n".join(rows) + "\n")
    base = ["solve", "--course", csv, "--athlete", athlete, "--step-m", "250"]
    code, _, err = cli(*base, "--spin-out-mps", "2")
    assert code == 2 and "spin_out_mps" in err
    code, _, err = cli(*base, "--lateral-accel-mps2", "grippy")
    assert code == 2 and "off" in err
    code, out, _ = cli(*base, "--lateral-accel-mps2", "6", "--spin-out-mps", "19")
    assert code == 0
    assert "speed limits: finish" in out and "spun out" in out
    code, out, _ = cli(*base, "--lateral-accel-mps2", "off", "--json")
    assert code == 0 and "speed_limits" not in json.loads(out)


# ---------------------------------------------------------------- the replay


def test_the_replay_brakes_for_the_corners_of_the_ride() -> None:
    # The winding course's swings are wide (R ≈ 800 m): at a grip of 0.5 m/s² they cap its
    # speed near 20 m/s, above the ride's; a grip that caps them below it slows the replay.
    ride = recorded_ride(WINDING)
    free = replay_ride(ride, WINDING, WINDING_RIDER, WINDING_SUB_14)
    loose = replay_ride(
        ride, WINDING, WINDING_RIDER, WINDING_SUB_14, speed_limits=speed_limits(WINDING, 0.5)
    )
    assert loose.predicted_time_s == free.predicted_time_s
    tight = speed_limits(WINDING, 4.0)
    tight = dataclasses.replace(tight, cap_mps=np.minimum(tight.cap_mps, 8.0))
    slow = replay_ride(ride, WINDING, WINDING_RIDER, WINDING_SUB_14, speed_limits=tight)
    # at most 8 m/s over 5 km: at least 625 s
    assert slow.predicted_time_s >= WINDING.length_m / 8.0 * (1.0 - 1e-9)
    assert any("braked for" in note for note in slow.notes)


def test_a_replay_power_plan_is_ridden_as_the_plan_says_below_the_caps() -> None:
    distance = np.arange(0.0, 501.0, 25.0)
    course = Course(distance_m=distance, elevation_m=np.zeros(distance.size))
    plan = PowerPlan(distance_m=np.array([0.0, 500.0]), power_w=np.array([200.0]))
    limits = speed_limits(course, None, 30.0)  # spin-out far above the ride's speed
    assert (
        simulate(course, RIDER, SUB_14, plan, speed_limits=limits).total_time_s
        == simulate(course, RIDER, SUB_14, plan).total_time_s
    )


# ---------------------------------------------------------------- real rides


def test_riders_take_their_sharpest_corners_below_the_default_limit(shared_data) -> None:
    # The Ardennes ride (docs/validation.md): in its ten sharpest corners the rider used a
    # median lateral acceleration of 1.8 m/s², and rode faster than sqrt(a·R) at the default
    # grip in one of them (4.8 m/s² at R = 17 m).
    path = shared_data / "rides" / "sweatpy-ardennes-4078723797.fit"
    if not path.exists():
        pytest.skip(f"{path} is absent")
    corners = sharpest_corners(read_activity(str(path)), read_course(str(path)))
    assert len(corners) == 10
    used = np.array([corner.lateral_accel_mps2 for corner in corners])
    assert np.median(used) < DEFAULT_LATERAL_ACCEL_MPS2 / 2
    assert sum(c.recorded_mps > c.predicted_mps for c in corners) <= 2
    assert all(c.radius_m < 20.0 for c in corners)


def test_a_course_without_tight_corners_has_none_to_check() -> None:
    # the winding course swings with radii near 800 m: no corner tighter than 60 m
    assert sharpest_corners(recorded_ride(WINDING), WINDING) == []
