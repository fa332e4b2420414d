"""A solve with wind carries the `wind` object of `pacinglab solve --json` in its solution
document: the headwind and feels-like grade of each step, the feels-like elevation at the step
edges and the summary; a solve in still air has none."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pacinglab.athlete_profile import parse_athlete
from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.physics.wind import feels_like_of_plan
from pacinglab.solver.request import SolveRequest

from support.api import SUBJECT_14, add_athlete, make_person, wait_until
from support.course_rides import write_course

API = "/api/v1"
WIND_KEYS = {
    "distance_m",
    "speed_mps",
    "headwind_mps",
    "grade",
    "feels_like_grade",
    "feels_like_elevation_m",
    "summary",
}


def test_a_solve_into_the_wind_has_the_feels_like_profile(client, runtime, tmp_path: Path):
    coach = make_person(runtime, "coach@example.org")
    athlete_id = add_athlete(client, coach)
    course = client.post(
        f"{API}/courses",
        files={"file": ("winding.geojson", write_course(tmp_path / "w.geojson").read_bytes())},
        headers=coach.headers,
    )
    assert course.status_code == 201, course.text
    course_id = course.json()["id"]

    def solve(**options) -> dict:
        answer = client.post(
            f"{API}/solves",
            json={"athlete_id": athlete_id, "course_id": course_id, "options": options},
            headers=coach.headers,
        )
        assert answer.status_code == 202, answer.text
        done = wait_until(client, answer.headers["location"], coach.headers)
        assert done["status"] == "done", done["error"]
        return done["result"]

    # the course heads east (±30°), so a wind from the east (90°) is a headwind everywhere
    options = {"preset": "paper", "wind_speed_mps": 6.0, "wind_from_deg": 90.0}
    result = solve(**options)
    wind = result["wind"]
    assert set(wind) == WIND_KEYS
    steps = len(result["power_w"])
    assert wind["distance_m"] == result["distance_m"]
    for key in ("speed_mps", "headwind_mps", "grade", "feels_like_grade"):
        assert len(wind[key]) == steps, key
    assert len(wind["feels_like_elevation_m"]) == steps + 1
    # at least cos 30° of the 6 m/s on every step, and steeper than the road everywhere
    assert min(wind["headwind_mps"]) >= 6.0 * np.cos(np.radians(30.0)) - 1e-6
    assert all(
        felt > grade for felt, grade in zip(wind["feels_like_grade"], wind["grade"], strict=True)
    )
    summary = wind["summary"]
    assert summary["wind_ignored"] is False
    assert summary["feels_like_climbing_m"] > summary["climbing_m"]
    # the same object as the core's on the stored course and the plan's steps
    with runtime.session_factory() as db_session:
        road = courses_service.road_course(db_session.get(Course, course_id))
    request = SolveRequest.from_options(road, parse_athlete(SUBJECT_14, source="test"), options)
    expected = feels_like_of_plan(
        road, request.rider, request.conditions, result["distance_m"], result["time_s"]
    ).to_dict()
    assert wind["feels_like_elevation_m"] == pytest.approx(expected["feels_like_elevation_m"])
    assert wind["headwind_mps"] == pytest.approx(expected["headwind_mps"])
    assert wind["feels_like_elevation_m"][0] == pytest.approx(road.elevation_m[0])

    assert "wind" not in solve(preset="paper")
