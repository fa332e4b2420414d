"""The FIT workout of a plan, decoded by Garmin's SDK: steps, distances and power targets."""

from __future__ import annotations

import dataclasses
from datetime import UTC, datetime

import pytest
from garmin_fit_sdk import Decoder, Stream

from pacinglab.physics.parameters import Physiology
from pacinglab.plans import PlanRide, segment_solution
from pacinglab.plans.fit import fit_workout_bytes
from pacinglab.solver.solve import solve

from conftest import TABLE_II
from plan_courses import PLAN_RIDER, plan_course

SUB_14 = Physiology(**TABLE_II[14])


@pytest.fixture(scope="module")
def plan():
    course = plan_course("hilly", 8000.0)
    solution = solve(course, PLAN_RIDER, SUB_14)
    return segment_solution(solution, SUB_14, ride=PlanRide(course, PLAN_RIDER), name="hilly 8 km")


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
        assert step["wkt_step_name"].startswith(f"{index + 1} {segment.kind} to km ")
    total_m = sum(step["duration_distance"] for step in steps)
    assert total_m == pytest.approx(8000.0, abs=0.005 * len(steps))


def test_a_long_name_is_cut_to_what_a_fit_string_holds(plan):
    long = dataclasses.replace(plan, name="é" * 300)
    workout = decoded(fit_workout_bytes(long))["workout_mesgs"][0]
    assert workout["wkt_name"] == "é" * 127  # 254 bytes of 2-byte characters
