"""A recorded ride compared with a plan must be a ride of the plan's course: where both have
positions, the ride follows the course line; without positions only the length is matched, and
the comparison says so."""

from __future__ import annotations

import json

import pytest

from pacinglab.analysis.compare import compare_rides
from pacinglab.analysis.recording import course_offset
from pacinglab.analysis.traces import OFF_COURSE_M, RideTrace
from pacinglab.errors import InputError
from pacinglab.io import read_activity
from pacinglab.io.courses import read_course
from pacinglab.io.series import ActivitySeries
from pacinglab.physics.course import Course
from pacinglab.physics.simulate import constant_power_plan, simulate

from support.course_rides import (
    COURSE,
    RIDER,
    SUB_14,
    off_course_km,
    recorded_ride,
    ride_distance_m,
    write_course,
)
from support.writers import write_csv, write_gpx


def test_a_ride_that_follows_the_course_is_measured_on_it_and_compared():
    series = recorded_ride(COURSE)
    offset = course_offset(series, COURSE)
    # the positions wander 8 m to the side: 95 % of them within 8·sin(0.95·π/2) = 7.98 m of
    # the road; measured to points of the line 5 m apart, at most √(8² + 2.5²) = 8.38 m
    assert 7.9 <= offset.within_m <= 8.4
    assert 7.9 <= offset.max_m <= 8.4
    assert offset.positions == series.time_s.size
    ride = RideTrace.from_recording(series, COURSE, physiology=SUB_14)
    assert ride.warnings == ()
    reference = RideTrace.from_simulation(
        simulate(COURSE, RIDER, SUB_14, constant_power_plan(COURSE, 250.0))
    )
    comparison = compare_rides(reference, ride, labels=("simulated", "recorded"), course=COURSE)
    assert comparison.warnings == ()
    assert comparison.to_dict()["warnings"] == []
    # the same ride: the recorded clock is the simulated one sampled at 1 Hz, and the positions'
    # wander stretches the ride's own length by well under 0.1 %, so the times agree within 1 s
    assert abs(comparison.time_difference_s) < 1.0


def test_the_same_ride_50_km_north_is_refused_with_its_distance():
    series = recorded_ride(COURSE, north_m=50_000.0)
    with pytest.raises(InputError, match="does not follow the course") as refused:
        RideTrace.from_recording(series, COURSE, physiology=SUB_14)
    message = str(refused.value)
    # moved 50 km north of a road that winds ±30° about east, the positions lie at most 50 km
    # from it (the road ran there) and no closer than 50 km less the road's own north-south
    # extent, under 0.6 km here
    assert 49.4 <= off_course_km(message) <= 50.0
    assert f"within {OFF_COURSE_M:.0f} m" in message and "compare a ride of this course" in message
    # the share beyond the limit is 100 − 95 = 5 % (recording.OFFSET_QUANTILE), the rest within
    assert "from the course line, 5 % of them more than" in message
    assert "(a ride of the course keeps 95 % within 100 m)" in message


def test_a_ride_without_positions_is_matched_by_length_only_and_says_so():
    with_positions = recorded_ride(COURSE)
    no_positions = ActivitySeries(
        time_s=with_positions.time_s,
        power_w=with_positions.power_w,
        source_format="csv",
        distance_m=ride_distance_m(with_positions),
    )
    ride = RideTrace.from_recording(no_positions, COURSE, physiology=SUB_14)
    assert ride.warnings == (
        "the ride has no positions: only the ride's length was matched to the course's, not "
        "its road; make sure it is a ride of this course",
    )
    flat_map = Course(distance_m=COURSE.distance_m, elevation_m=COURSE.elevation_m)
    on_a_course_without_positions = RideTrace.from_recording(with_positions, flat_map)
    assert on_a_course_without_positions.warnings[0].startswith("the course has no positions")
    reference = RideTrace.from_simulation(
        simulate(COURSE, RIDER, SUB_14, constant_power_plan(COURSE, 250.0))
    )
    comparison = compare_rides(reference, ride, labels=("optimal", "self-paced"), course=COURSE)
    expected = f"self-paced: {ride.warnings[0]}"
    assert comparison.warnings == (expected,)
    assert comparison.to_dict()["warnings"] == [expected]
    assert f"warning: {expected}" in comparison.summary_lines()


def test_the_cli_refuses_a_ride_off_the_course_with_exit_2(cli, tmp_path, athlete):
    shifted = recorded_ride(COURSE, north_m=50_000.0)
    ride = write_gpx(
        tmp_path / "ride.gpx",
        shifted.time_s,
        shifted.power_w,
        latitude_deg=shifted.latitude_deg,
        longitude_deg=shifted.longitude_deg,
    )
    course = write_course(tmp_path / "course.geojson")
    code, _, err = cli("compare", "--course", course, "--athlete", athlete, "--ride", ride)
    assert code == 2, err
    assert "does not follow the course" in err and "Traceback" not in err
    assert 49.4 <= off_course_km(err) <= 50.0


def test_the_cli_warns_that_a_ride_without_positions_matched_only_the_length(
    cli, tmp_path, athlete
):
    series = recorded_ride(COURSE)
    ride = write_csv(
        tmp_path / "ride.csv", series.time_s, series.power_w, distance_m=ride_distance_m(series)
    )
    course = write_course(tmp_path / "course.geojson")
    arguments = ("compare", "--course", course, "--athlete", athlete, "--ride", ride)
    code, out, err = cli(*arguments, "--preset", "paper")
    assert code == 0, err
    assert "warning: self-paced: the ride has no positions: only the ride's length" in out
    code, out, err = cli(*arguments, "--preset", "paper", "--json")
    assert code == 0, err
    warnings = json.loads(out)["comparisons"]["self-paced"]["warnings"]
    assert warnings == [
        "self-paced: the ride has no positions: only the ride's length was matched to the "
        "course's, not its road; make sure it is a ride of this course"
    ]


def test_a_tour_de_france_course_refuses_a_ride_ridden_elsewhere(shared_data):
    # Lacapelle-Marival – Rocamadour (40.7 km, France) and the Edge 810 ride (41.3 km,
    # Newfoundland): the lengths agree within 3 %, the places are 4,100 km apart
    course = read_course(
        shared_data / "courses" / "tdf2022_stage20_ITT_Lacapelle-Marival_Rocamadour.geojson"
    )
    series = read_activity(shared_data / "rides" / "Edge810-Vector-2013-08-16-15-35-10.fit")
    with pytest.raises(InputError, match="does not follow the course") as refused:
        RideTrace.from_recording(series, course, physiology=SUB_14)
    assert 4000.0 < off_course_km(str(refused.value)) < 4300.0
