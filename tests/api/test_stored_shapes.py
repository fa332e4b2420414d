"""Every stored row reads back: the read models are total over what the database can hold.

Rows of each kind are made through the API (an athlete, a fitted 3MT test, a ride, a course
and a version of it, a done solve and a done what-if run), then rewritten in place into the
shapes a database can hold besides the ones today's code writes:

- `nulls`: every nullable column NULL;
- `null numbers`: every number inside a JSON column null (as `json_safe` stores NaN and
  infinities, and as an old row of a course cleaned with a denormal smoothing held them);
- `old rows`: JSON objects without the keys later versions added.

Each shape is read through every documented GET route at those ids (and every plan format):
none may answer a 5xx.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import pytest
from sqlalchemy import JSON, select, update

from pacinglab.db.registry import load_models

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

from support.api import (
    API,
    add_athlete,
    add_course,
    make_person,
    ride_csv,
    solve_done,
    three_minute_test_fit,
    upload_test,
    wait_until,
)

PLAN_FORMATS = ("csv", "json", "zwo", "erg", "mrc", "fit", "tcx", "gpx", "html")


def _null_numbers(value: Any) -> Any:
    """`value` with every number in it (not booleans) replaced by None."""
    if isinstance(value, dict):
        return {key: _null_numbers(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_null_numbers(item) for item in value]
    if isinstance(value, int | float) and not isinstance(value, bool):
        return None
    return value


def _nulls(row: Any, table: Any) -> dict[str, Any]:
    return {
        column.name: None
        for column in table.columns
        if column.nullable and not column.primary_key and column.name not in ("name",)
    }


def _json_numbers(row: Any, table: Any) -> dict[str, Any]:
    return {
        column.name: _null_numbers(getattr(row, column.name))
        for column in table.columns
        if isinstance(column.type, JSON) and getattr(row, column.name) is not None
    }


def _old_objects(row: Any, table: Any) -> dict[str, Any]:
    return {
        column.name: {}
        for column in table.columns
        if isinstance(column.type, JSON) and isinstance(getattr(row, column.name), dict)
    }


SHAPES: dict[str, Callable[[Any, Any], dict[str, Any]]] = {
    "nulls": _nulls,
    "null numbers": _json_numbers,
    "old rows": _old_objects,
}
TABLES = (
    "athletes",
    "athlete_parameter_history",
    "lab_tests",
    "courses",
    "solves",
    "whatif_runs",
)
"""The tables of what a coach stores; users, tokens, sessions and blobs hold no numbers a
page shows."""


@pytest.fixture
def stored(client, runtime, tmp_path) -> dict[str, Any]:
    """One row of each kind, through the API; the coach and the ids."""
    coach = make_person(runtime, "coach@example.org")
    athlete_id = add_athlete(client, coach)
    test = upload_test(
        client, athlete_id, "3mt.fit", three_minute_test_fit(tmp_path), coach.headers
    )
    assert wait_until(client, test.headers["location"], coach.headers)["status"] == "done"
    ride = upload_test(client, athlete_id, "ride.csv", ride_csv(tmp_path), coach.headers, "ride")
    assert ride.status_code == 202, ride.text
    wait_until(client, ride.headers["location"], coach.headers)
    course_id = add_course(client, coach)
    version = client.post(
        f"{API}/courses/{course_id}/versions", json={"smoothing_m": 0}, headers=coach.headers
    )
    assert version.status_code == 201, version.text
    answer = client.post(
        f"{API}/solves",
        json={
            "athlete_id": athlete_id,
            "course_id": course_id,
            "options": {"insights": True, "reserve_j": 1000.0, "wind_speed_mps": 3.0},
        },
        headers=coach.headers,
    )
    assert answer.status_code == 202, answer.text
    solve = wait_until(client, answer.headers["location"], coach.headers)
    # a coach's edit of its plan, stored with it: one segment at 200 W
    end_m = solve["result"]["distance_m"][-1]
    edit = [{"start_m": 0.0, "end_m": end_m, "power_w": 200.0, "freewheel_m": [[10.0, 20.0]]}]
    saved = client.put(
        f"{API}/solves/{solve['id']}/plan",
        json={"segments": edit},
        headers=coach.headers | {"If-Match": solve["plan"]["plan_etag"]},
    )
    assert saved.status_code == 200, saved.text
    whatif = client.post(
        f"{API}/solves/whatif",
        json={
            "athlete_id": athlete_id,
            "course_id": course_id,
            "options": {"preset": "paper"},
            "vary": ["cda_m2=-2%"],
        },
        headers=coach.headers,
    )
    assert whatif.status_code == 202, whatif.text
    assert wait_until(client, whatif.headers["location"], coach.headers)["status"] == "done"
    ids = {
        "athlete_id": athlete_id,
        "course_id": course_id,
        "test_id": test.json()["id"],
        "solve_id": solve["id"],
        "whatif_id": whatif.json()["id"],
        "token_id": coach.token_id,
        "name": "3mt",
    }
    return {
        "coach": coach,
        "ids": ids,
        "ride_id": ride.json()["id"],
        "version_id": version.json()["id"],
    }


def _reshape(runtime: Any, shape: Callable[[Any, Any], dict[str, Any]]) -> None:
    metadata = load_models()
    with runtime.engine.begin() as connection:
        for name in TABLES:
            table = metadata.tables[name]
            for row in connection.execute(select(table)).all():
                changes = shape(row, table)
                if changes:
                    key = [column == getattr(row, column.name) for column in table.primary_key]
                    connection.execute(update(table).where(*key).values(**changes))


def _gets(client: Any, stored: dict[str, Any]) -> list[str]:
    """Every documented GET at the stored ids (each test id, each course id, each plan
    format); the answers that are 5xx."""
    headers, ids = stored["coach"].headers, stored["ids"]
    client = TestClient(client.app, raise_server_exceptions=False)
    paths = []
    for template, item in client.app.openapi()["paths"].items():
        if "get" not in item:
            continue
        for test_id in (ids["test_id"], stored["ride_id"]):
            for course_id in (ids["course_id"], stored["version_id"]):
                paths.append(template.format(**{**ids, "test_id": test_id, "course_id": course_id}))
    solve = f"{API}/solves/{ids['solve_id']}"
    paths += [f"{solve}/plan?format={name}" for name in PLAN_FORMATS]
    paths += [f"{solve}/plan?format=segments-json&plan={plan}" for plan in ("edited", "default")]
    paths += ["/", f"{API}/athletes/{ids['athlete_id']}/history"]
    failed = []
    for path in sorted(set(paths)):
        answer = client.get(path, headers=headers)
        if answer.status_code >= 500:
            failed.append(f"GET {path}: {answer.status_code}")
    return failed


@pytest.mark.parametrize("shape", list(SHAPES))
def test_every_stored_shape_reads_through_every_route(client, runtime, stored, shape) -> None:
    assert not _gets(client, stored), "the rows as written must read"
    _reshape(runtime, SHAPES[shape])
    failed = _gets(client, stored)
    solve = TestClient(client.app, raise_server_exceptions=False).post(
        f"{API}/solves",
        json={"athlete_id": stored["ids"]["athlete_id"], "course_id": stored["ids"]["course_id"]},
        headers=stored["coach"].headers,
    )
    if solve.status_code == 202:
        wait_until(client, solve.headers["location"], stored["coach"].headers)
    elif solve.status_code >= 500:
        failed.append(f"POST {API}/solves: {solve.status_code}")
    assert not failed, "\n".join(failed)


def test_a_course_stored_with_a_denormal_smoothing_reads_and_refuses_a_solve(
    client, runtime
) -> None:
    """The row a smoothing of 1e-300 m stored before it was refused: NaN elevations (null in
    JSON) and no grades. It reads (200, the nulls as nulls); a solve of it is a 422 saying to
    make a new version, which (smoothing 50 m) solves."""
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    table = load_models().tables["courses"]
    with runtime.engine.begin() as connection:
        row = connection.execute(select(table).where(table.c.id == course_id)).one()
        profile = {**row.profile, "elevation_m": [None] * len(row.profile["elevation_m"])}
        summary = {**row.summary, "max_grade": None, "min_grade": None}
        connection.execute(
            update(table)
            .where(table.c.id == course_id)
            .values(profile=profile, summary=summary, smoothing_m=1e-300)
        )
    detail = client.get(f"{API}/courses/{course_id}", headers=coach.headers)
    assert detail.status_code == 200, detail.text
    assert detail.json()["max_grade"] is None and detail.json()["elevation_m"][0] is None
    refused = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id},
        headers=coach.headers,
    )
    assert refused.status_code == 422, refused.text
    points = len(profile["elevation_m"])
    assert (
        f"course {course_id} has no number at {points} of its {points} stored points"
        in (refused.json()["detail"])
    )
    version = client.post(
        f"{API}/courses/{course_id}/versions", json={"smoothing_m": 50}, headers=coach.headers
    )
    assert version.status_code == 201, version.text
    solved = solve_done(client, coach, athlete_id, version.json()["id"], {"preset": "paper"})
    assert solved["total_time_s"] > 0
