"""Course smoothing: an upload's `smoothing_m`, a new version of a course from its stored
file, and past solves keeping the profile they were solved on."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.jobs.runtime import Runtime
from pacinglab.solver.request import course_fingerprint

from support.api import SUBJECT_14, make_person, wait_until

API = "/api/v1"
FILE_DISTANCE_M = [0.0, 2400.0, 4800.0, 7200.0, 9600.0, 12000.0]
FILE_ELEVATION_M = [100.0, 160.0, 220.0, 280.0, 200.0, 120.0]
SIX_POINTS = (
    "distance_m,elevation_m\n"
    + "".join(f"{d:g},{e:g}\n" for d, e in zip(FILE_DISTANCE_M, FILE_ELEVATION_M, strict=True))
).encode()
# A Gaussian of σ rounds a corner of the profile where the grade drops by Δg: the summit
# comes down by σ Δg / √(2π), here 50 m × (2.5 % + 3.33 %) / 2.507 = 1.16 m of the 180 m.
SUMMIT_LOSS_M = 50.0 * (60.0 / 2400.0 + 80.0 / 2400.0) / math.sqrt(2.0 * math.pi)


def upload(client, headers, **data):
    return client.post(
        f"{API}/courses", files={"file": ("six.csv", SIX_POINTS)}, data=data, headers=headers
    )


def test_smoothing_0_keeps_the_files_points_exactly(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    answer = upload(client, coach.headers, smoothing_m="0")
    assert answer.status_code == 201, answer.text
    assert answer.json()["smoothing_m"] == 0.0
    detail = client.get(answer.headers["location"], headers=coach.headers).json()
    distance_m, elevation_m = np.array(detail["distance_m"]), np.array(detail["elevation_m"])
    # every point of the file is a point of the course, at its elevation to the bit
    at = np.searchsorted(distance_m, FILE_DISTANCE_M)
    assert distance_m[at].tolist() == FILE_DISTANCE_M
    assert elevation_m[at].tolist() == FILE_ELEVATION_M
    # in between, the straight line of the file: 60 m up over 2400 m is 2.5 % everywhere
    assert np.diff(elevation_m[: at[1] + 1]) / np.diff(distance_m[: at[1] + 1]) == pytest.approx(
        0.025, abs=1e-12
    )
    assert detail["climbing_m"] == pytest.approx(180.0, abs=1e-9)
    assert detail["raw_distance_m"] == FILE_DISTANCE_M
    assert detail["raw_elevation_m"] == FILE_ELEVATION_M
    assert max(np.diff(distance_m)) <= 25.0


def test_a_new_version_leaves_the_course_and_its_solves_as_they_were(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    first = upload(client, headers).json()  # the default smoothing, 50 m
    assert first["smoothing_m"] == 50.0 and first["version_of_id"] is None
    assert first["climbing_m"] == pytest.approx(180.0 - SUMMIT_LOSS_M, abs=0.05)
    before = client.get(f"{API}/courses/{first['id']}", headers=headers).json()
    solve = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete["id"], "course_id": first["id"]},
        headers=headers,
    )
    solved = wait_until(client, solve.headers["location"], headers)
    assert solved["status"] == "done", solved

    answer = client.post(
        f"{API}/courses/{first['id']}/versions", json={"smoothing_m": 0}, headers=headers
    )
    assert answer.status_code == 201, answer.text
    version = answer.json()
    assert answer.headers["location"].endswith(f"/courses/{version['id']}")
    assert version["id"] != first["id"]
    assert (version["version_of_id"], version["smoothing_m"]) == (first["id"], 0.0)
    assert version["blob_sha256"] == first["blob_sha256"]  # from the stored original file
    assert version["name"] == first["name"]
    assert version["climbing_m"] == pytest.approx(180.0, abs=1e-9)

    after = client.get(f"{API}/courses/{first['id']}", headers=headers).json()
    assert after == before
    again = client.get(solve.headers["location"], headers=headers).json()
    assert again["course_id"] == first["id"]
    recorded = again["result"]["provenance"]["course"]["sha256"]
    with runtime.session_factory() as db_session:
        old = courses_service.road_course(db_session.get(Course, first["id"]))
        new = courses_service.road_course(db_session.get(Course, version["id"]))
    # the solve's recorded profile is still its course's, and not the new version's
    assert recorded == course_fingerprint(old) != course_fingerprint(new)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), 1e9, 501.0])
def test_a_smoothing_outside_0_to_500_m_is_refused(client, runtime: Runtime, bad) -> None:
    coach = make_person(runtime, "coach@example.org")
    refused = upload(client, coach.headers, smoothing_m=str(bad))
    assert refused.status_code == 422, refused.text
    problem = refused.json()
    assert "is outside 0–500 m" in problem["detail"]
    assert problem["errors"][0]["loc"] == ["body", "smoothing_m"]
    assert client.get(f"{API}/courses", headers=coach.headers).json()["total"] == 0

    course = upload(client, coach.headers).json()
    refused = client.post(
        f"{API}/courses/{course['id']}/versions",
        content=json.dumps({"smoothing_m": bad}),  # NaN as JavaScript's JSON.parse would not
        headers={**coach.headers, "Content-Type": "application/json"},
    )
    assert refused.status_code == 422, refused.text
    assert "is outside 0–500 m" in refused.json()["detail"]
    assert refused.json()["errors"][0]["loc"] == ["body", "smoothing_m"]
    assert client.get(f"{API}/courses", headers=coach.headers).json()["total"] == 1


def test_only_the_owner_makes_a_new_version(client, runtime: Runtime) -> None:
    owner = make_person(runtime, "coach@example.org")
    other = make_person(runtime, "other@example.org")
    course = upload(client, owner.headers).json()
    url = f"{API}/courses/{course['id']}/versions"
    assert client.post(url, json={"smoothing_m": 0}, headers=other.headers).status_code == 404
    missing = client.post(
        f"{API}/courses/999/versions", json={"smoothing_m": 0}, headers=owner.headers
    )
    assert missing.status_code == 404


def test_deleting_a_course_leaves_its_versions_made_from_nothing(client, runtime: Runtime) -> None:
    owner = make_person(runtime, "coach@example.org")
    course = upload(client, owner.headers).json()
    version = client.post(
        f"{API}/courses/{course['id']}/versions", json={"smoothing_m": 0}, headers=owner.headers
    ).json()
    assert version["version_of_id"] == course["id"]
    deleted = client.delete(f"{API}/courses/{course['id']}", headers=owner.headers)
    assert deleted.status_code == 204, deleted.text
    kept = client.get(f"{API}/courses/{version['id']}", headers=owner.headers).json()
    assert kept["version_of_id"] is None and kept["climbing_m"] == pytest.approx(180.0, abs=1e-9)
