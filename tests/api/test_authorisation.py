"""Who may do what: every route of the API for four callers.

The callers: the coach who owns the athlete, course, tests and solve ("owner"); another coach
("other"); the athlete's own account, linked to the athlete ("athlete"); and no credentials
("nobody"). Someone else's resource does not exist for a caller (404), no credentials is 401,
an action the caller's role does not allow on a resource they can see is 403. Signing in
(`POST /auth/login`) takes no credentials and is tested with the sessions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pacinglab.jobs.runtime import Runtime
from pacinglab.users import service as users_service

from support.api import (
    COURSE_M,
    SUBJECT_14,
    Person,
    course_csv,
    invite_person,
    make_person,
    ride_csv,
    three_minute_test_fit,
    wait_until,
)

API = "/api/v1"
CALLERS = ("nobody", "other", "athlete", "owner")
WHATIF = {"options": {"preset": "paper"}, "vary": ["cda_m2=-2%"]}
"""A what-if run of one row on the paper grid: quick to solve."""


@dataclass(frozen=True)
class Case:
    """One route, how to call it, and the status each caller gets (in CALLERS order)."""

    method: str
    route: str
    path: str
    expected: tuple[int, int, int, int]
    json: Any = None
    files: dict[str, Any] | None = None
    data: dict[str, str] | None = None
    headers: dict[str, str] | None = None


def make_world(client, runtime: Runtime, tmp_path: Path) -> dict[str, Any]:
    """The owner's athlete (linked to the athlete's account), course, 3MT, ride, solve, a
    rerun of it and a what-if run, all done."""
    owner = make_person(runtime, "owner@example.org")
    other = make_person(runtime, "other@example.org")
    headers = owner.headers
    athlete_row = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    athlete = invite_person(client, runtime, owner, athlete_row["id"], "rider@example.org")
    with runtime.session_factory() as db_session:
        owner_user = users_service.get(db_session=db_session, user_id=owner.user_id)
        spare, _ = users_service.create_token(db_session=db_session, user=owner_user, name="spare")
        db_session.commit()
    course = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=headers
    ).json()
    tests = {}
    for kind, name, data in (
        ("3mt", "3mt.fit", three_minute_test_fit(tmp_path)),
        ("ride", "ride.csv", ride_csv(tmp_path)),
    ):
        answer = client.post(
            f"{API}/athletes/{athlete_row['id']}/tests",
            files={"file": (name, data)},
            data={"kind": kind},
            headers=headers,
        )
        tests[kind] = wait_until(client, f"{API}/tests/{answer.json()['id']}", headers)
    solve = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_row["id"], "course_id": course["id"]},
        headers=headers,
    ).json()
    assert wait_until(client, f"{API}/solves/{solve['id']}", headers)["status"] == "done"
    rerun = client.post(f"{API}/solves/{solve['id']}/rerun", headers=headers).json()
    assert wait_until(client, f"{API}/solves/{rerun['id']}", headers)["status"] == "done"
    whatif = client.post(
        f"{API}/solves/whatif",
        json={**WHATIF, "athlete_id": athlete_row["id"], "course_id": course["id"]},
        headers=headers,
    ).json()
    assert wait_until(client, f"{API}/solves/whatif/{whatif['id']}", headers)["status"] == "done"
    return {
        "people": {"nobody": None, "other": other, "athlete": athlete, "owner": owner},
        "athlete": athlete_row["id"],
        "course": course["id"],
        "test": tests["3mt"]["id"],
        "ride": tests["ride"]["id"],
        "solve": solve["id"],
        "rerun": rerun["id"],
        "token": spare.id,
        "whatif": whatif["id"],
    }


def cases(world: dict[str, Any], tmp_path: Path) -> list[Case]:
    """Every route; those that change or remove the owner's things come last."""
    a, c, s = world["athlete"], world["course"], world["solve"]
    t, r = world["test"], world["ride"]
    pair = {"athlete_id": a, "course_id": c}
    whatif = {**WHATIF, **pair}
    new_athlete = {"name": "New", "profile": SUBJECT_14}
    return [
        Case("GET", "/users/me", "/users/me", (401, 200, 200, 200)),
        Case("POST", "/tokens", "/tokens", (401, 201, 201, 201), json={"name": "x"}),
        Case("GET", "/tokens", "/tokens", (401, 200, 200, 200)),
        Case("GET", "/athletes", "/athletes", (401, 200, 200, 200)),
        Case("POST", "/athletes", "/athletes", (401, 201, 403, 201), json=new_athlete),
        Case("GET", "/athletes/{athlete_id}", f"/athletes/{a}", (401, 404, 200, 200)),
        Case(
            "PATCH",
            "/athletes/{athlete_id}",
            f"/athletes/{a}",
            (401, 404, 403, 200),
            json={"mass_kg": 61.0},
        ),
        Case(
            "GET",
            "/athletes/{athlete_id}/history",
            f"/athletes/{a}/history",
            (401, 404, 200, 200),
        ),
        Case(
            "GET",
            "/athletes/{athlete_id}/protocols/{name}",
            f"/athletes/{a}/protocols/3mt?format=zwo",
            (401, 404, 200, 200),
        ),
        Case(
            "POST",
            "/athletes/{athlete_id}/tests",
            f"/athletes/{a}/tests",
            (401, 404, 403, 202),
            files={"file": ("3mt.fit", three_minute_test_fit(tmp_path, seed=3))},
            data={"kind": "3mt"},
        ),
        Case("GET", "/tests", "/tests", (401, 200, 200, 200)),
        Case("GET", "/tests/{test_id}", f"/tests/{t}", (401, 404, 200, 200)),
        Case("POST", "/tests/{test_id}/apply", f"/tests/{t}/apply", (401, 404, 403, 200)),
        # the test is done: only a failed one is run again
        Case("POST", "/tests/{test_id}/retry", f"/tests/{t}/retry", (401, 404, 403, 409)),
        # filed as what it is already: nothing changes, but only the coach may ask
        Case(
            "PATCH", "/tests/{test_id}", f"/tests/{t}", (401, 404, 403, 200), json={"kind": "3mt"}
        ),
        Case(
            "POST",
            "/courses",
            "/courses",
            (401, 201, 403, 201),
            files={"file": ("c.csv", course_csv(1_000.0))},
        ),
        Case("GET", "/courses", "/courses", (401, 200, 200, 200)),
        Case("GET", "/courses/{course_id}", f"/courses/{c}", (401, 404, 200, 200)),
        Case(
            "PATCH",
            "/courses/{course_id}",
            f"/courses/{c}",
            (401, 404, 403, 200),
            json={"name": "Renamed"},
        ),
        Case(
            "POST",
            "/courses/{course_id}/versions",
            f"/courses/{c}/versions",
            (401, 404, 403, 201),
            json={"smoothing_m": 0},
        ),
        Case("POST", "/solves", "/solves", (401, 404, 403, 202), json=pair),
        Case(
            "POST",
            "/solves/batch",
            "/solves/batch",
            (401, 404, 403, 202),
            json={"pairs": [pair], "options": {"preset": "default"}},
        ),
        Case("GET", "/solves", "/solves", (401, 200, 200, 200)),
        Case("GET", "/solve-options", "/solve-options", (401, 200, 200, 200)),
        Case("GET", "/solves/{solve_id}", f"/solves/{s}", (401, 404, 200, 200)),
        Case("GET", "/solves/{solve_id}/plan", f"/solves/{s}/plan", (401, 404, 200, 200)),
        Case(
            "POST",
            "/solves/{solve_id}/plan/preview",
            f"/solves/{s}/plan/preview",
            (401, 404, 200, 200),  # rides an edit, saves nothing: whoever sees the solve
            json={"segments": [{"start_m": 0.0, "end_m": COURSE_M, "power_w": 200.0}]},
        ),
        Case(
            "PUT",
            "/solves/{solve_id}/plan",
            f"/solves/{s}/plan",
            (401, 404, 403, 200),  # saves the edit: the athlete's coach only
            json={"segments": [{"start_m": 0.0, "end_m": COURSE_M, "power_w": 200.0}]},
            headers={"If-Match": "*"},
        ),
        Case(
            "DELETE",
            "/solves/{solve_id}/plan",
            f"/solves/{s}/plan",
            (401, 404, 403, 200),
            headers={"If-Match": "*"},
        ),
        Case(
            "GET",
            "/solves/{solve_id}/compare",
            f"/solves/{s}/compare?ride_test_id={r}",
            (401, 404, 200, 200),
        ),
        Case(
            "GET",
            "/solves/{solve_id}/compare-solve",
            f"/solves/{s}/compare-solve?other_id={world['rerun']}",
            (401, 404, 200, 200),
        ),
        Case(
            "GET",
            "/solves/{solve_id}/strategies",
            f"/solves/{s}/strategies?ride_test_id={r}",
            (401, 404, 200, 200),
        ),
        Case("POST", "/solves/{solve_id}/rerun", f"/solves/{s}/rerun", (401, 404, 403, 202)),
        Case(
            "GET",
            "/solves/{solve_id}/changes",
            f"/solves/{world['rerun']}/changes",
            (401, 404, 200, 200),
        ),
        Case("POST", "/solves/whatif", "/solves/whatif", (401, 404, 403, 202), json=whatif),
        Case(
            "GET",
            "/solves/whatif/{whatif_id}",
            f"/solves/whatif/{world['whatif']}",
            (401, 404, 200, 200),
        ),
        # a wrong current password, so that everyone's credentials last for the rest
        Case(
            "POST",
            "/users/me/password",
            "/users/me/password",
            (401, 422, 422, 422),
            json={"current_password": "not it", "new_password": "long enough, surely"},
        ),
        # the athlete has an account already: an invitation of them is a conflict
        Case(
            "POST",
            "/athletes/{athlete_id}/invitations",
            f"/athletes/{a}/invitations",
            (401, 404, 403, 409),
            json={"email": "someone.new@example.org"},
        ),
        # needs no credentials; no invitation has this token
        Case(
            "POST",
            "/invitations/accept",
            "/invitations/accept",
            (404, 404, 404, 404),
            json={"token": "no-such-token", "password": "a long passphrase"},
        ),
        Case("POST", "/auth/logout", "/auth/logout", (401, 204, 204, 204)),
        Case("DELETE", "/solves/{solve_id}", f"/solves/{s}?remove=true", (401, 404, 403, 204)),
        Case(
            "DELETE",
            "/solves/whatif/{whatif_id}",
            f"/solves/whatif/{world['whatif']}",
            (401, 404, 403, 204),
        ),
        # the batch's solve still uses the course
        Case("DELETE", "/courses/{course_id}", f"/courses/{c}", (401, 404, 403, 409)),
        Case("DELETE", "/tests/{test_id}", f"/tests/{t}", (401, 404, 403, 204)),
        Case("DELETE", "/athletes/{athlete_id}", f"/athletes/{a}", (401, 404, 403, 204)),
        Case("DELETE", "/tokens/{token_id}", f"/tokens/{world['token']}", (401, 404, 404, 204)),
        # ends everyone's sessions and revokes the tokens their calls use: the very last call
        Case(
            "POST",
            "/users/me/sign-out-everywhere",
            "/users/me/sign-out-everywhere",
            (401, 200, 200, 200),
        ),
    ]


def call(client, case: Case, person: Person | None) -> int:
    """The status of `case` called by `person` (None: no credentials)."""
    headers = ({} if person is None else dict(person.headers)) | (case.headers or {})
    answer = client.request(
        case.method,
        API + case.path,
        json=case.json,
        files=case.files,
        data=case.data,
        headers=headers,
    )
    if answer.status_code >= 400:
        assert answer.headers["content-type"] == "application/problem+json", answer.text
    return answer.status_code


def test_every_route_for_every_caller(client, runtime: Runtime, tmp_path: Path) -> None:
    world = make_world(client, runtime, tmp_path)
    table = cases(world, tmp_path)
    paths = client.get("/openapi.json").json()["paths"]
    api_routes = {
        (method.upper(), path.removeprefix(API))
        for path, operations in paths.items()
        if path.startswith(f"{API}/") and path != f"{API}/auth/login"
        for method in operations
    }
    assert {(case.method, case.route) for case in table} == api_routes
    people = world["people"]
    got = {}
    for case in table:
        got[(case.method, case.route)] = tuple(
            call(client, case, people[caller]) for caller in CALLERS
        )
    expected = {(case.method, case.route): case.expected for case in table}
    assert got == expected
