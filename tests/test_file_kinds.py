"""A file given as the wrong kind is refused with what it is: an athlete file or a solution
given as a course, a course given as a recording, a GPX without power."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.io import read_activity_bytes
from pacinglab.io.courses import read_course_bytes

from support.subjects import TABLE_II
from support.writers import write_geojson, write_gpx

POINTS = 40
"""Points of the small track the tests write, 1 s and about 11 m apart."""


def refusal(reader, data: bytes, filename: str) -> str:
    with pytest.raises(InputError) as caught:
        reader(data, filename)
    return str(caught.value)


def solution_document() -> dict:
    """The head of a `pacinglab.solution` document, as `pacinglab solve --json` writes it."""
    return {
        "format": "pacinglab.solution",
        "version": 1,
        "distance_m": [0.0, 100.0],
        "power_w": [300.0],
        "total_time_s": 12.0,
    }


def track() -> dict[str, np.ndarray]:
    index = np.arange(POINTS, dtype=float)
    return {
        "latitude_deg": 45.1 + 1e-4 * index,
        "longitude_deg": np.full(POINTS, 6.2),
        "altitude_m": 200.0 + 0.1 * index,
    }


def test_an_athlete_file_or_a_solution_given_as_a_course_says_what_it_is() -> None:
    athlete = json.dumps(TABLE_II[14]).encode()
    message = refusal(read_course_bytes, athlete, "athlete.json")
    assert message.startswith("athlete.json is an athlete file (cp_w, awc_j, …), not a course;")
    message = refusal(read_course_bytes, json.dumps(solution_document()).encode(), "plan.json")
    assert message.startswith("plan.json is a PacingLab solution (the result of a solve), not a")
    # any other JSON: its top level in words, never "None"
    message = refusal(read_course_bytes, b'{"name": "x", "points": []}', "other.json")
    assert "its top level is an object with keys name, points, not a FeatureCollection" in message


def test_a_course_or_an_athlete_file_given_as_a_recording_says_what_it_is(
    tmp_path: Path,
) -> None:
    positions = track()
    line = np.column_stack(
        (positions["longitude_deg"], positions["latitude_deg"], positions["altitude_m"])
    )
    course = write_geojson(tmp_path / "stage.geojson", [line.tolist()]).read_bytes()
    message = refusal(read_activity_bytes, course, "stage.geojson")
    assert message.startswith("stage.geojson is a GeoJSON course, not an activity recording;")
    athlete = json.dumps(TABLE_II[14]).encode()  # one line, with commas: not a CSV table either
    message = refusal(read_activity_bytes, athlete, "athlete.json")
    assert message.startswith("athlete.json is an athlete file (cp_w, awc_j, …), not an activity")


def test_a_gpx_without_power_says_whether_it_is_a_course_or_a_ride(tmp_path: Path) -> None:
    course = write_gpx(tmp_path / "course.gpx", None, None, **track()).read_bytes()
    message = refusal(read_activity_bytes, course, "course.gpx")
    assert message.startswith(
        f"course.gpx is a course or route ({POINTS} points with positions and elevation, "
        "no times and no power), not a recorded ride;"
    )
    time_s = np.arange(POINTS, dtype=float)
    heart_rate = np.full(POINTS, 140.0)
    ride = write_gpx(
        tmp_path / "ride.gpx", time_s, None, heart_rate_bpm=heart_rate, **track()
    ).read_bytes()
    message = refusal(read_activity_bytes, ride, "ride.gpx")
    # 40 points 1 s apart: 39 s from the first to the last
    assert message.startswith(
        "ride.gpx is a ride of 39 s recorded without a power meter (heart rate, positions): "
        "it has no power channel;"
    )


def test_info_of_a_course_names_it(cli, tmp_path: Path) -> None:
    line = [[6.2, 45.1 + 1e-4 * k, 200.0] for k in range(POINTS)]
    course = write_geojson(tmp_path / "stage.geojson", [line])
    code, _, err = cli("info", course)
    assert code == 2
    assert "stage.geojson is a GeoJSON course, not an activity recording" in err
    assert "starts with bytes" not in err


def test_info_of_a_real_tour_de_france_course_names_it(cli, shared_data: Path) -> None:
    course = shared_data / "courses" / "tdf2024_stage21_ITT_Monaco_Nice.geojson"
    code, _, err = cli("info", course)
    assert code == 2
    assert "is a GeoJSON course, not an activity recording" in err
