"""Comparing two rides of one course: time lost per kilometre, and why."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pacinglab.analysis.compare import compare_rides
from pacinglab.analysis.reasons import terrain_of
from pacinglab.analysis.traces import RideTrace, check_coverage, check_follows, distance_text
from pacinglab.errors import InputError
from pacinglab.io.series import ActivitySeries
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import steady_speed_mps
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import PowerPlan, constant_power_plan, simulate
from pacinglab.solver.baselines import best_constant_power
from pacinglab.solver.result import PacingSolution

from support.subjects import TABLE_II

RIDER = Rider(total_mass_kg=70.0, cda_m2=0.28, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])
METRES_PER_DEGREE = 111_319.490793  # along the equator of WGS84: 2π·6378137 m / 360


def profile_course(edges_m: list[float], grades: list[float], spacing_m: float = 20.0) -> Course:
    """Straight pieces of constant grade between `edges_m`."""
    distance = np.arange(0.0, edges_m[-1] + spacing_m / 2, spacing_m)
    grade = np.array(grades)[np.clip(np.searchsorted(edges_m, distance[1:]) - 1, 0, None)]
    elevation = np.concatenate(([0.0], np.cumsum(grade * np.diff(distance))))
    return Course(distance_m=distance, elevation_m=elevation)


# 2 km flat, 1 km at 6 %, 1 km flat
CLIMB = profile_course([0.0, 2000.0, 3000.0, 4000.0], [0.0, 0.06, 0.0])
# rolling, Greenville-like: flat, 4 % up, 4 % down, flat, 5 % up to 5.5 km, flat to the finish
ROLLING = profile_course(
    [0.0, 1000.0, 2000.0, 3000.0, 4500.0, 5500.0, 6000.0], [0.0, 0.04, -0.04, 0.0, 0.05, 0.0]
)


def ride(course: Course, power_w: float) -> RideTrace:
    """A constant power ridden as given, past the power limit where it asks for more: the
    expected gaps below are those of two steady powers."""
    plan = constant_power_plan(course, power_w)
    return RideTrace.from_simulation(
        simulate(course, RIDER, SUB_14, plan, enforce_power_limit=False)
    )


def recorded(result, *, pause_at_s: float | None = None, pause_s: float = 0.0):
    """The simulated ride as a 1 Hz recorder sees it, eastwards along the equator, with a last
    sample at the finish. With `pause_at_s` (a whole second) the rider stands still there for
    `pause_s` with the recorder paused: its next sample is `pause_s` later at the same place."""
    time_s = np.unique(
        np.append(np.arange(0.0, np.floor(result.total_time_s) + 1.0), result.total_time_s)
    )
    stamps = time_s.copy()
    if pause_at_s is not None:
        at = int(np.searchsorted(time_s, pause_at_s))
        time_s = np.insert(time_s, at + 1, time_s[at])
        stamps = np.insert(stamps, at + 1, stamps[at])
        stamps[at + 1 :] += pause_s
    distance_m = np.interp(time_s, result.time_s, result.distance_m)
    power_w = np.interp(distance_m, result.distance_m[1:], result.power_w)
    return ActivitySeries(
        time_s=stamps,
        power_w=power_w,
        source_format="fit",
        latitude_deg=np.zeros_like(distance_m),
        longitude_deg=distance_m / METRES_PER_DEGREE,
    )


def test_time_lost_per_km_adds_up_and_the_weaker_rider_loses_most_on_the_climb():
    strong, weak = ride(CLIMB, 300.0), ride(CLIMB, 250.0)
    comparison = compare_rides(strong, weak, labels=("300 W ride", "250 W ride"), course=CLIMB)
    lost_s = comparison.time_lost_per_km_s
    # the kilometres are differences of one time gap sampled at the marks: they telescope
    assert lost_s.sum() == pytest.approx(comparison.time_difference_s, abs=1e-9)
    assert comparison.time_difference_s == pytest.approx(weak.total_time_s - strong.total_time_s)
    # Km 2 is ridden at the steady flat speeds (the start from 1 m/s has settled within 1e-3
    # after 1 km: the speed relaxes over about 130 m), so it loses 1000/v(250) − 1000/v(300).
    flat_s = 1000.0 / steady_speed_mps(250.0, 0.0, RIDER) - 1000.0 / steady_speed_mps(
        300.0, 0.0, RIDER
    )
    assert lost_s[1] == pytest.approx(flat_s, abs=0.02)
    # On the 6 % climb time goes almost as 1/P, on the flat as P^(−1/3): the climb costs most,
    # close to the difference of the steady climbing times; the speed each rider carries into
    # the climb is worth about 5 % of it.
    climb_s = 1000.0 / steady_speed_mps(250.0, 0.06, RIDER) - 1000.0 / steady_speed_mps(
        300.0, 0.06, RIDER
    )
    assert comparison.most_lost_km == 2
    assert lost_s[2] == pytest.approx(climb_s, rel=0.08)
    assert lost_s[2] > 2.0 * lost_s[1]
    assert comparison.kms[2].terrain == "climb"
    assert comparison.kms[2].reason.startswith(
        f"lost {lost_s[2]:.1f} s: rode 50 W below the 300 W ride's power"
    )
    assert "on the climb at 2.0 km" in comparison.kms[2].reason


def test_the_common_grid_is_aligned_finite_and_json_ready():
    comparison = compare_rides(ride(CLIMB, 300.0), ride(CLIMB, 250.0), course=CLIMB)
    grid = comparison.grid
    # every 100 m from 0 to 4000 m: 41 points, 40 cells
    np.testing.assert_allclose(grid.distance_m, np.arange(0.0, 4001.0, 100.0))
    for name in (
        "elevation_m",
        "reference_time_s",
        "other_speed_mps",
        "reference_w_j",
        "other_w_j",
    ):
        values = getattr(grid, name)
        assert values.shape == (41,) and np.all(np.isfinite(values))
    assert grid.reference_power_w.shape == grid.other_power_w.shape == (40,)
    # constant-power rides: every cell's mean power is the plan's power
    np.testing.assert_allclose(grid.reference_power_w, 300.0, rtol=1e-12)
    np.testing.assert_allclose(grid.other_power_w, 250.0, rtol=1e-12)
    assert grid.elevation_m[-1] == pytest.approx(60.0)  # 1 km at 6 %
    document = json.loads(json.dumps(comparison.to_dict(), allow_nan=False))
    assert len(document["kms"]) == 4 and document["most_lost_km"] == 2
    assert len(document["grid"]["reference_power_w"]) == 40
    # the km on the climb: both mean powers, its 6 % grade; both rides hold one power (SD 0)
    climb = document["kms"][2]
    assert (climb["reference_power_w"], climb["other_power_w"]) == pytest.approx((300.0, 250.0))
    assert climb["mean_grade"] == pytest.approx(0.06)
    assert document["power_sd_w"] == pytest.approx([0.0, 0.0], abs=1e-9)
    assert document["power_sd_w"] == list(comparison.power_sd_w)


def test_a_solution_compares_like_the_simulation_it_holds():
    # A PacingSolution is a ride at its 100 m step edges; made from a simulation of a plan on
    # those edges it must give the simulation's times at every km mark (the marks are edges).
    edges = np.arange(0.0, 4001.0, 100.0)
    plan = PowerPlan(edges, 260.0 + 40.0 * np.sin(edges[:-1] / 500.0))
    result = simulate(CLIMB, RIDER, SUB_14, plan)
    at_edges = np.searchsorted(result.distance_m, edges)
    assert np.allclose(result.distance_m[at_edges], edges)
    solution = PacingSolution(
        distance_m=edges,
        power_w=plan.power_w,
        speed_mps=result.speed_mps[at_edges],
        w_j=result.w_j[at_edges],
        time_s=result.time_s[at_edges],
        mode=("singular",) * plan.power_w.size,
        total_time_s=result.total_time_s,
        dp_time_s=result.total_time_s,
        preset="paper",
        grid={},
        start={"distance_m": 0.0, "v_mps": 1.0, "w_j": SUB_14.awc_j},
        solve_time_s=0.0,
        notes=("solved from a warm start",),
    )
    trace = RideTrace.from_solution(solution)
    assert (trace.source, trace.notes) == ("solution", ("solved from a warm start",))
    comparison = compare_rides(trace, RideTrace.from_simulation(result))
    assert comparison.notes == ("optimal: solved from a warm start",)
    np.testing.assert_allclose(comparison.time_lost_per_km_s, 0.0, atol=1e-9)
    np.testing.assert_allclose(comparison.grid.reference_power_w, plan.power_w, rtol=1e-9)


def test_a_recorded_ride_mapped_onto_its_course_gives_back_its_own_times():
    # 250 W is 8 W above CP: over 11 min the tank loses 8·T ≈ 5.3 kJ, within AWC.
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, 250.0))
    trace = RideTrace.from_recording(recorded(result), ROLLING, physiology=SUB_14)
    comparison = compare_rides(RideTrace.from_simulation(result), trace, course=ROLLING)
    # the last sample is the finish itself, so the totals agree to round-off
    assert trace.total_time_s == pytest.approx(result.total_time_s, abs=1e-9)
    # between 1 Hz samples distance is taken linear in time: with accelerations up to 1 m/s²
    # (leaving the start) a time-at-distance is off by at most about a·Δt²/8 / v ≈ 0.013 s
    np.testing.assert_allclose(
        comparison.grid.other_time_s, comparison.grid.reference_time_s, atol=0.02
    )
    # Eq. (10) at constant 250 W is exact on any sampling: w = AWC − 8·T at the finish
    assert trace.w_j[-1] == pytest.approx(SUB_14.awc_j - 8.0 * result.total_time_s, abs=1e-6)
    np.testing.assert_allclose(comparison.grid.other_power_w, 250.0, rtol=1e-9)


def test_a_pause_is_left_out_of_the_time_and_refills_the_tank():
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, 250.0))
    series = recorded(result, pause_at_s=300.0, pause_s=60.0)
    trace = RideTrace.from_recording(series, ROLLING, physiology=SUB_14)
    assert series.duration_s == pytest.approx(result.total_time_s + 60.0)
    assert trace.total_time_s == pytest.approx(result.total_time_s, abs=1e-9)
    # the 60 s standing still refill the tank at the 0 W rate of Eq. (10), CP − b =
    # 242 − 222.5 = 19.5 W; the riding spends 8 W above CP for the rest: AWC − 8·T + 19.5·60
    expected_j = SUB_14.awc_j - 8.0 * result.total_time_s + 19.5 * 60.0
    assert trace.w_j[-1] == pytest.approx(expected_j, abs=1e-6)
    assert any("pause" in note for note in trace.notes)


def test_a_ride_that_does_not_cover_the_course_is_refused():
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, 250.0))
    series = recorded(result)
    short = np.asarray(series.longitude_deg) * METRES_PER_DEGREE <= 4000.0
    partial = ActivitySeries(
        time_s=series.time_s[short],
        power_w=series.power_w[short],
        source_format="fit",
        latitude_deg=series.latitude_deg[short],
        longitude_deg=series.longitude_deg[short],
    )
    with pytest.raises(InputError, match=r"covers 4\.00 km of the 6\.00 km course"):
        RideTrace.from_recording(partial, ROLLING)
    # and a simulated ride of a shorter course does not cover the reference's
    with pytest.raises(InputError, match="compare rides of the same course"):
        compare_rides(ride(ROLLING, 250.0), ride(CLIMB, 250.0))


def test_sub_14_over_pacing_blows_up_on_the_last_climb():
    # Sub 14 (Table II) on the rolling course. The better plan is her best constant power; the
    # self-paced ride starts 10 W above it and attacks the last climb 40 W above it. The power
    # limit of Eq. (5) (enforced, as a body enforces it) holds her at CP + alpha·w once the tank
    # runs low: she gains early and gives it back, with interest, on the last climb.
    best = best_constant_power(ROLLING, RIDER, SUB_14)
    plan = PowerPlan(np.array([0.0, 4500.0, 6000.0]), np.array([10.0, 40.0]) + best.power_w)
    self_paced = simulate(ROLLING, RIDER, SUB_14, plan, enforce_power_limit=True)
    assert self_paced.limited  # the limit did cut her power
    comparison = compare_rides(
        RideTrace.from_simulation(best.simulation),
        RideTrace.from_simulation(self_paced),
        course=ROLLING,
    )
    assert comparison.time_difference_s > 1.0
    lost_s = comparison.time_lost_per_km_s
    assert lost_s.sum() == pytest.approx(comparison.time_difference_s, abs=1e-9)
    assert np.all(lost_s[:3] < 0.0)  # the first 3 km, 10 W above, are faster
    # the last climb (4.5-5.5 km) and the finish loses most, at the power limit near CP
    assert comparison.most_lost_km in (4, 5)
    worst = comparison.kms[comparison.most_lost_km]
    assert "below the optimal's power on the climb" in worst.reason
    assert "ran out of W'" in comparison.kms[4].reason
    assert "less W' for the climb at 4.5 km" in comparison.kms[1].reason
    # the constant plan's power does not vary at all; hers does (the paper: 7.2 W more SD)
    assert comparison.power_sd_w[0] == pytest.approx(0.0, abs=1e-9)
    assert comparison.power_sd_w[1] > 5.0


def test_a_greenville_like_ride_below_cp_finishes_with_w_prime_unspent():
    # The paper's Fig. 10: Sub 14 rode below CP in the second half and recovered her W' before
    # the finish. Here: 20 W above the best constant power for 3 km, then 150 W, where Eq. (10)
    # refills at CP − (a·150 + b) = 242 − 234.1 = 7.9 W, about 3.5 kJ over the last 3 km (8 min)
    # while the optimal ends with (P − CP)/alpha ≈ 0.3 kJ.
    best = best_constant_power(ROLLING, RIDER, SUB_14)
    plan = PowerPlan(np.array([0.0, 3000.0, 6000.0]), np.array([best.power_w + 20.0, 150.0]))
    self_paced = simulate(ROLLING, RIDER, SUB_14, plan, enforce_power_limit=True)
    comparison = compare_rides(
        RideTrace.from_simulation(best.simulation),
        RideTrace.from_simulation(self_paced),
        course=ROLLING,
    )
    assert comparison.time_difference_s > 30.0
    assert comparison.most_lost_km >= 3
    assert "finished with" in comparison.kms[-1].reason
    assert "of W' unspent" in comparison.kms[-1].reason
    assert "below the optimal's power" in comparison.kms[comparison.most_lost_km].reason


def test_the_w_prime_reasons_give_the_kilojoules_of_the_two_tanks():
    # Two rides at 10 m/s over 3 km (level in every kilometre), with W' balances set at the km
    # marks and straight between: at 1 km 6.5 kJ against 5.0 kJ (1.5 kJ more), at 2 km 0.3 kJ
    # against 3.0 kJ (2.7 kJ less, and below 5 % of the 8 kJ tank where the optimal is not: ran
    # out), at the finish 2.7 kJ against 0.2 kJ (2.5 kJ unspent).
    distance_m = np.arange(0.0, 3001.0, 100.0)
    marks_m = [0.0, 1000.0, 2000.0, 3000.0]

    def trace(w_at_marks_j):
        return RideTrace(
            distance_m=distance_m,
            time_s=distance_m / 10.0,
            w_j=np.interp(distance_m, marks_m, w_at_marks_j),
        )

    comparison = compare_rides(
        trace([8000.0, 5000.0, 3000.0, 200.0]), trace([8000.0, 6500.0, 300.0, 2700.0])
    )
    assert [km.reason for km in comparison.kms] == [
        "level with the optimal: kept 1.5 kJ more W' than the optimal",
        "level with the optimal: ran out of W' (0.3 kJ left at 2.0 km) and had 2.7 kJ less W' "
        "for the last 1.0 km",
        "level with the optimal: finished with 2.5 kJ of W' unspent",
    ]
    # The JSON form carries the same numbers, None where a ride has no power or no course.
    document = comparison.to_dict()
    assert document["kms"][0] == {
        "start_m": 0.0,
        "end_m": 1000.0,
        "reference_time_s": 100.0,
        "other_time_s": 100.0,
        "time_lost_s": 0.0,
        "reference_power_w": None,
        "other_power_w": None,
        "reference_w_j": 5000.0,
        "other_w_j": 6500.0,
        "mean_grade": None,
        "terrain": None,
        "reason": "level with the optimal: kept 1.5 kJ more W' than the optimal",
    }
    assert document["power_sd_w"] == [None, None]
    assert document["grid"]["reference_power_w"] is None
    assert document["grid"]["other_w_j"][10] == 6500.0
    assert document["labels"] == ["optimal", "self-paced"]


def test_a_recorded_ride_at_exactly_cp_keeps_its_w_prime():
    # Eq. (10) at u = CP: −(u − CP) = 0, so a ride at 242 W from 5000 J ends at 5000 J (the
    # recovery branch would add CP − (a·CP + b) = 0.82 J every second).
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, SUB_14.cp_w))
    trace = RideTrace.from_recording(recorded(result), ROLLING, physiology=SUB_14, w0_j=5000.0)
    np.testing.assert_allclose(trace.w_j, 5000.0, rtol=0, atol=1e-9)


def _by_distance(
    series: ActivitySeries, scale: float = 1.0, odometer_m: float = 0.0
) -> ActivitySeries:
    """The same recording from a device that logs distance (its wheel sensor, from
    `odometer_m`) but no position and no speed."""
    return ActivitySeries(
        time_s=series.time_s,
        power_w=series.power_w,
        source_format="fit",
        distance_m=odometer_m + scale * np.asarray(series.longitude_deg) * METRES_PER_DEGREE,
    )


def test_a_ride_with_only_a_distance_channel_is_mapped_by_it():
    # Without positions the device's distance places the samples, counted from its first value
    # (an odometer at 1.2 km when the ride starts): the times at the grid are the
    # simulation's (as with positions, within 0.02 s), the speed is distance over time between
    # samples: the mean speed over a 1 s step, within a·Δt/2 of the simulated speed (0.2 m/s
    # from 500 m on, where the accelerations at the foot of a climb stay below 0.4 m/s²),
    # and Eq. (10) runs from the W' given: 5000 J − 8 W·T at the finish for 250 W.
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, 250.0))
    trace = RideTrace.from_recording(
        _by_distance(recorded(result), odometer_m=1200.0), ROLLING, physiology=SUB_14, w0_j=5000.0
    )
    comparison = compare_rides(RideTrace.from_simulation(result), trace, course=ROLLING)
    np.testing.assert_allclose(
        comparison.grid.other_time_s, comparison.grid.reference_time_s, atol=0.02
    )
    after_500_m = comparison.grid.distance_m >= 500.0
    np.testing.assert_allclose(
        comparison.grid.other_speed_mps[after_500_m],
        comparison.grid.reference_speed_mps[after_500_m],
        atol=0.2,
    )
    assert trace.w_j[0] == 5000.0
    assert trace.w_j[-1] == pytest.approx(5000.0 - 8.0 * result.total_time_s, abs=1e-6)


def test_a_ride_longer_than_the_course_or_without_positions_is_refused():
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, 250.0))
    series = recorded(result)
    # 5 % more distance than the 6 km course (3 % is the tolerance): a warm-up was recorded
    with pytest.raises(InputError, match=r"the ride is 6\.30 km long but the course 6\.00 km"):
        RideTrace.from_recording(_by_distance(series, scale=1.05), ROLLING)
    # 2.9 % more is within the tolerance
    assert RideTrace.from_recording(_by_distance(series, scale=1.029), ROLLING).time_s[-1] > 0
    one_position = ActivitySeries(
        time_s=series.time_s,
        power_w=series.power_w,
        source_format="fit",
        latitude_deg=np.where(series.time_s == 0.0, 0.0, np.nan),
        longitude_deg=np.where(series.time_s == 0.0, 0.0, np.nan),
    )
    with pytest.raises(InputError, match="fewer than two positions, so it cannot be mapped"):
        RideTrace.from_recording(one_position, ROLLING)
    nothing = ActivitySeries(time_s=series.time_s, power_w=series.power_w, source_format="fit")
    with pytest.raises(InputError, match="neither positions nor distance, so it cannot be mapped"):
        RideTrace.from_recording(nothing, ROLLING)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        (
            {"distance_m": [0.0], "time_s": [0.0]},
            "a ride needs at least two points along the course",
        ),
        (
            {"distance_m": [[0.0, 1.0]], "time_s": [[0.0, 1.0]]},
            "a ride needs at least two points along the course",
        ),
        ({"time_s": [0.0, 1.0]}, "a ride with 3 distances needs 3 times, got 2"),
        ({"time_s": [0.0, np.nan, 2.0]}, "a ride's distances and times must be finite numbers"),
        ({"distance_m": [0.0, np.inf, 2.0]}, "a ride's distances and times must be finite numbers"),
        ({"distance_m": [0.0, 10.0, 10.0]}, "a ride's distances must strictly increase"),
        ({"time_s": [0.0, 2.0, 1.0]}, "a ride's elapsed time must never decrease"),
        (
            {"power_w": [200.0, 200.0, 200.0]},
            "a ride with 3 points needs 2 finite values of power_w",
        ),
        ({"power_w": [200.0, np.nan]}, "a ride with 3 points needs 2 finite values of power_w"),
        ({"speed_mps": [5.0, 5.0]}, "a ride with 3 points needs 3 finite values of speed_mps"),
        ({"w_j": [1.0, np.inf, 1.0]}, "a ride with 3 points needs 3 finite values of w_j"),
    ],
)
def test_each_fault_of_a_ride_trace_is_refused_with_what_is_wrong(fields, message):
    """Three points 10 m apart, 2 s each, with one field spoiled at a time."""
    ride = {"distance_m": [0.0, 10.0, 20.0], "time_s": [0.0, 2.0, 4.0], "source": "test"} | fields
    with pytest.raises(InputError) as refused:
        RideTrace(**ride)
    assert str(refused.value) == message


def test_a_ride_trace_may_stand_still_in_time_and_holds_float_arrays():
    """Two points at the same elapsed time are accepted (never decrease, not strictly); the
    fields become float arrays of the given values (ints included), and a missing power stays
    None."""
    trace = RideTrace(
        distance_m=[0, 10, 20],
        time_s=[0, 0, 4],
        speed_mps=[5, 5, 5],
        w_j=[3, 2, 1],
        source="test",
    )
    assert trace.distance_m.dtype == np.float64 and trace.time_s.dtype == np.float64
    assert trace.distance_m.tolist() == [0.0, 10.0, 20.0]
    assert trace.time_s.tolist() == [0.0, 0.0, 4.0]
    assert trace.speed_mps.tolist() == [5.0, 5.0, 5.0] and trace.w_j.tolist() == [3.0, 2.0, 1.0]
    assert trace.speed_mps.dtype == np.float64 and trace.w_j.dtype == np.float64
    assert trace.power_w is None
    assert trace.total_time_s == 4.0
    # two points are enough, and they may lie half a metre apart
    short = RideTrace(distance_m=[0.0, 0.5], time_s=[0.0, 1.0], power_w=[150], source="test")
    assert short.power_w.dtype == np.float64 and short.total_time_s == 1.0


def _steady(km_times_s: list[float], **fields) -> RideTrace:
    """A ride over 100 m points of len(km_times_s) km, each kilometre at its own steady speed."""
    distance_m = np.arange(0.0, 1000.0 * len(km_times_s) + 1.0, 100.0)
    km_ends_s = np.concatenate(([0.0], np.cumsum(km_times_s)))
    time_s = np.interp(distance_m, 1000.0 * np.arange(len(km_times_s) + 1), km_ends_s)
    return RideTrace(distance_m=distance_m, time_s=time_s, **fields)


@pytest.mark.parametrize(
    ("other_km_s", "head"),
    [
        ([100.0, 100.0, 100.0], "optimal 0:05:00, self-paced 0:05:00: self-paced loses 0.0 s"),
        # 300.5 s reads 0:05:00 (round half to even)
        ([100.0, 100.5, 100.0], "optimal 0:05:00, self-paced 0:05:00: self-paced loses 0.5 s"),
        ([100.0, 99.5, 100.0], "optimal 0:05:00, self-paced 0:05:00: self-paced gains 0.5 s"),
    ],
)
def test_the_summary_gives_the_totals_the_warnings_and_each_km_numbered_from_1(other_km_s, head):
    """Three kilometres of 100 s for the reference; the other ride's times: level (it loses
    0.0 s), half a second slower in km 2 (the most lost) or half a second faster there (the
    other kilometres, level, lose most, the first of them)."""
    comparison = compare_rides(
        _steady([100.0, 100.0, 100.0]), _steady(other_km_s, warnings=("matched by length",))
    )
    most = comparison.most_lost_km
    assert most == (1 if other_km_s[1] > 100.0 else 0)
    assert comparison.summary_lines() == [
        head,
        "warning: self-paced: matched by length",
        *[
            f"km {k + 1}{' (most lost)' if k == most else ''}: {km.reason}"
            for k, km in enumerate(comparison.kms)
        ],
    ]
    assert comparison.summary_lines()[2 + most].startswith(f"km {most + 1} (most lost): ")
    assert (
        comparison.kms[1].reason
        == {
            100.0: "level with the optimal",
            100.5: "lost 0.5 s",
            99.5: "gained 0.5 s",
        }[other_km_s[1]]
    )


@pytest.mark.parametrize(
    ("distance_m", "text"),
    [
        (999.0, "999 m"),
        (1000.0, "1.0 km"),  # from 1 km on, in km
        (1000.5, "1.0 km"),
        (999_000.0, "999.0 km"),
        (999_999.0, "1000.0 km"),
        (1_000_000.0, "1,000 km"),  # from 1,000 km on, whole km
        (1_000_000.5, "1,000 km"),
        (4_012_000.0, "4,012 km"),
    ],
)
def test_a_distance_off_the_course_is_given_in_m_or_km(distance_m, text):
    assert distance_text(distance_m) == text


def test_without_power_or_w_prime_the_reason_is_the_speed_difference():
    """Rides with speed only: 10 m/s against 9 m/s is 3.6 km/h slower (and 11.1 s lost per km),
    11 m/s 3.6 km/h faster; 10.01 m/s is 0.036 km/h, under the 0.05 km/h worth saying."""
    reference = _steady([100.0, 100.0], speed_mps=np.full(21, 10.0))
    for speed_mps, km_s, reason in [
        (9.0, 1000.0 / 9.0, "lost 11.1 s: rode 3.6 km/h slower than the optimal"),
        (11.0, 1000.0 / 11.0, "gained 9.1 s: rode 3.6 km/h faster than the optimal"),
        (10.01, 1000.0 / 10.01, "gained 0.1 s"),
        # 0.02 m/s = 0.072 km/h reads 0.1 km/h; 0.012 m/s = 0.043 km/h is under 0.05 km/h
        (9.98, 1000.0 / 9.98, "lost 0.2 s: rode 0.1 km/h slower than the optimal"),
        (9.988, 1000.0 / 9.988, "lost 0.1 s"),
    ]:
        other = _steady([km_s, km_s], speed_mps=np.full(21, speed_mps))
        comparison = compare_rides(reference, other)
        assert [km.reason for km in comparison.kms] == [reason, reason]
        assert comparison.kms[0].reference_w_j is None and comparison.kms[0].other_power_w is None
    # a speed on one side only says nothing
    unknown = compare_rides(reference, _steady([1000.0 / 9.0] * 2))
    assert unknown.kms[0].reason == "lost 11.1 s"


def test_a_ride_that_alone_knows_its_power_or_its_w_prime_gets_no_clause_about_them():
    """Power or W' is compared only where both rides have it: one ride's alone says nothing
    (and the speed decides; its tank, from 8 to 4 kJ, never runs low)."""
    w_j = np.linspace(8000.0, 4000.0, 21)
    power_w = np.full(20, 250.0)
    speed = np.full(21, 10.0)
    with_all = _steady([100.0, 100.0], speed_mps=speed, w_j=w_j, power_w=power_w)
    bare = _steady([100.0, 100.0], speed_mps=speed)
    for reference, other in ((with_all, bare), (bare, with_all)):
        comparison = compare_rides(reference, other)
        assert [km.reason for km in comparison.kms] == ["level with the optimal"] * 2


def test_the_w_prime_gaps_count_from_half_a_kilojoule():
    """W' differences of exactly 500 J are worth a clause (500 J is the smallest), 200 J is not;
    the kilojoules are those of the two tanks at each km's end."""
    distance_m = np.arange(0.0, 4001.0, 100.0)
    marks_m = [0.0, 1000.0, 2000.0, 3000.0, 4000.0]

    def trace(w_at_marks_j):
        return RideTrace(
            distance_m=distance_m,
            time_s=distance_m / 10.0,
            w_j=np.interp(distance_m, marks_m, w_at_marks_j),
        )

    comparison = compare_rides(
        trace([8000.0, 6000.0, 6000.0, 6000.0, 1000.0]),
        trace([8000.0, 6500.0, 5500.0, 6200.0, 1500.0]),
    )
    assert [km.reason for km in comparison.kms] == [
        "level with the optimal: kept 0.5 kJ more W' than the optimal",
        "level with the optimal: had 0.5 kJ less W' for the last 2.0 km",
        "level with the optimal",
        "level with the optimal: finished with 0.5 kJ of W' unspent",
    ]


def _powered(km_powers_w: list[list[float]], w_at_marks_j=None) -> RideTrace:
    """A ride at 10 m/s over 100 m intervals with the given power in each (a list per km)."""
    power_w = np.concatenate([np.asarray(p, dtype=float) for p in km_powers_w])
    distance_m = np.arange(0.0, 100.0 * power_w.size + 1.0, 100.0)
    w_j = None
    if w_at_marks_j is not None:
        marks_m = 1000.0 * np.arange(len(w_at_marks_j))
        w_j = np.interp(distance_m, marks_m, w_at_marks_j)
    return RideTrace(distance_m=distance_m, time_s=distance_m / 10.0, power_w=power_w, w_j=w_j)


def test_coasting_where_the_other_pedals_is_the_reason_from_200_m_on():
    """The other ride coasts (0 W, under 20 W) over 300 m of a km where the optimal pedals at
    250 W; over 200 m, the shortest that counts, too; over 100 m it is the power gap instead.
    The place is the first coasted 100 m, on the terrain most of them are on."""
    reference = _powered([[250.0] * 10] * 3)
    other = _powered([[250.0] * 10, [250.0] * 2 + [0.0] * 3 + [250.0] * 5, [250.0] * 8 + [0.0] * 2])
    course = profile_course([0.0, 1200.0, 1400.0, 3000.0], [0.0, -0.03, 0.0])
    comparison = compare_rides(reference, other, course=course)
    assert [km.reason for km in comparison.kms[1:]] == [
        "level with the optimal: coasted 300 m where the optimal pedals at 250 W on the "
        "descent at 1.2 km",
        "level with the optimal: coasted 200 m where the optimal pedals at 250 W on the flat "
        "at 2.8 km",
    ]
    one_cell = _powered([[250.0] * 10, [250.0] * 9 + [0.0], [250.0] * 10])
    assert compare_rides(reference, one_cell).kms[1].reason == (
        "level with the optimal: rode 25 W below the optimal's power at 1.0 km"
    )


def test_pedalling_where_the_other_coasts_is_the_reason_from_200_m_on():
    """The optimal coasts to refill over 300 m where the other ride pedals at 150 W."""
    reference = _powered([[250.0] * 10, [250.0] * 5 + [0.0] * 3 + [250.0] * 2])
    other = _powered([[250.0] * 10, [250.0] * 5 + [150.0] * 3 + [250.0] * 2])
    assert compare_rides(reference, other).kms[1].reason == (
        "level with the optimal: pedalled at 150 W where the optimal coasts to refill W' at 1.5 km"
    )
    # on a course the place names its terrain; 1 % is flat (a climb from 2 %)
    gentle = profile_course([0.0, 2000.0], [0.01])
    assert (
        compare_rides(reference, other, course=gentle)
        .kms[1]
        .reason.endswith("coasts to refill W' on the flat at 1.5 km")
    )


@pytest.mark.parametrize(
    ("other_w", "clause"),
    [
        (253.0, "held the optimal's power (within 5 W)"),
        (247.0, "held the optimal's power (within 5 W)"),
        (265.0, "went 15 W above the optimal at 0.0 km"),
    ],
)
def test_a_power_gap_under_5_w_is_the_same_power(other_w, clause):
    comparison = compare_rides(_powered([[250.0] * 10]), _powered([[other_w] * 10]))
    assert comparison.kms[0].reason == f"level with the optimal: {clause}"


def test_three_clauses_are_joined_by_commas_and_a_last_and():
    """Km 2: the other ride ran out of W' (0.3 kJ at 2.0 km, under 5 % of 8 kJ), rode 50 W
    below the optimal and had 2.7 kJ less W' for what follows."""
    reference = _powered([[250.0] * 10] * 3, [8000.0, 5000.0, 3000.0, 200.0])
    other = _powered([[250.0] * 10, [200.0] * 10, [250.0] * 10], [8000.0, 6500.0, 300.0, 2700.0])
    assert compare_rides(reference, other).kms[1].reason == (
        "level with the optimal: ran out of W' (0.3 kJ left at 2.0 km), rode 50 W below the "
        "optimal's power at 1.0 km and had 2.7 kJ less W' for the last 1.0 km"
    )


def test_the_power_sd_is_time_weighted_over_the_100_m_cells():
    """A km at 300 W and a km at 200 W, 100 s each: mean 250 W, SD 50 W; the same km at 200 W
    ridden in 300 s weights it 3:1, mean 225 W, SD √(0.25·75² + 0.75·25²) = 43.3 W."""
    even = compare_rides(_powered([[300.0] * 10, [200.0] * 10]), _powered([[250.0] * 20]))
    assert even.power_sd_w == pytest.approx((50.0, 0.0), abs=1e-9)
    distance_m = np.arange(0.0, 2001.0, 100.0)
    slow = RideTrace(
        distance_m=distance_m,
        time_s=np.interp(distance_m, [0.0, 1000.0, 2000.0], [0.0, 100.0, 400.0]),
        power_w=np.array([300.0] * 10 + [200.0] * 10),
    )
    assert compare_rides(slow, slow).power_sd_w[0] == pytest.approx(
        math.sqrt(0.25 * 75.0**2 + 0.75 * 25.0**2), rel=1e-12
    )


@pytest.mark.parametrize(
    ("end_m", "km_ends_m"),
    [
        (2000.0005, [1000.0, 2000.0005]),  # a last piece under 1 mm joins the km before
        (1000.0005, [1000.0005]),
        (2000.5, [1000.0, 2000.0, 2000.5]),  # half a metre is a piece of its own
        (0.0005, [0.0005]),  # a ride under 1 mm is one piece
    ],
)
def test_the_kilometres_end_at_the_marks_and_the_finish(end_m, km_ends_m):
    distance_m = np.append(np.arange(0.0, max(end_m - 1e-3, 1e-4), 100.0), end_m)
    trace = RideTrace(distance_m=distance_m, time_s=distance_m / 10.0)
    comparison = compare_rides(trace, trace)
    assert [km.end_m for km in comparison.kms] == km_ends_m
    assert comparison.grid.distance_m[-1] == end_m


def test_what_follows_a_km_with_less_w_prime_is_the_climb_ahead_the_rest_of_it_or_the_end():
    """A climb of 6 % from 1.9 to 2.5 km and one from 3.0 to 3.5 km on 4.5 km: at 1 km the
    climb at 1.9 km follows, at 2 km (100 m up it) the rest of that climb, at 3 km (where the
    second climb starts) that climb, at 4 km the last 0.5 km. Each km ends 1 kJ short."""
    course = profile_course(
        [0.0, 1900.0, 2500.0, 3000.0, 3500.0, 4500.0], [0.0, 0.06, 0.0, 0.06, 0.0]
    )
    distance_m = np.arange(0.0, 4501.0, 100.0)

    def trace(w_at_marks_j):
        marks_m = [0.0, 1000.0, 2000.0, 3000.0, 4000.0, 4500.0]
        w_j = np.interp(distance_m, marks_m, w_at_marks_j)
        return RideTrace(distance_m=distance_m, time_s=distance_m / 10.0, w_j=w_j)

    comparison = compare_rides(
        trace([8000.0] * 6), trace([8000.0, 7000.0, 7000.0, 7000.0, 7000.0, 8000.0]), course=course
    )
    follows = [km.reason.split(" for ")[-1] for km in comparison.kms[:4]]
    assert follows == [
        "the climb at 1.9 km",
        "the rest of the climb",
        "the climb at 3.0 km",
        "the last 0.5 km",
    ]
    # each km's mean grade: 0, 0.6 % (100 m at 6 %), 3 % (500 m), 3 %, 0
    assert [km.terrain for km in comparison.kms] == ["flat", "flat", "climb", "climb", "flat"]


@pytest.mark.parametrize(
    ("grade", "terrain"),
    [(0.02, "climb"), (0.0199, "flat"), (0.0, "flat"), (-0.0199, "flat"), (-0.02, "descent")],
)
def test_a_grade_of_2_percent_or_more_is_a_climb(grade, terrain):
    assert terrain_of(grade) == terrain


def test_the_comparison_s_json_gives_each_km_s_times_powers_and_grade():
    """2 km: the plan at 10 m/s and 250 W throughout; the ride 8 m/s and 200 W over km 2, a
    3 % climb: it loses 125 − 100 = 25 s there, all of its 25 s."""
    course = profile_course([0.0, 1000.0, 2000.0], [0.0, 0.03])
    plan = _powered([[250.0] * 10, [250.0] * 10])
    distance_m = plan.distance_m
    ride_trace = RideTrace(
        distance_m=distance_m,
        time_s=np.interp(distance_m, [0.0, 1000.0, 2000.0], [0.0, 100.0, 225.0]),
        power_w=np.array([250.0] * 10 + [200.0] * 10),
        notes=("left out a pause",),
    )
    document = compare_rides(plan, ride_trace, labels=("plan", "ride"), course=course).to_dict()
    grid = document.pop("grid")
    km_2 = document["kms"][1]
    assert km_2.pop("reason").startswith("lost 25.0 s: rode 50 W below the plan's power")
    assert km_2 == pytest.approx(
        {
            "start_m": 1000.0,
            "end_m": 2000.0,
            "reference_time_s": 100.0,
            "other_time_s": 125.0,
            "time_lost_s": 25.0,
            "reference_power_w": 250.0,
            "other_power_w": 200.0,
            "reference_w_j": None,
            "other_w_j": None,
            "mean_grade": 0.03,
            "terrain": "climb",
        }
    )
    assert document["kms"][0]["other_power_w"] == pytest.approx(250.0)
    del document["kms"]
    # 250 W for 100 s and 200 W for 125 s: SD 50 W·√(100·125)/225 = 24.8 W (time-weighted)
    assert document.pop("power_sd_w") == pytest.approx([0.0, 50.0 * math.sqrt(12500.0) / 225.0])
    assert document.pop("time_lost_per_km_s") == pytest.approx([0.0, 25.0])
    # Fig. 10's numbers: 25 s over 2 km; CV = SD over the mean (250·100 + 200·125)/225 W;
    # VI of the even plan 1; of the ride at most that of its two powers without the 30 s
    # rolling mean, ((100·250⁴ + 125·200⁴)/225)^¼ / 222.2 = 1.0186, and above 1
    assert document.pop("mean_time_lost_per_km_s") == pytest.approx(12.5)
    mean_w = (250.0 * 100.0 + 200.0 * 125.0) / 225.0
    assert document.pop("power_cv") == pytest.approx(
        [0.0, 50.0 * math.sqrt(12500.0) / 225.0 / mean_w]
    )
    plan_vi, ride_vi = document.pop("variability_index")
    assert plan_vi == pytest.approx(1.0)
    assert 1.0 < ride_vi < ((100 * 250.0**4 + 125 * 200.0**4) / 225) ** 0.25 / mean_w
    assert document.pop("w_left_j") == [None, None]  # neither trace has a W' balance
    assert document.pop("mode") == "road"
    assert document == {
        "labels": ["plan", "ride"],
        "start_m": 0.0,
        "end_m": 2000.0,
        "reference_time_s": pytest.approx(200.0),
        "other_time_s": pytest.approx(225.0),
        "time_difference_s": pytest.approx(25.0),
        "most_lost_km": 1,
        "notes": ["ride: left out a pause"],
        "warnings": [],
    }
    assert grid["elevation_m"][-1] == pytest.approx(30.0)


@pytest.mark.parametrize("labels", [("plan",), ("plan", ""), ("plan", 3)])
def test_two_labels_of_text_are_needed(labels):
    with pytest.raises(InputError) as refused:
        compare_rides(_steady([100.0]), _steady([100.0]), labels=labels)
    assert str(refused.value) == "give two labels, one for each ride: (reference, other)"


def test_a_ride_covers_the_range_within_a_metre_and_the_refusals_give_the_kilometres():
    reference = _steady([100.0] * 6)
    distance_m = np.arange(1.0, 6000.0, 100.0)
    within = RideTrace(distance_m=np.append(distance_m, 5999.0), time_s=np.arange(61.0) * 10)
    assert compare_rides(reference, within).end_m == 6000.0
    short = RideTrace(distance_m=np.array([1.5, 5999.0]), time_s=np.array([0.0, 600.0]))
    with pytest.raises(InputError, match=r"the self-paced ride covers 0\.00 to 6\.00 km"):
        compare_rides(reference, short)
    replan = RideTrace(distance_m=np.array([500.0, 3000.0, 6000.0]), time_s=[0.0, 250.0, 550.0])
    late = RideTrace(distance_m=np.array([1600.0, 3000.0, 5999.0]), time_s=[0.0, 140.0, 440.0])
    with pytest.raises(InputError) as refused:
        compare_rides(replan, late)
    assert str(refused.value) == (
        "the self-paced ride covers 1.60 to 6.00 km but the optimal ride goes from 0.50 to "
        "6.00 km; compare rides of the same course"
    )
    course = profile_course([0.0, 3000.0], [0.0])
    with pytest.raises(InputError) as refused:
        compare_rides(reference, reference, course=course)
    assert str(refused.value) == (
        "the course is 3.00 km long but the rides go to 6.00 km; give the course the rides "
        "were ridden on"
    )
    # a course that starts or ends a metre inside the rides still holds them
    inside = Course(distance_m=np.array([1.0, 3000.0, 5999.0]), elevation_m=np.zeros(3))
    assert compare_rides(reference, reference, course=inside).kms[0].terrain == "flat"


def test_a_replan_is_timed_from_the_start_of_its_range():
    """The plan from 1 km on, against a ride of the whole course: the ride's clock counts from
    its 100 s at 1 km, so both take 100 s over the compared km."""
    plan = RideTrace(distance_m=np.array([1000.0, 2000.0]), time_s=np.array([0.0, 100.0]))
    comparison = compare_rides(plan, _steady([100.0, 100.0]))
    assert (comparison.reference_time_s, comparison.other_time_s) == (100.0, 100.0)
    assert comparison.kms[0].start_m == 1000.0


def test_a_cell_ridden_in_no_time_has_no_power_and_a_short_last_piece_has_its_own():
    """Between 100 and 200 m the clock stands still (allowed: elapsed time never decreases):
    that cell's mean power is 0 W, not a division by zero; the last 0.5 m of a 2000.5 m ride
    (0.05 s at 10 m/s) keeps its 250 W."""
    trace = RideTrace(
        distance_m=np.array([0.0, 100.0, 200.0, 300.0]),
        time_s=np.array([0.0, 10.0, 10.0, 20.0]),
        power_w=np.array([250.0, 250.0, 250.0]),
    )
    grid = compare_rides(trace, trace).grid
    assert grid.reference_power_w.tolist() == [250.0, 0.0, 250.0]
    distance_m = np.append(np.arange(0.0, 2001.0, 100.0), 2000.5)
    long = RideTrace(distance_m=distance_m, time_s=distance_m / 10.0, power_w=np.full(21, 250.0))
    last = compare_rides(long, long).kms[-1]
    assert (last.start_m, last.end_m) == (2000.0, 2000.5)
    assert last.reference_power_w == pytest.approx(250.0)


def test_a_recording_that_waits_at_the_start_or_has_no_power_or_pauses_while_moving():
    """30 s standing at the start before the ride: the clock starts on leaving. Without power
    the W' balance is unknown (a note says so). A 60 s pause of the recorder while the rider
    rolled on: its step has no time and no power (0 W), and the rest is the ride's own time."""
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, 250.0))
    series = recorded(result)
    waiting = ActivitySeries(
        time_s=np.concatenate((np.arange(30.0), 30.0 + series.time_s)),
        power_w=np.concatenate((np.zeros(30), series.power_w)),
        source_format="fit",
        latitude_deg=np.zeros(series.time_s.size + 30),
        longitude_deg=np.concatenate((np.zeros(30), series.longitude_deg)),
    )
    trace = RideTrace.from_recording(waiting, ROLLING)
    assert trace.source == "recording"
    assert trace.total_time_s == pytest.approx(result.total_time_s, abs=1e-9)
    assert trace.time_s[0] == 0.0
    no_power = ActivitySeries(
        time_s=series.time_s,
        power_w=None,
        source_format="fit",
        latitude_deg=series.latitude_deg,
        longitude_deg=series.longitude_deg,
    )
    bare = RideTrace.from_recording(no_power, ROLLING, physiology=SUB_14)
    assert bare.w_j is None and bare.power_w is None
    assert bare.notes == ("the ride has no power, so its W' balance is unknown",)
    stamps = series.time_s.copy()
    stamps[301:] += 60.0
    power = series.power_w.copy()
    power[[100, 200]] = np.nan  # missing samples count 0 W
    gap = ActivitySeries(
        time_s=stamps,
        power_w=power,
        source_format="fit",
        latitude_deg=series.latitude_deg,
        longitude_deg=series.longitude_deg,
    )
    paused = RideTrace.from_recording(gap, ROLLING)
    assert paused.total_time_s == pytest.approx(result.total_time_s - 1.0, abs=1e-9)
    step = int(np.flatnonzero(np.diff(paused.time_s) == 0.0)[0])
    assert paused.power_w[step] == 0.0
    zero_s = [int(np.searchsorted(paused.time_s, t)) for t in (100.0, 200.0)]
    assert paused.power_w[[z - 1 for z in zero_s]].tolist() == [0.0, 0.0]


def test_a_recording_with_a_speed_channel_keeps_its_speeds():
    result = simulate(ROLLING, RIDER, SUB_14, constant_power_plan(ROLLING, 250.0))
    series = recorded(result)
    with_speed = ActivitySeries(
        time_s=series.time_s,
        power_w=series.power_w,
        source_format="fit",
        speed_mps=np.full(series.time_s.size, 7.5),
        latitude_deg=series.latitude_deg,
        longitude_deg=series.longitude_deg,
    )
    trace = RideTrace.from_recording(with_speed, ROLLING)
    np.testing.assert_array_equal(trace.speed_mps, 7.5)


def test_a_simulated_ride_that_stalls_is_refused_where_it_stalled():
    wall = profile_course([0.0, 100.0, 1000.0], [0.0, 0.25])
    result = simulate(wall, RIDER, SUB_14, constant_power_plan(wall, 30.0))
    assert not result.finished
    with pytest.raises(InputError) as refused:
        RideTrace.from_simulation(result)
    assert str(refused.value) == (
        f"the simulated ride stalled at {result.stalled_at_m / 1000:.2f} km: it does not "
        "finish the course, so there is no ride to compare"
    )
    assert 0.1 < result.stalled_at_m / 1000 < 1.0
    assert (
        RideTrace.from_simulation(
            simulate(CLIMB, RIDER, SUB_14, constant_power_plan(CLIMB, 250.0))
        ).source
        == "simulation"
    )


@pytest.mark.parametrize(
    ("fields", "refusal"),
    [
        # two positions are enough to measure a ride: 6 km along the equator
        ({"latitude_deg": [0.0, 0.0], "longitude_deg": [0.0, 6000.0 / METRES_PER_DEGREE]}, None),
        # positions where one coordinate is missing are not positions
        (
            {"latitude_deg": [0.0, np.nan, 0.0], "longitude_deg": [0.0, 0.05, np.nan]},
            "the ride has fewer than two positions, so it cannot be mapped",
        ),
        # a latitude alone is no position: the distance channel measures the ride
        ({"latitude_deg": [0.0, 0.0], "distance_m": [500.0, 6500.0]}, None),
        # two distances are enough; the length is counted from the first one
        ({"distance_m": [1200.0, 4200.0, 7200.0]}, None),
        ({"distance_m": [1200.0, 4200.0, np.nan]}, "the ride covers 3.00 km of the 6.00 km"),
    ],
)
def test_a_ride_s_length_comes_from_its_positions_or_its_distances(fields, refusal):
    n = len(next(iter(fields.values())))
    series = ActivitySeries(
        time_s=np.arange(float(n)),
        power_w=None,
        source_format="fit",
        **{name: np.array(values) for name, values in fields.items()},
    )
    course = profile_course([0.0, 6000.0], [0.0])
    if refusal is None:
        assert check_coverage(series, course) is None
    else:
        with pytest.raises(InputError, match=refusal):
            check_coverage(series, course)


def test_the_warning_names_what_has_no_positions():
    course_with = Course(
        distance_m=np.array([0.0, 6000.0]),
        elevation_m=np.zeros(2),
        latitude_deg=np.zeros(2),
        longitude_deg=np.array([0.0, 6000.0 / METRES_PER_DEGREE]),
    )
    course_without = Course(distance_m=np.array([0.0, 6000.0]), elevation_m=np.zeros(2))

    def ride(**positions):
        return ActivitySeries(
            time_s=np.arange(2.0),
            power_w=None,
            source_format="fit",
            distance_m=np.array([0.0, 6000.0]),
            **positions,
        )

    cases = [
        (ride(), course_without, "the ride and the course have no positions"),
        (ride(), course_with, "the ride has no positions"),
        (ride(longitude_deg=np.zeros(2)), course_with, "the ride has no positions"),
        (
            ride(latitude_deg=np.full(2, np.nan), longitude_deg=np.zeros(2)),
            course_with,
            "the ride has no positions",
        ),
        (
            ride(latitude_deg=np.zeros(2), longitude_deg=np.array([0.0, 0.054])),
            course_without,
            "the course has no positions",
        ),
    ]
    for series, course, start in cases:
        (warning,) = check_follows(series, course)
        assert warning.startswith(f"{start}: only the ride's length was matched")


def test_a_climb_of_one_100_m_cell_ahead_is_the_climb_that_follows():
    """One 100 m cell at 5 % from 1 km on a 3 km course: the km ending 1 kJ short at 1 km, where
    that climb starts, has less W' for the climb at 1.0 km (not the rest of one)."""
    course = profile_course([0.0, 1000.0, 1100.0, 3000.0], [0.0, 0.05, 0.0])
    distance_m = np.arange(0.0, 3001.0, 100.0)

    def trace(w_at_marks_j):
        w_j = np.interp(distance_m, [0.0, 1000.0, 2000.0, 3000.0], w_at_marks_j)
        return RideTrace(distance_m=distance_m, time_s=distance_m / 10.0, w_j=w_j)

    comparison = compare_rides(
        trace([8000.0] * 4), trace([8000.0, 7000.0, 8000.0, 8000.0]), course=course
    )
    assert comparison.kms[0].reason == (
        "level with the optimal: had 1.0 kJ less W' for the climb at 1.0 km"
    )


def test_a_km_ridden_in_no_time_has_no_mean_power():
    """The clock stands still over km 2 (elapsed time may stay the same, as over a recorder's
    pause while the rider rolled on): that km's mean power, work over time, is undefined, so
    None, not NaN, and its reason has no power clause (it used to fail on None − None)."""
    distance_m = np.arange(0.0, 3001.0, 100.0)
    time_s = np.interp(distance_m, [0.0, 1000.0, 2000.0, 3000.0], [0.0, 100.0, 100.0, 200.0])
    trace = RideTrace(distance_m=distance_m, time_s=time_s, power_w=np.full(30, 250.0))
    kms = compare_rides(trace, trace).kms
    assert kms[1].reference_power_w is None and kms[1].other_power_w is None
    assert kms[0].reference_power_w == pytest.approx(250.0)
    assert kms[1].reason == "level with the optimal"
