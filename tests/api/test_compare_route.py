"""`GET /solves/{id}/compare` refuses a ride ridden off the solve's course, saying how far
off it is, and warns when a ride without positions could be matched by its length only."""

from __future__ import annotations

from pathlib import Path

from pacinglab.jobs.runtime import Runtime

from support.api import add_athlete, add_winding_course, make_person, solve_done
from support.course_rides import COURSE, off_course_km, recorded_ride, ride_distance_m
from support.writers import write_csv, write_gpx

API = "/api/v1"


def test_a_ride_off_the_course_is_refused_and_one_without_positions_warned(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    athlete_id = add_athlete(client, coach)
    course_id = add_winding_course(client, coach, tmp_path)
    done = solve_done(client, coach, athlete_id, course_id, {"preset": "paper"})

    def compare(name: str, data: bytes) -> dict:
        ride = client.post(
            f"{API}/athletes/{athlete_id}/tests",
            files={"file": (name, data, "application/octet-stream")},
            data={"kind": "ride"},
            headers=headers,
        )
        assert ride.status_code == 202, ride.text
        return client.get(
            f"{API}/solves/{done['id']}/compare?ride_test_id={ride.json()['id']}",
            headers=headers,
        )

    on_course = recorded_ride(COURSE)
    moved = recorded_ride(COURSE, north_m=50_000.0)
    for series, name in ((on_course, "on.gpx"), (moved, "moved.gpx")):
        write_gpx(
            tmp_path / name,
            series.time_s,
            series.power_w,
            latitude_deg=series.latitude_deg,
            longitude_deg=series.longitude_deg,
        )
    followed = compare("on.gpx", (tmp_path / "on.gpx").read_bytes())
    assert followed.status_code == 200, followed.text
    assert followed.json()["warnings"] == []

    refused = compare("moved.gpx", (tmp_path / "moved.gpx").read_bytes())
    assert refused.status_code == 422
    assert refused.headers["content-type"] == "application/problem+json"
    detail = refused.json()["detail"]
    assert "does not follow the course" in detail
    # 50 km north of a road winding ±30° about east (tests/support/course_rides.py)
    assert 49.4 <= off_course_km(detail) <= 50.0

    no_positions = write_csv(
        tmp_path / "ride.csv",
        on_course.time_s,
        on_course.power_w,
        distance_m=ride_distance_m(on_course),
    )
    warned = compare("ride.csv", no_positions.read_bytes())
    assert warned.status_code == 200, warned.text
    assert warned.json()["warnings"] == [
        "self-paced: the ride has no positions: only the ride's length was matched to the "
        "course's, not its road; make sure it is a ride of this course"
    ]
