"""The finish with and without the speed limits from one solve where the plan without them
keeps every cap (it is then the plan with them: the limited problem's plans are among the
unlimited one's), and from a second, warm-started solve where a cap binds, which agrees with a
whole limited solve."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import pacinglab.solver.solve as solver
from pacinglab.athlete_profile import parse_athlete
from pacinglab.io.courses import read_course
from pacinglab.physics.course import Course
from pacinglab.physics.descents import SPIN_OUT_TAPER_MPS, SpeedLimits
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import constant_power_plan, simulate
from pacinglab.solver.dp import STEADY_TOLERANCE
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.solve import keeps_speed_limits, prepare, solve_problem
from pacinglab.solver.warmup import ensure_kernels_compiled

from support.descents import course_of_path, hairpin_descent, path
from support.subjects import TABLE_II

PROFILE = parse_athlete({**TABLE_II[14], "mass_kg": 62.0})

DP_ACCURACY = 2 * STEADY_TOLERANCE
"""Two DPs on different speed grids each keep within 0.1 % of their own optimum
(`STEADY_TOLERANCE`), so their finishes agree within twice that."""


def gentle_curves() -> Course:
    """8 km of 200 m straights and 200 m bends of radius 60 m (a cap of 15.5 m/s at the
    default grip) over a rolling ±15 m profile, ridden at 11–13.5 m/s: the caps sit inside the
    DP's speed band (which stops at them) but above every speed the plan rides."""
    x, y = path([(200.0, 0.0), (200.0, 1.0 / 60.0), (200.0, 0.0), (200.0, -1.0 / 60.0)] * 5)
    distance = np.arange(x.size) * 5.0
    return course_of_path(x, y, 300.0 + 15.0 * np.cos(2.0 * np.pi * distance / 4000.0), 5.0)


@pytest.fixture
def solves_counted(monkeypatch) -> list[bool]:
    """One entry per DP solve of a problem (True: with speed limits) in the tests that use it."""
    ensure_kernels_compiled()  # its warm-up solves are not counted
    counted: list[bool] = []
    solved = solver._solved

    def counting(problem, *args, **kwargs):
        counted.append(problem.speed_limits is not None)
        return solved(problem, *args, **kwargs)

    monkeypatch.setattr(solver, "_solved", counting)
    return counted


def _request(course: Course, **options) -> SolveRequest:
    return SolveRequest.from_options(course, PROFILE, options).validate()


def _direct(request: SolveRequest, **changes):
    """The solver called as before: one solve of the request's problem, with whatever limits
    `changes` give."""
    problem = dataclasses.replace(request.problem, **changes)
    return solve_problem(problem, **request.solve_settings())[0]


def test_caps_that_never_bind_cost_one_solve_and_agree_with_a_limited_solve(
    solves_counted,
) -> None:
    request = _request(gentle_curves())
    limits = request.speed_limits
    fractions: list[float] = []
    solution = request.solve(progress=fractions.append)
    assert solves_counted == [False]  # one solve, without the limits
    record = solution.speed_limits
    assert record["time_s"] == record["time_without_s"] == solution.total_time_s
    assert record["binding"] == []
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    # it is the plan without the limits, bit for bit, and it keeps every cap
    free = _direct(request, speed_limits=None)
    assert solution.total_time_s == free.total_time_s
    np.testing.assert_array_equal(solution.power_w, free.power_w)
    assert np.all(solution.speed_mps[1:] < np.array(record["cap_mps"]))
    # the whole limited solve sweeps a different grid (its band stops at caps below the free
    # band's top), and finishes within the DP's accuracy of the same time
    capped = _direct(request)
    edge_caps = prepare(request.course, request.rider, step_m=100.0, speed_limits=limits)
    assert edge_caps.edge_cap_mps.min() < free.grid["v_band_mps"][1]
    assert capped.total_time_s == pytest.approx(solution.total_time_s, rel=DP_ACCURACY)
    assert record["cap_mps"] == capped.speed_limits["cap_mps"]


def test_a_binding_hairpin_solves_again_with_the_limits_from_the_free_plan(
    solves_counted,
) -> None:
    request = _request(hairpin_descent())
    solution = request.solve()
    assert solves_counted == [False, True]
    free = _direct(request, speed_limits=None)
    capped = _direct(request)  # the whole limited solve, from no warm start
    record = solution.speed_limits
    assert record["time_without_s"] == free.total_time_s
    assert record["time_s"] == solution.total_time_s
    assert record["binding"] and record["time_s"] > record["time_without_s"] + 3.0
    # warm-started from the free plan on 8 of the 25 speed nodes, as fast as the whole solve
    assert solution.grid["v_band_mps"] != capped.grid["v_band_mps"]
    assert solution.total_time_s == pytest.approx(capped.total_time_s, rel=DP_ACCURACY)
    assert record["binding"] == capped.speed_limits["binding"]


def test_a_binding_cap_under_a_power_cap_keeps_both(solves_counted) -> None:
    request = _request(hairpin_descent(), max_avg_power_w=240.0, step_m=250.0)
    solution = request.solve()
    assert solves_counted == [False, True]
    capped = _direct(request)
    assert solution.total_time_s == pytest.approx(capped.total_time_s, rel=DP_ACCURACY)
    assert solution.constraint["average_power_w"] <= 240.0
    assert solution.speed_limits["time_without_s"] < solution.total_time_s


def test_the_monaco_nice_corners_bind_and_the_warm_solve_agrees(shared_data) -> None:
    course = read_course(shared_data / "courses" / "tdf2024_stage21_ITT_Monaco_Nice.geojson")
    request = _request(course)
    solution = request.solve()
    capped = _direct(request)
    assert solution.total_time_s == pytest.approx(capped.total_time_s, rel=DP_ACCURACY)
    # the corners of the descents into Nice cost minutes, not seconds
    assert solution.total_time_s - solution.speed_limits["time_without_s"] > 60.0


def test_a_ride_keeps_the_limits_only_below_every_cap_and_the_spin_out_taper() -> None:
    # a flat 1 km at 250 W from 5 m/s: the check passes for a cap just above the fastest
    # speed ridden and fails for one just below it; likewise for the spin-out taper
    flat = Course(distance_m=np.arange(0.0, 1001.0, 10.0), elevation_m=np.zeros(101))
    rider, physiology = (
        Rider(total_mass_kg=70.0, cda_m2=0.28, crr=0.004),
        Physiology(**TABLE_II[14]),
    )
    ride = simulate(flat, rider, physiology, constant_power_plan(flat, 250.0), v0_mps=5.0)
    fastest = float(ride.speed_mps.max())

    def limits(cap_mps: float, spin_out_mps: float | None = None):
        caps = np.full(flat.distance_m.size, cap_mps)
        return SpeedLimits(flat.distance_m, None, caps, caps, None, 3.0, spin_out_mps)

    assert keeps_speed_limits(ride, limits(fastest * 1.001))
    assert not keeps_speed_limits(ride, limits(fastest * 0.999))
    assert keeps_speed_limits(ride, limits(math.inf, fastest + SPIN_OUT_TAPER_MPS + 0.01))
    assert not keeps_speed_limits(ride, limits(math.inf, fastest + SPIN_OUT_TAPER_MPS - 0.01))


def test_the_best_constant_power_keeps_the_corner_limits_the_optimum_keeps() -> None:
    # A constant power is one plan of the limited problem, so the optimum (the least time over
    # them all) finishes no later, within the DP's accuracy; ridden without the caps it would
    # take the hairpin at full speed and appear faster than the optimum.
    from pacinglab.solver.baselines import best_constant_power

    request = _request(hairpin_descent())
    limits = request.speed_limits
    optimal = request.solve()
    limited = best_constant_power(
        request.course, request.rider, request.physiology, speed_limits=limits
    )
    free = best_constant_power(request.course, request.rider, request.physiology)
    replay = limited.simulation
    caps = limits.caps_between(replay.distance_m)
    assert np.all(replay.speed_mps[1:] <= caps * (1.0 + 1e-9))
    assert optimal.total_time_s <= replay.total_time_s * (1.0 + DP_ACCURACY)
    assert free.simulation.total_time_s < optimal.total_time_s  # what the strategies showed


def test_a_request_computes_its_speed_limits_once(monkeypatch) -> None:
    # the curvature and the braking pass run once however often the solve, the baseline and
    # the replay of one request ask for the limits
    import pacinglab.physics.descents as descents

    computed = []
    compute = descents.speed_limits

    def counting(*args, **kwargs):
        computed.append(args)
        return compute(*args, **kwargs)

    monkeypatch.setattr(descents, "speed_limits", counting)
    request = _request(hairpin_descent())
    limits = request.speed_limits
    assert limits is not None and limits.capped
    assert request.problem.speed_limits is limits
    assert request.speed_limits is limits
    assert len(computed) == 1
