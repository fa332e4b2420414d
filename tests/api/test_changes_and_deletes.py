"""Changing and removing what a coach made: a failed lab test run again, a lab test deleted, a
course renamed, and a course deleted only once no solve uses it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacinglab.jobs.runtime import Runtime

from support.api import SUBJECT_14, course_csv, make_person, upload_test, wait_until
from support.writers import write_csv

API = "/api/v1"
SHORT_TEST_S = 95
"""A 3MT recording of 95 s: too short for a 3-minute all-out test, so its analysis fails."""


def new_athlete(client, headers: dict[str, str]) -> int:
    answer = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    )
    assert answer.status_code == 201, answer.text
    return answer.json()["id"]


def test_a_failed_test_is_run_again_and_a_test_is_deleted(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id = new_athlete(client, coach.headers)
    time_s = np.arange(SHORT_TEST_S, dtype=float)
    data = write_csv(tmp_path / "short.csv", time_s, np.full(time_s.size, 400.0)).read_bytes()
    upload = upload_test(client, athlete_id, "short.csv", data, coach.headers)
    assert upload.status_code == 202, upload.text
    url = upload.headers["location"]
    failed = wait_until(client, url, coach.headers)
    assert failed["status"] == "failed"
    assert "95 s of power" in failed["error"]

    retried = client.post(f"{url}/retry", headers=coach.headers)
    assert retried.status_code == 202, retried.text
    assert retried.json()["status"] in ("queued", "running", "failed")
    again = wait_until(client, url, coach.headers)
    # the same file gives the same reason: the analysis ran again, from the start
    assert (again["status"], again["error"]) == ("failed", failed["error"])
    assert again["started_at"] >= failed["finished_at"]

    deleted = client.delete(url, headers=coach.headers)
    assert deleted.status_code == 204, deleted.text
    assert client.get(url, headers=coach.headers).status_code == 404
    assert client.post(f"{url}/retry", headers=coach.headers).status_code == 404
    listed = client.get(f"{API}/tests?athlete_id={athlete_id}", headers=coach.headers).json()
    assert listed["total"] == 0


def test_a_course_is_renamed_and_deleted_once_no_solve_uses_it(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    athlete_id = new_athlete(client, headers)
    course = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=headers
    ).json()
    url = f"{API}/courses/{course['id']}"

    renamed = client.patch(url, json={"name": "  Stage 4 TT  "}, headers=headers)
    assert renamed.status_code == 200, renamed.text
    assert renamed.json()["name"] == "Stage 4 TT"
    assert renamed.json()["length_m"] == course["length_m"]
    assert client.get(url, headers=headers).json()["name"] == "Stage 4 TT"
    for bad in ({"name": ""}, {"name": "x" * 201}, {"title": "Stage 4"}):
        refused = client.patch(url, json=bad, headers=headers)
        assert refused.status_code == 422, (bad, refused.text)
    assert client.get(url, headers=headers).json()["name"] == "Stage 4 TT"

    solve = client.post(
        f"{API}/solves", json={"athlete_id": athlete_id, "course_id": course["id"]}, headers=headers
    )
    assert solve.status_code == 202, solve.text
    solve_url = solve.headers["location"]
    wait_until(client, solve_url, headers)
    refused = client.delete(url, headers=headers)
    assert refused.status_code == 409, refused.text
    assert refused.json()["detail"] == (
        "Stage 4 TT is used by 1 solve, whose plans were made on it, so it cannot be deleted "
        "yet; delete that solve first (each solve's page has a Delete button), then delete "
        "the course"
    )
    assert client.get(url, headers=headers).status_code == 200

    # a done solve has nothing to cancel: `cancel_only` refuses, a plain DELETE or
    # `remove=true` deletes it with its solution
    assert client.delete(f"{solve_url}?cancel_only=true", headers=headers).status_code == 409
    assert client.delete(f"{solve_url}?remove=true", headers=headers).status_code == 204
    assert client.get(solve_url, headers=headers).status_code == 404
    assert client.delete(f"{solve_url}?remove=true", headers=headers).status_code == 404
    assert client.delete(url, headers=headers).status_code == 204
    assert client.get(url, headers=headers).status_code == 404
    assert client.get(f"{API}/courses", headers=headers).json()["total"] == 0


def test_a_deleted_solves_page_never_shows_another_solve(recorded_client) -> None:
    """Solve 3 deleted, the next solve is 4, and a bookmarked /solves/3 stays gone (404)
    instead of showing the new solve, whoever's it is; the same for an athlete."""
    client, _queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    headers = coach.headers
    athlete_id = new_athlete(client, headers)
    course_id = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=headers
    ).json()["id"]

    def ask(preset: str) -> int:
        options = {"preset": preset}
        body = {"athlete_id": athlete_id, "course_id": course_id, "options": options}
        answer = client.post(f"{API}/solves", json=body, headers=headers)
        assert answer.status_code == 202, answer.text
        return answer.json()["id"]

    assert [ask("paper"), ask("default"), ask("fine")] == [1, 2, 3]
    assert client.delete(f"{API}/solves/3?remove=true", headers=headers).status_code == 204
    assert ask("fine") == 4
    assert client.get(f"{API}/solves/3", headers=headers).status_code == 404

    other = new_athlete(client, headers)
    assert client.delete(f"{API}/athletes/{other}", headers=headers).status_code == 204
    assert new_athlete(client, headers) == other + 1
    assert client.get(f"{API}/athletes/{other}", headers=headers).status_code == 404
