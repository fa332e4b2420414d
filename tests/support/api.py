"""People, files, waiting and problem documents shared by the HTTP tests, and their test client."""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pacinglab.jobs.runtime import Runtime
from pacinglab.users import service as users_service

from support.course_rides import write_course
from support.service import PASSWORD, SUBJECT_14, make_user
from support.synthetic import synthetic_three_minute_test
from support.writers import write_csv, write_fit

API = "/api/v1"
JOB_TIMEOUT_S = 60.0
POLL_S = 0.05
COURSE_M = 2_000.0
COURSE_STEP_M = 20.0

# Table II, subject 14: the truth the synthetic 3MT is generated from.
CP_W, AWC_J, ALPHA_PER_S = 242.0, 7841.0, 0.0441

__all__ = ["PASSWORD", "SUBJECT_14", "TestClient"]  # re-exported for the HTTP tests

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

MAX_UPLOAD_BYTES = 200_000
"""The upload limit of the tests' service: well above their files (a 3MT FIT is about 2 kB)."""

PROBLEM = "application/problem+json"


def assert_problem(answer, status: int, words: str | None = None) -> dict:
    """The answer is a problem document of `status` whose detail contains `words`."""
    assert answer.status_code == status, answer.text
    assert answer.headers["content-type"] == PROBLEM
    document = answer.json()
    assert document["status"] == status
    assert {"type", "title", "status", "detail"} <= set(document)
    if words is not None:
        assert words in document["detail"]
    return document


@dataclass(frozen=True)
class Person:
    """A user of the tests, with an API token of theirs."""

    user_id: int
    email: str
    role: str
    token: str
    token_id: int

    @property
    def headers(self) -> dict[str, str]:
        """The headers that authenticate a request as this person."""
        return {"Authorization": f"Bearer {self.token}"}


def make_person(runtime: Runtime, email: str, role: str = "coach") -> Person:
    """A committed user with the test password and an API token."""
    with runtime.session_factory() as db_session:
        user = make_user(db_session, email, role=role)
        row, token = users_service.create_token(db_session=db_session, user=user, name="tests")
        db_session.commit()
        return Person(user.id, user.email, role, token, row.id)


def invite_person(
    client: Any, runtime: Runtime, coach: Person, athlete_id: int, email: str
) -> Person:
    """The athlete's own account, made as the API makes it: the coach's invitation, accepted
    with the test password; with an API token of theirs. The client's cookies are cleared."""
    made = client.post(
        f"{API}/athletes/{athlete_id}/invitations", json={"email": email}, headers=coach.headers
    )
    assert made.status_code == 201, made.text
    token = made.json()["url"].rsplit("/", 1)[1]
    accepted = client.post(f"{API}/invitations/accept", json={"token": token, "password": PASSWORD})
    assert accepted.status_code == 200, accepted.text
    client.cookies.clear()
    with runtime.session_factory() as db_session:
        user = users_service.get(db_session=db_session, user_id=accepted.json()["user"]["id"])
        row, api_token = users_service.create_token(db_session=db_session, user=user, name="tests")
        db_session.commit()
        return Person(user.id, user.email, user.role, api_token, row.id)


def three_minute_test_fit(tmp_path: Path, *, seed: int = 14) -> bytes:
    """A FIT file of a synthetic 3-minute all-out test of subject 14 (support/synthetic.py)."""
    time_s, power_w = synthetic_three_minute_test(CP_W, AWC_J, ALPHA_PER_S, seed=seed)
    return write_fit(tmp_path / f"3mt-{seed}.fit", time_s, power_w).read_bytes()


def course_csv(length_m: float = COURSE_M) -> bytes:
    """A course of `length_m` with one 10 m hill, as `distance_m,elevation_m` CSV (20 m steps)."""
    distance_m = np.arange(0.0, length_m + 1.0, COURSE_STEP_M)
    elevation_m = 100.0 + 10.0 * np.sin(np.pi * distance_m / length_m)
    rows = [f"{d:.1f},{e:.3f}" for d, e in zip(distance_m, elevation_m, strict=True)]
    return ("distance_m,elevation_m\n" + "\n".join(rows) + "\n").encode()


def ride_csv(tmp_path: Path, length_m: float = COURSE_M, *, power_w: float = 250.0) -> bytes:
    """A recorded ride at 10 m/s and constant power over `length_m`, with a distance channel."""
    time_s = np.arange(0.0, length_m / 10.0 + 1.0)
    distance_m = np.minimum(10.0 * time_s, length_m)
    name = f"ride-{length_m:.0f}.csv"
    power = np.full(time_s.size, power_w)
    return write_csv(tmp_path / name, time_s, power, distance_m=distance_m).read_bytes()


def upload_test(
    client: Any, athlete_id: int, name: str, data: bytes, headers: dict[str, str], kind: str = "3mt"
) -> Any:
    """POST the file `name` with `data` as the athlete's lab test of `kind`; the answer."""
    return client.post(
        f"{API}/athletes/{athlete_id}/tests",
        files={"file": (name, data)},
        data={"kind": kind},
        headers=headers,
    )


def wait_until(
    client: Any, url: str, headers: dict[str, str], *, done: tuple[str, ...] = ("done", "failed")
) -> dict[str, Any]:
    """Poll `url` until its `status` is one of `done`; the last document."""
    deadline = time.monotonic() + JOB_TIMEOUT_S
    while True:
        answer = client.get(url, headers=headers)
        assert answer.status_code == 200, answer.text
        document = answer.json()
        if document["status"] in done:
            return document
        assert time.monotonic() < deadline, f"{url} is still {document['status']}"
        time.sleep(POLL_S)


def add_athlete(client, person, **profile) -> int:
    answer = client.post(
        f"{API}/athletes",
        json={"name": "Sub 14", "profile": {**SUBJECT_14, **profile}},
        headers=person.headers,
    )
    assert answer.status_code == 201, answer.text
    return answer.json()["id"]


def add_course(client, person) -> int:
    answer = client.post(
        f"{API}/courses",
        files={"file": ("hill.csv", course_csv(), "text/csv")},
        data={"name": "Hill 2 km"},
        headers=person.headers,
    )
    assert answer.status_code == 201, answer.text
    return answer.json()["id"]


def add_winding_course(client, person, tmp_path: Path) -> int:
    """The winding 5 km course of course_rides, uploaded as GeoJSON."""
    answer = client.post(
        f"{API}/courses",
        files={
            "file": (
                "winding.geojson",
                write_course(tmp_path / "winding.geojson").read_bytes(),
                "application/geo+json",
            )
        },
        headers=person.headers,
    )
    assert answer.status_code == 201, answer.text
    return answer.json()["id"]


def solve_done(client, person, athlete_id: int, course_id: int, options: dict) -> dict:
    """The solve of the athlete on the course with these options, waited for until done."""
    solve = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "options": options},
        headers=person.headers,
    )
    done = wait_until(client, solve.headers["location"], person.headers)
    assert done["status"] == "done", done["error"]
    return done


def count_solve_runs(monkeypatch) -> list[int]:
    """The ids of the solves whose job runs from now on, in order (the real job, counted)."""
    from pacinglab.jobs import runner

    runs: list[int] = []
    solve = runner.JOB_FUNCTIONS["solve"]

    def counted(context, solve_id):
        runs.append(solve_id)
        return solve(context, solve_id)

    monkeypatch.setitem(runner.JOB_FUNCTIONS, "solve", counted)
    return runs
