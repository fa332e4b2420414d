"""Details a REST client relies on: every timestamp in RFC 3339 with its zone, the same when
read back as when made; a solve list that carries the finish times; messages that name the
API's own actions."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from pacinglab.jobs.runtime import Runtime

from support.api import SUBJECT_14, course_csv, make_person, three_minute_test_fit, wait_until

API = "/api/v1"
RFC_3339_UTC = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z$")


def timestamps(document: Any, path: str = "") -> dict[str, str]:
    """Every `*_at` value of a JSON document that is set, by where it is."""
    found: dict[str, str] = {}
    if isinstance(document, dict):
        for key, value in document.items():
            where = f"{path}.{key}"
            if key.endswith("_at") and value is not None:
                found[where] = value
            else:
                found.update(timestamps(value, where))
    elif isinstance(document, list):
        for index, value in enumerate(document):
            found.update(timestamps(value, f"{path}[{index}]"))
    return found


def test_every_timestamp_has_its_zone_and_reads_back_as_it_was_made(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    made: dict[str, dict[str, Any]] = {}
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    )
    made[athlete.headers["location"]] = athlete.json()
    course = client.post(f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=headers)
    made[course.headers["location"]] = course.json()
    athlete_id, course_id = athlete.json()["id"], course.json()["id"]
    test = client.post(
        f"{API}/athletes/{athlete_id}/tests",
        files={"file": ("3mt.fit", three_minute_test_fit(tmp_path))},
        data={"kind": "3mt"},
        headers=headers,
    )
    solve = client.post(
        f"{API}/solves", json={"athlete_id": athlete_id, "course_id": course_id}, headers=headers
    )
    done = {
        "test": wait_until(client, test.headers["location"], headers),
        "solve": wait_until(client, solve.headers["location"], headers),
    }
    assert client.post(f"{API}/tests/{test.json()['id']}/apply", headers=headers).status_code == 200

    answers = {
        url: client.get(url, headers=headers).json()
        for url in (
            f"{API}/users/me",
            f"{API}/tokens",
            f"{API}/athletes",
            f"{API}/athletes/{athlete_id}",
            f"{API}/athletes/{athlete_id}/history",
            f"{API}/courses",
            f"{API}/courses/{course_id}",
            f"{API}/tests",
            test.headers["location"],
            f"{API}/solves",
            solve.headers["location"],
        )
    }
    seen = {
        f"{url}{where}": value
        for url, document in [*answers.items(), *done.items(), *made.items()]
        for where, value in timestamps(document).items()
    }
    # created, started and finished of a job, applied_at, last_used_at and the others
    names = {where.rsplit(".", 1)[-1] for where in seen}
    assert {"created_at", "updated_at", "started_at", "finished_at", "applied_at"} <= names
    assert {"last_used_at"} <= names
    for where, value in seen.items():
        assert RFC_3339_UTC.match(value), (where, value)
    # the answer that made a row and a later read of it agree to the microsecond
    for url, document in made.items():
        assert answers[url]["created_at"] == document["created_at"], url


def ask_for_a_solve(client, headers: dict[str, str]) -> Any:
    """The answer to a solve of a new athlete on a new course."""
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    course = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=headers
    ).json()
    return client.post(
        f"{API}/solves",
        json={"athlete_id": athlete["id"], "course_id": course["id"]},
        headers=headers,
    )


def test_the_solve_list_carries_the_finish_times(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    solve = ask_for_a_solve(client, headers)
    read = wait_until(client, solve.headers["location"], headers)
    assert read["status"] == "done", read["error"]
    listed = client.get(f"{API}/solves", headers=headers).json()["items"]
    assert [item["id"] for item in listed] == [read["id"]]
    # the list's figure is the solution's own, not a rounded copy
    assert listed[0]["total_time_s"] == read["result"]["total_time_s"] == read["total_time_s"]
    assert "result" not in listed[0]


def test_a_queued_solve_has_no_finish_time_yet(recorded_client) -> None:
    client, _queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    solve = ask_for_a_solve(client, headers)
    assert solve.json()["status"] == "queued"
    assert solve.json()["total_time_s"] is None
    listed = client.get(f"{API}/solves", headers=headers).json()["items"]
    assert listed[0]["total_time_s"] is None


def test_messages_name_api_actions_not_commands(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    profile = {key: value for key, value in SUBJECT_14.items() if key != "cp_w"}
    refused = client.post(
        f"{API}/athletes", json={"name": "New", "profile": profile}, headers=headers
    )
    assert refused.status_code == 422, refused.text
    detail = refused.json()["detail"]
    assert detail.startswith("athlete profile: cp_w is missing; ")
    assert "POST /athletes/{id}/tests" in detail and "POST /tests/{id}/apply" in detail
    assert "pacinglab " not in detail and "`" not in detail
    athlete = client.post(
        f"{API}/athletes", json={"name": "New", "profile": SUBJECT_14}, headers=headers
    ).json()
    cleared = client.patch(f"{API}/athletes/{athlete['id']}", json={"awc_j": None}, headers=headers)
    assert cleared.status_code == 422, cleared.text
    assert "awc_j is missing" in cleared.json()["detail"]
    assert "pacinglab " not in cleared.json()["detail"]


def test_a_profile_refusal_names_its_field_in_errors_loc(client, runtime: Runtime) -> None:
    headers = make_person(runtime, "coach@example.org").headers
    cases = [
        ({"profile": {**SUBJECT_14, "cp_w": 5000}}, ["body", "profile", "cp_w"], "50–700 W"),
        ({"profile": {**SUBJECT_14, "cda": 0.3}}, ["body", "profile", "cda"], "cda_m2"),
        ({"profile": {k: v for k, v in SUBJECT_14.items() if k != "awc_j"}}, None, "missing"),
        ({"profile": {**SUBJECT_14, "recovery_b_w": 300.0}}, None, "not below cp_w"),
        (
            {"profile": {**SUBJECT_14, "p_get_w": 300.0}},
            ["body", "profile", "p_get_w"],
            "below cp_w",
        ),
        ({"profile": SUBJECT_14, "name": "  "}, ["body", "name"], "1 to 200 characters"),
    ]
    for body, loc, words in cases:
        refused = client.post(f"{API}/athletes", json={"name": "New", **body}, headers=headers)
        assert refused.status_code == 422, refused.text
        problem = refused.json()
        assert words in problem["detail"]
        expected = loc or ["body", "profile", "awc_j" if "missing" in words else "recovery_b_w"]
        assert [error["loc"] for error in problem["errors"]] == [expected]
    athlete = client.post(
        f"{API}/athletes", json={"name": "New", "profile": SUBJECT_14}, headers=headers
    ).json()
    changed = client.patch(
        f"{API}/athletes/{athlete['id']}", json={"mass_kg": 700}, headers=headers
    )
    assert changed.status_code == 422, changed.text
    assert changed.json()["errors"][0]["loc"] == ["body", "mass_kg"]
    assert "30–150 kg" in changed.json()["detail"]
