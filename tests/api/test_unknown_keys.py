"""A JSON body with a key the route does not know is refused (422), naming the key and the
nearest known one, instead of being done with the key dropped (a misspelt `"option"` used to
give the default solve); the OpenAPI document says so with `additionalProperties: false`."""

from __future__ import annotations

import pytest

from support.api import SUBJECT_14, add_athlete, add_course, assert_problem, make_person

API = "/api/v1"


def test_a_misspelt_options_key_is_refused_not_solved_with_the_defaults(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    answer = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "option": {"preset": "fine"}},
        headers=coach.headers,
    )
    document = assert_problem(answer, 422)
    assert document["type"] == "urn:pacinglab:problem:validation-error"
    message = (
        "unknown key 'option'; did you mean options? "
        "(known: athlete_id, course_id, options, race_date)"
    )
    assert document["errors"] == [
        {"loc": ["body", "option"], "msg": message, "type": "extra_forbidden"}
    ]
    assert document["detail"] == f"body.option: {message}"
    assert queue.jobs == []
    assert client.get(f"{API}/solves", headers=coach.headers).json()["total"] == 0


BAD_KEYS = [
    # (method, path with {athlete}/{course}, body, loc of the unknown key, the nearest known key)
    ("post", "/athletes", {"name": "X", "profile": SUBJECT_14, "nmae": "Y"}, ["nmae"], "name"),
    ("patch", "/athletes/{athlete}", {"cp_watts": 250}, ["cp_watts"], "cp_w"),
    ("patch", "/courses/{course}", {"name": "Hill", "nam": "x"}, ["nam"], "name"),
    ("post", "/courses/{course}/versions", {"smoothing": 20}, ["smoothing"], "smoothing_m"),
    (
        "post",
        "/solves",
        {"athlete_id": "{athlete}", "course_id": "{course}", "options": {"wind_mps": 3}},
        ["options", "wind_mps"],
        "wind_speed_mps",
    ),
    (
        "post",
        "/solves/batch",
        {"pairs": [{"athlete_id": "{athlete}", "course_id": "{course}", "course": 1}]},
        ["pairs", 0, "course"],
        "course_id",
    ),
    (
        "post",
        "/solves/whatif",
        {
            "athlete_id": "{athlete}",
            "course_id": "{course}",
            "vary": [{"parameter": "cda_m2", "change": "-2%", "chnage": "x"}],
        },
        ["vary", 0, "chnage"],
        "change",
    ),
    (
        "post",
        "/tokens",
        {"name": "laptop", "expires_in_day": 9},
        ["expires_in_day"],
        "expires_in_days",
    ),
    (
        "post",
        "/users/me/password",
        {"current_password": "a", "new_password": "b", "new_pasword": "b"},
        ["new_pasword"],
        "new_password",
    ),
    (
        "post",
        "/athletes/{athlete}/invitations",
        {"email": "r@example.org", "emial": "x"},
        ["emial"],
        "email",
    ),
    ("post", "/invitations/accept", {"token": "t", "password": "p", "tokn": 1}, ["tokn"], "token"),
    (
        "post",
        "/auth/login",
        {"email": "coach@example.org", "password": "p", "remember_me": True},
        ["remember_me"],
        None,
    ),
]


def _filled(value, ids: dict[str, int]):
    if isinstance(value, str) and value in ("{athlete}", "{course}"):
        return ids[value[1:-1]]
    if isinstance(value, dict):
        return {key: _filled(item, ids) for key, item in value.items()}
    if isinstance(value, list):
        return [_filled(item, ids) for item in value]
    return value


@pytest.mark.parametrize(
    ("method", "path", "body", "loc", "nearest"),
    BAD_KEYS,
    ids=[f"{m} {p}" for m, p, *_ in BAD_KEYS],
)
def test_every_request_body_refuses_an_unknown_key_by_name(
    recorded_client, method, path, body, loc, nearest
) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    ids = {"athlete": add_athlete(client, coach), "course": add_course(client, coach)}
    answer = client.request(
        method, API + path.format(**ids), json=_filled(body, ids), headers=coach.headers
    )
    document = assert_problem(answer, 422, f"unknown key '{loc[-1]}'")
    found = [error for error in document["errors"] if error["type"] == "extra_forbidden"]
    assert [error["loc"] for error in found] == [["body", *loc]]
    hint = f"; did you mean {nearest}?" if nearest else " (known: "
    assert f"unknown key '{loc[-1]}'{hint}" in found[0]["msg"]
    assert queue.jobs == []


def _schema(document: dict, schema: dict) -> dict:
    ref = schema.get("$ref")
    return document["components"]["schemas"][ref.rsplit("/", 1)[1]] if ref else schema


def _objects(document: dict, schema: dict, seen: set[str]):
    """Every object schema reachable from `schema`: itself, its properties, items, unions."""
    ref = schema.get("$ref")
    if ref:
        if ref in seen:
            return
        seen.add(ref)
    schema = _schema(document, schema)
    if schema.get("type") == "object" and "properties" in schema:
        yield schema
    for part in (
        *schema.get("properties", {}).values(),
        *schema.get("anyOf", ()),
        *schema.get("oneOf", ()),
        *([schema["items"]] if isinstance(schema.get("items"), dict) else []),
    ):
        yield from _objects(document, part, seen)


def test_the_openapi_document_says_request_bodies_take_no_other_keys(client) -> None:
    document = client.get("/openapi.json").json()
    bodies = {}
    for path, item in document["paths"].items():
        for method, operation in item.items():
            content = operation.get("requestBody", {}).get("content", {})
            if "application/json" in content:
                bodies[f"{method.upper()} {path}"] = content["application/json"]["schema"]
    # the JSON bodies: 15 routes (uploads are forms; profile changes included)
    assert len(bodies) == 15, sorted(bodies)
    for name, schema in bodies.items():
        objects = list(_objects(document, schema, set()))
        assert objects, name
        for found in objects:
            assert found.get("additionalProperties") is False, (name, found.get("title"))
    solve = _schema(document, bodies[f"POST {API}/solves"])
    options = _schema(document, solve["properties"]["options"])
    assert options["title"] == "SolveOptions"
    assert options["additionalProperties"] is False


def test_the_finish_band_keys_are_known_keys(recorded_client) -> None:
    # the standard errors beside an athlete's fitted values and the rider's uncertainties of a
    # solve's finish band are keys of the bodies, not unknown ones
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    added = client.post(
        f"{API}/athletes",
        json={"name": "With errors", "profile": {**SUBJECT_14, "cp_se_w": 4.0, "awc_se_j": 350.0}},
        headers=coach.headers,
    )
    assert added.status_code == 201, added.text
    athlete_id, course_id = added.json()["id"], add_course(client, coach)
    changes = {"alpha_se_per_s": 0.002, "recovery_a_se": 0.01, "recovery_b_se_w": 3.0}
    changed = client.patch(f"{API}/athletes/{athlete_id}", json=changes, headers=coach.headers)
    assert changed.status_code == 200, changed.text
    profile = changed.json()["profile"]
    assert {key: profile[key] for key in ("cp_se_w", "awc_se_j", *changes)} == {
        "cp_se_w": 4.0,
        "awc_se_j": 350.0,
        **changes,
    }
    band = {"cda_sd_pct": 5.0, "mass_sd_kg": 2.0, "crr_sd_pct": 20.0}
    asked = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "options": band},
        headers=coach.headers,
    )
    assert asked.status_code == 202, asked.text
    assert {key: asked.json()["options"][key] for key in band} == band
    assert queue.jobs == [("solve", asked.json()["id"])]
