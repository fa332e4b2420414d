"""Numbers are numbers, and a smoothing is one the 1 m grid can hold.

A JSON body's `false` was read as 0 and `"5"` as 5 by pydantic's lax mode
(`{"smoothing_m": false}` made a course version smoothed over 0 m), and a smoothing of
1e-300 m (or 5e-324, 2.2e-309: denormal floats) was accepted and stored a profile of NaN
elevations whose course then answered every read with a 500. Each is refused now, at the
field, saying why: a boolean or a text is not a number (`pacinglab.request_body`), and a
smoothing above 0 and below the smoothing grid's 1 m spacing cannot smooth anything
(`pacinglab.physics.elevation.check_smoothing`). Form fields and query values are text and
are read as numbers; `true` there is refused as not a number too.
"""

from __future__ import annotations

import pytest
from pydantic import ValidationError

import pacinglab.api.schemas
import pacinglab.athletes.schemas
import pacinglab.courses.schemas
import pacinglab.solves.schemas
import pacinglab.users.schemas  # noqa: F401  (every request body is declared)
from pacinglab.jobs.runtime import Runtime
from pacinglab.request_body import NOT_A_NUMBER, RequestBody, numbers_only

from support.api import API, add_athlete, course_csv, make_person, solve_done

TINY_SMOOTHINGS = [1e-300, 5e-324, 2.2e-309, 0.5, 0.999]
"""Above 0 and below the 1 m grid: the denormals the probe sent, and two ordinary ones."""


def _request_bodies() -> list[type[RequestBody]]:
    found, todo = [], [RequestBody]
    while todo:
        model = todo.pop()
        todo.extend(model.__subclasses__())
        found.append(model)
    return sorted(set(found) - {RequestBody}, key=lambda model: model.__name__)


NUMERIC_FIELDS = [
    (model, name)
    for model in _request_bodies()
    for name, field in model.model_fields.items()
    if numbers_only(field.annotation)
]


def test_the_request_bodies_have_numeric_fields_to_check() -> None:
    """The sweep below reaches every kind of body that takes numbers: solve options, the
    profile changes, a course version, the ids of a solve, a token's lifetime."""
    models = {model.__name__ for model, _ in NUMERIC_FIELDS}
    assert {
        "SolveOptions",
        "AthleteProfileChanges",
        "CourseVersionCreate",
        "SolveCreate",
        "TokenCreate",
    } <= models
    assert len(NUMERIC_FIELDS) >= 40


@pytest.mark.parametrize("given", [True, False, "5", ["5"]], ids=repr)
@pytest.mark.parametrize(
    ("model", "name"), NUMERIC_FIELDS, ids=[f"{m.__name__}.{n}" for m, n in NUMERIC_FIELDS]
)
def test_every_numeric_field_refuses_a_boolean_or_a_text(model, name, given) -> None:
    """At the field itself, with the error type that says so (a list only where the field
    takes a list, as none of these do: then pydantic's own type error)."""
    with pytest.raises(ValidationError) as refused:
        model.model_validate({name: given})
    issues = [issue for issue in refused.value.errors() if tuple(issue["loc"])[:1] == (name,)]
    assert issues, refused.value.errors()
    if not isinstance(given, list):
        assert issues[0]["type"] == NOT_A_NUMBER
        assert "a number is needed" in issues[0]["msg"]


def _upload(client, headers, **form):
    return client.post(
        f"{API}/courses",
        files={"file": ("hill.csv", course_csv(), "text/csv")},
        data=form,
        headers=headers,
    )


@pytest.mark.parametrize("tiny", TINY_SMOOTHINGS)
def test_a_smoothing_finer_than_the_grid_is_refused_and_nothing_is_stored(
    client, runtime: Runtime, tiny: float
) -> None:
    coach = make_person(runtime, "coach@example.org")
    refused = _upload(client, coach.headers, smoothing_m=repr(tiny))
    assert refused.status_code == 422, refused.text
    assert "finer than the smoothing grid's 1 m spacing" in refused.json()["detail"]
    assert refused.json()["errors"][0]["loc"] == ["body", "smoothing_m"]
    course = _upload(client, coach.headers).json()
    version = client.post(
        f"{API}/courses/{course['id']}/versions", json={"smoothing_m": tiny}, headers=coach.headers
    )
    assert version.status_code == 422, version.text
    assert "finer than the smoothing grid's 1 m spacing" in version.json()["detail"]
    assert version.json()["errors"][0]["loc"] == ["body", "smoothing_m"]
    listed = client.get(f"{API}/courses", headers=coach.headers).json()
    assert listed["total"] == 1
    detail = client.get(f"{API}/courses/{course['id']}", headers=coach.headers)
    assert detail.status_code == 200 and detail.json()["max_grade"] > 0


def test_the_grids_own_spacing_and_zero_are_smoothings(client, runtime: Runtime) -> None:
    """1 m (a Gaussian of one grid step) and 0 (the file as given) are kept: the boundary."""
    coach = make_person(runtime, "coach@example.org")
    for smoothing in ("1", "0"):
        made = _upload(client, coach.headers, smoothing_m=smoothing)
        assert made.status_code == 201, made.text
        assert made.json()["smoothing_m"] == float(smoothing)


@pytest.mark.parametrize("given", [False, True, "50", "0"], ids=repr)
def test_a_course_version_takes_a_json_number_only(client, runtime: Runtime, given) -> None:
    coach = make_person(runtime, "coach@example.org")
    course = _upload(client, coach.headers).json()
    refused = client.post(
        f"{API}/courses/{course['id']}/versions", json={"smoothing_m": given}, headers=coach.headers
    )
    assert refused.status_code == 422, refused.text
    assert refused.json()["errors"][0]["loc"] == ["body", "smoothing_m"]
    assert "a number is needed" in refused.json()["errors"][0]["msg"]
    assert client.get(f"{API}/courses", headers=coach.headers).json()["total"] == 1


@pytest.mark.parametrize(
    ("path", "body", "loc"),
    [
        ("/athletes", {"name": "A", "profile": {"cp_w": True, "awc_j": 20000}}, "cp_w"),
        ("/solves", {"athlete_id": "1", "course_id": 1}, "athlete_id"),
        ("/solves", {"athlete_id": 1, "course_id": 1, "options": {"v_nodes": True}}, "v_nodes"),
        (
            "/solves",
            {"athlete_id": 1, "course_id": 1, "options": {"reserve_j": False}},
            "reserve_j",
        ),
        ("/tokens", {"name": "script", "expires_in_days": True}, "expires_in_days"),
    ],
)
def test_json_bodies_refuse_booleans_and_text_for_numbers(
    client, runtime: Runtime, path, body, loc
) -> None:
    coach = make_person(runtime, "coach@example.org")
    refused = client.post(f"{API}{path}", json=body, headers=coach.headers)
    assert refused.status_code == 422, refused.text
    assert refused.json()["errors"][0]["loc"][-1] == loc, refused.json()


def test_a_profile_change_refuses_a_boolean(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id = add_athlete(client, coach)
    before = client.get(f"{API}/athletes/{athlete_id}", headers=coach.headers).json()
    refused = client.patch(
        f"{API}/athletes/{athlete_id}", json={"mass_kg": True}, headers=coach.headers
    )
    assert refused.status_code == 422, refused.text
    assert refused.json()["errors"][0]["loc"] == ["body", "mass_kg"]
    after = client.get(f"{API}/athletes/{athlete_id}", headers=coach.headers).json()
    assert after["profile"] == before["profile"]


def test_form_and_query_numbers_refuse_true_and_false(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    for word in ("true", "false"):
        refused = _upload(client, coach.headers, smoothing_m=word)
        assert refused.status_code == 422, refused.text
        assert refused.json()["errors"][0]["loc"] == ["body", "smoothing_m"]
    assert client.get(f"{API}/courses", headers=coach.headers).json()["total"] == 0
    course = _upload(client, coach.headers).json()
    athlete_id = add_athlete(client, coach)
    solve = solve_done(client, coach, athlete_id, course["id"], {"preset": "paper"})
    for word in ("true", "false"):
        plan = client.get(
            f"{API}/solves/{solve['id']}/plan",
            params={"format": "zwo", "segments": word},
            headers=coach.headers,
        )
        assert plan.status_code == 422, plan.text
        assert plan.json()["errors"][0]["loc"] == ["query", "segments"]
        listed = client.get(f"{API}/courses", params={"limit": word}, headers=coach.headers)
        assert listed.status_code == 422, listed.text
        assert listed.json()["errors"][0]["loc"] == ["query", "limit"]
