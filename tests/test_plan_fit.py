"""The FIT workout and the FIT course of a plan, decoded by Garmin's SDK: steps, distances and
power targets; the route, its times and the cues."""

from __future__ import annotations

import dataclasses
from datetime import UTC, datetime

import numpy as np
import pytest
from garmin_fit_sdk import Decoder, Stream

from pacinglab.errors import InputError
from pacinglab.physics.parameters import Physiology
from pacinglab.plans import segment_solution
from pacinglab.plans.fit import fit_course_bytes, fit_workout_bytes, step_name
from pacinglab.solver.solve import solve

from support.plan_courses import PLAN_RIDER, plan_course, plan_problem
from support.subjects import TABLE_II

SUB_14 = Physiology(**TABLE_II[14])
METRES_PER_DEGREE = 111195.0
"""One degree of latitude on a sphere of 6371 km, m: the test course runs due north."""


@pytest.fixture(scope="module")
def plan():
    course = plan_course("hilly", 8000.0)
    solution = solve(course, PLAN_RIDER, SUB_14)
    return segment_solution(solution, plan_problem(course, SUB_14), name="hilly 8 km")


def decoded(data: bytes) -> dict:
    decoder = Decoder(Stream.from_byte_array(bytearray(data)))
    assert decoder.is_fit() and decoder.check_integrity()
    decoder = Decoder(Stream.from_byte_array(bytearray(data)))
    messages, errors = decoder.read()
    assert errors == []
    return messages


def test_one_distance_step_per_segment_with_a_power_range_in_watts(plan):
    messages = decoded(fit_workout_bytes(plan, created=datetime(2026, 5, 1, tzinfo=UTC)))
    assert messages["file_id_mesgs"][0]["type"] == "workout"
    workout = messages["workout_mesgs"][0]
    assert workout["sport"] == "cycling"
    assert workout["wkt_name"] == "hilly 8 km"
    assert workout["num_valid_steps"] == len(plan.segments)
    steps = messages["workout_step_mesgs"]
    assert len(steps) == len(plan.segments)
    for index, (step, segment) in enumerate(zip(steps, plan.segments, strict=True)):
        assert step["message_index"] == index
        assert step["duration_type"] == "distance"
        # centimetres on the wire: the decoded distance is the segment's to 5 mm
        assert step["duration_distance"] == pytest.approx(segment.length_m, abs=0.005)
        assert step["target_type"] == "power"
        # watts + 1000, whole watts: within half a watt of the range
        assert step["custom_target_power_low"] - 1000 == pytest.approx(segment.power_low_w, abs=0.5)
        assert step["custom_target_power_high"] - 1000 == pytest.approx(
            segment.power_high_w, abs=0.5
        )
        assert step["notes"] == segment.cue
        # its number and the km at its end, in the 15 characters an Edge shows
        name = step["wkt_step_name"]
        assert len(name) <= 15 and name.startswith(f"{index + 1} ")
        assert f"{segment.end_m / 1000:.1f}" in name
    total_m = sum(step["duration_distance"] for step in steps)
    assert total_m == pytest.approx(8000.0, abs=0.005 * len(steps))


@pytest.mark.parametrize(
    ("index", "kind", "end_m", "shown"),
    [
        (2, "climb", 7_400.0, "3 climb 7.4km"),  # "3 climb to km 7.4" is 17
        (0, "start", 900.0, "1 start 0.9km"),  # "1 start to km 0.9" is 17
        (11, "descent", 29_300.0, "12 to km 29.3"),  # "12 descend 29.3km" is 17
        (99, "coast", 105_200.0, "100 to km 105.2"),
    ],
)
def test_step_names_fit_a_head_unit(index: int, kind: str, end_m: float, shown: str) -> None:
    assert step_name(index, kind, end_m) == shown


@pytest.mark.parametrize(
    ("name", "shown"),
    [
        ("é" * 300, "é" * 15),  # 15 characters, 30 bytes: an Edge shows 15 characters
        ("Col du Galibier ITT 2027", "Col du Galibier"),  # the words that fit, 15 characters
        ("Nuits-St-Georges TT", "Nuits-St-George"),  # a first word of 16: its first 15
        ("TdF24 s7 ITT", "TdF24 s7 ITT"),  # 12 characters: whole
    ],
)
def test_a_long_name_is_cut_to_the_15_characters_an_edge_shows(plan, name, shown):
    long = dataclasses.replace(plan, name=name)
    workout = decoded(fit_workout_bytes(long))["workout_mesgs"][0]
    assert workout["wkt_name"] == shown


def test_the_fit_course_decodes_with_the_route_and_a_cue_at_each_segment():
    flat = plan_course("rolling", 6000.0)
    latitude = 45.0 + flat.distance_m / METRES_PER_DEGREE
    course = dataclasses.replace(
        flat, latitude_deg=latitude, longitude_deg=np.full(latitude.size, 7.0)
    )
    solution = solve(course, PLAN_RIDER, SUB_14)
    plan = segment_solution(solution, plan_problem(course, SUB_14), name="rolling")
    created = datetime(2026, 5, 1, 8, 0, tzinfo=UTC)
    messages = decoded(fit_course_bytes(plan, course, created=created))
    assert messages["file_id_mesgs"][0]["type"] == "course"
    assert messages["course_mesgs"][0]["name"] == "rolling"
    assert messages["course_mesgs"][0]["sport"] == "cycling"
    records = messages["record_mesgs"]
    # one record per course point (25 m apart), from 0 to 6000 m
    assert len(records) == course.points
    distance = np.array([r["distance"] for r in records])
    np.testing.assert_allclose(distance, course.distance_m, atol=0.005)  # cm on the wire
    # semicircles (2^31 per 180°) give back the latitude to 1e-7°, about 1 cm
    lat = np.array([r["position_lat"] for r in records]) * 180.0 / 2**31
    np.testing.assert_allclose(lat, latitude, atol=1e-7)
    assert {r["position_long"] for r in records} == {round(7.0 * 2**31 / 180.0)}
    # altitude: scale 5, so within 0.1 m of the course
    altitude = np.array([r["altitude"] for r in records])
    np.testing.assert_allclose(altitude, course.elevation_m, atol=0.1)
    seconds = np.array([(r["timestamp"] - created).total_seconds() for r in records])
    assert seconds[0] == 0.0 and seconds[-1] == pytest.approx(plan.total_time_s, abs=0.5)
    assert np.all(np.diff(seconds) >= 0)
    points = messages["course_point_mesgs"]
    words = {"start": "start", "climb": "climb", "descent": "descend", "push": "push",
             "steady": "steady", "recover": "ease", "coast": "freewheel"}  # fmt: skip
    names = [p["name"] for p in points]
    # a point per segment start, and one at the finish with the full solution's time
    assert names[:-1] == [f"{s.power_w:.0f} W {words[s.kind]}" for s in plan.segments]
    whole = round(plan.solution_time_s)
    assert names[-1] == f"solve {whole // 3600}:{whole % 3600 // 60:02d}:{whole % 60:02d}"
    assert max(len(name) for name in names) <= 15
    np.testing.assert_allclose(
        [p["distance"] for p in points], [s.start_m for s in plan.segments] + [6000.0], atol=0.005
    )
    # the finish point is when the plan ridden finishes, as the last record and the lap
    finish_s = (points[-1]["timestamp"] - created).total_seconds()
    assert finish_s == pytest.approx(plan.total_time_s, abs=0.5) and finish_s == seconds[-1]
    lap = messages["lap_mesgs"][0]
    assert lap["total_distance"] == pytest.approx(6000.0, abs=0.005)
    assert lap["total_timer_time"] == pytest.approx(plan.total_time_s, abs=0.0005)
    assert [e["event_type"] for e in messages["event_mesgs"]] == ["start", "stop_disable_all"]


def test_the_fit_course_needs_positions(plan):
    with pytest.raises(InputError, match="cannot be written as FIT course"):
        fit_course_bytes(plan, plan_course("hilly", 8000.0))
