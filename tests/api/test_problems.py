"""Problem documents for every error, upload limits, ETags and pagination."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
from sqlalchemy import func, select

from pacinglab.api import create_app
from pacinglab.api.problems import INTERNAL_ERROR_DETAIL, InternalErrorMiddleware
from pacinglab.api.uploads import MULTIPART_OVERHEAD_BYTES
from pacinglab.blobs import Blob
from pacinglab.jobs.runtime import Runtime
from pacinglab.labtests.models import LabTest
from pacinglab.settings import Settings

from support.api import (
    MAX_UPLOAD_BYTES,
    SUBJECT_14,
    TestClient,
    assert_problem,
    course_csv,
    make_person,
    three_minute_test_fit,
    upload_test,
    wait_until,
)
from support.synthetic import synthetic_three_minute_test
from support.writers import write_fit

API = "/api/v1"


def stored_uploads(runtime: Runtime) -> tuple[int, int, list[Path]]:
    """Lab test rows, blob rows and files in the blob folder."""
    with runtime.session_factory() as db_session:
        tests = db_session.scalar(select(func.count()).select_from(LabTest))
        blobs = db_session.scalar(select(func.count()).select_from(Blob))
    return tests, blobs, [p for p in runtime.blob_store.root.glob("??/*") if p.is_file()]


def new_athlete(client, person) -> dict:
    answer = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=person.headers
    )
    assert answer.status_code == 201, answer.text
    return answer.json()


def test_errors_are_problem_documents(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    other = make_person(runtime, "other@example.org")
    rider = make_person(runtime, "rider@example.org", role="athlete")
    athlete = new_athlete(client, coach)

    unauthenticated = assert_problem(client.get(f"{API}/athletes"), 401, "sign in")
    assert unauthenticated["type"] == "urn:pacinglab:problem:unauthenticated"
    assert client.get(f"{API}/athletes").headers["www-authenticate"] == "Bearer"
    bad_token = client.get(f"{API}/athletes", headers={"Authorization": "Bearer plt_nope"})
    assert_problem(bad_token, 401, "unknown or revoked API token")
    assert bad_token.headers["www-authenticate"] == "Bearer"

    forbidden = client.post(
        f"{API}/athletes", json={"name": "X", "profile": SUBJECT_14}, headers=rider.headers
    )
    assert_problem(forbidden, 403, "only a coach can add athletes")

    # someone else's athlete does not exist for them
    assert_problem(
        client.get(f"{API}/athletes/{athlete['id']}", headers=other.headers), 404, "no athlete"
    )
    assert_problem(client.get(f"{API}/no/such/route"), 404, "no route /api/v1/no/such/route")
    not_allowed = assert_problem(client.put(f"{API}/athletes", headers=coach.headers), 405)
    allows = "it allows GET, HEAD, POST"  # HEAD wherever GET is
    assert not_allowed["detail"] == f"PUT is not allowed on /api/v1/athletes; {allows}"

    # a profile value out of range: the service's words; a missing field: the field named
    out_of_range = client.patch(
        f"{API}/athletes/{athlete['id']}", json={"cda_m2": 3.2}, headers=coach.headers
    )
    assert_problem(out_of_range, 422, "cda_m2 = 3.2 is outside")
    unknown_key = client.patch(
        f"{API}/athletes/{athlete['id']}", json={"cp_watts": 250}, headers=coach.headers
    )
    assert_problem(unknown_key, 422, "did you mean cp_w?")
    missing = assert_problem(
        client.post(f"{API}/athletes", json={"profile": {}}, headers=coach.headers), 422
    )
    assert missing["type"] == "urn:pacinglab:problem:validation-error"
    assert {"loc": ["body", "name"], "msg": "Field required", "type": "missing"} in missing[
        "errors"
    ]
    # a path id that is not digits names no resource (pacinglab.api.params)
    assert_problem(
        client.get(f"{API}/athletes/abc", headers=coach.headers), 404, "an id in a path is a whole"
    )
    bad_json = client.post(
        f"{API}/athletes",
        content=b"{not json",
        headers={**coach.headers, "Content-Type": "application/json"},
    )
    assert_problem(bad_json, 422)


def test_a_body_that_is_not_json_says_what_is_wrong_and_what_to_do(client, runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    as_json = {**coach.headers, "Content-Type": "application/json"}
    # the 14th character (index 13) is the `"` opening the second key, where a comma belongs:
    # Python's json module says "Expecting ',' delimiter: line 1 column 14 (char 13)"
    bad_json = client.post(
        f"{API}/athletes", content=b'{"name": "X" "profile": {}}', headers=as_json
    )
    problem = assert_problem(
        bad_json,
        422,
        "the request body is not valid JSON: Expecting ',' delimiter at line 1, column 14 "
        "(character 13); send one JSON object",
    )
    assert problem["errors"] == [
        {"loc": ["body", 13], "msg": problem["detail"], "type": "json_invalid"}
    ]
    # the second line's 3rd character: lines and columns count from 1
    two_lines = client.post(f"{API}/athletes", content=b'{"name": "X",\n  ]', headers=as_json)
    assert_problem(
        two_lines, 422, "Expecting property name enclosed in double quotes at line 2, column 3"
    )
    # 0xe9 is é in Latin-1, not UTF-8: the framework's 400, with the byte and where it is
    latin_1 = client.post(
        f"{API}/athletes", content='{"name": "Zoé"}'.encode("latin-1"), headers=as_json
    )
    assert_problem(
        latin_1, 400, "the request body is not UTF-8 text: byte 0xe9 at position 12 is not UTF-8"
    )
    as_text = {**coach.headers, "Content-Type": "text/plain; charset=utf-8"}
    text = client.post(f"{API}/athletes", content=b'{"name": "X"}', headers=as_text)
    problem = assert_problem(
        text,
        422,
        "the request body came with Content-Type text/plain, and this route reads JSON; send "
        "the body as JSON with the header Content-Type: application/json",
    )
    assert problem["errors"][0]["loc"] == ["body"]
    untyped = client.post(f"{API}/athletes", content=b'{"name": "X"}', headers=coach.headers)
    assert_problem(untyped, 422, "the request body came with no Content-Type")
    # a JSON body with a JSON media type but the wrong fields keeps the field-by-field words
    missing = client.post(f"{API}/athletes", content=b"{}", headers=as_json)
    assert_problem(missing, 422, "body.name: Field required")


def test_a_test_that_is_not_done_is_a_conflict(recorded_client, tmp_path: Path) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete = new_athlete(client, coach)
    upload = upload_test(
        client, athlete["id"], "3mt.fit", three_minute_test_fit(tmp_path), coach.headers
    )
    assert upload.status_code == 202
    assert queue.jobs == [("labtest", upload.json()["id"])]  # enqueued once committed
    applied = client.post(f"{API}/tests/{upload.json()['id']}/apply", headers=coach.headers)
    assert_problem(applied, 409, "queued")
    course = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=coach.headers
    ).json()
    solve = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete["id"], "course_id": course["id"]},
        headers=coach.headers,
    ).json()
    assert solve["status"] == "queued"
    for url in (
        f"{API}/solves/{solve['id']}/plan",
        f"{API}/solves/{solve['id']}/compare?ride_test_id={upload.json()['id']}",
    ):
        assert_problem(client.get(url, headers=coach.headers), 409, "queued")


def test_a_file_that_is_not_a_3mt_fails_and_cannot_be_applied(client, tmp_path: Path) -> None:
    # A sprint that fades with alpha = 0.3 1/s (a 3 s time constant) and then holds 242 W: its
    # fit lies inside the athlete ranges but is no 3MT, so the test fails and applies nothing.
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete = new_athlete(client, coach)
    time_s, power_w = synthetic_three_minute_test(242.0, 2000.0, 0.3, seed=1)
    sprint = write_fit(tmp_path / "sprint.fit", time_s, power_w).read_bytes()
    upload = upload_test(client, athlete["id"], "sprint.fit", sprint, coach.headers)
    assert upload.status_code == 202, upload.text
    test = wait_until(client, upload.headers["location"], coach.headers)
    assert test["status"] == "failed"
    assert test["error"].startswith("sprint.fit: this is not a 3-minute all-out test")
    assert "within 3 s of the peak" in test["error"] and test["fit"] is None
    applied = client.post(f"{API}/tests/{test['id']}/apply", headers=coach.headers)
    assert_problem(applied, 409, "failed")
    profile = client.get(f"{API}/athletes/{athlete['id']}", headers=coach.headers).json()
    assert profile["profile"]["cp_w"] == SUBJECT_14["cp_w"]


def test_uploads_over_the_limit_are_413_and_leave_nothing(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete = new_athlete(client, coach)
    url = f"{API}/athletes/{athlete['id']}/tests"
    # one byte over the limit: the body passes the early check, the file read does not
    just_over = b"x" * (MAX_UPLOAD_BYTES + 1)
    answer = client.post(
        url, files={"file": ("big.fit", just_over)}, data={"kind": "3mt"}, headers=coach.headers
    )
    assert_problem(answer, 413, "over the limit of 0.2 MB")
    # a Content-Length beyond limit and multipart room: refused before the body is read
    huge = b"x" * (MAX_UPLOAD_BYTES + MULTIPART_OVERHEAD_BYTES + 1)
    answer = client.post(f"{API}/courses", files={"file": ("big.csv", huge)}, headers=coach.headers)
    assert_problem(answer, 413, "the request body")

    # a body without a length, sent in chunks, is cut off once it passes the limit
    def chunks():
        for _ in range(10):
            yield b"y" * 50_000

    answer = client.post(
        f"{API}/athletes",
        content=chunks(),
        headers={**coach.headers, "Content-Type": "application/json"},
    )
    assert_problem(answer, 413)
    assert stored_uploads(runtime) == (0, 0, [])


def test_garbage_uploads_are_422_and_leave_nothing(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete = new_athlete(client, coach)
    test = upload_test(client, athlete["id"], "3mt.fit", b"this is not a FIT file", coach.headers)
    assert_problem(test, 422, "3mt.fit is not a FIT file")
    course = client.post(
        f"{API}/courses",
        files={"file": ("course.csv", b"distance_m,elevation_m\n0,1\n")},
        headers=coach.headers,
    )
    assert_problem(course, 422, "course.csv")
    wrong_kind = upload_test(client, athlete["id"], "3mt.fit", b"x", coach.headers, kind="marathon")
    assert_problem(wrong_kind, 422)
    assert stored_uploads(runtime) == (0, 0, [])
    assert client.get(f"{API}/courses", headers=coach.headers).json()["total"] == 0


def test_an_unhandled_error_is_a_generic_500(
    settings: Settings, caplog: pytest.LogCaptureFixture
) -> None:
    app = create_app(settings)

    @app.get("/broken")
    def broken() -> None:
        raise RuntimeError("secret internals")

    with (
        TestClient(app, raise_server_exceptions=False) as client,
        caplog.at_level(logging.ERROR, logger="pacinglab.api.problems"),
    ):
        answer = client.get("/broken")
    document = assert_problem(answer, 500, "internal error")
    assert "secret" not in answer.text and "Traceback" not in answer.text
    assert document["type"] == "urn:pacinglab:problem:internal-error"
    assert any("secret internals" in str(r.exc_info) for r in caplog.records)


def test_an_unhandled_error_ends_inside_the_application(
    settings: Settings, caplog: pytest.LogCaptureFixture
) -> None:
    """The test client raises what the application raises (its default): the error of a
    route is answered with the 500 problem and goes no further, so uvicorn keeps the
    connection (tests/faults/test_api_faults.py shows it on a real server); its traceback is
    logged once."""
    app = create_app(settings)

    @app.get("/broken")
    def broken() -> None:
        raise RuntimeError("secret internals")

    with TestClient(app) as client, caplog.at_level(logging.ERROR, "pacinglab.api.problems"):
        answer = client.get("/broken")
    document = assert_problem(answer, 500)
    assert document["detail"] == INTERNAL_ERROR_DETAIL
    assert answer.headers["x-content-type-options"] == "nosniff"
    logged = [r for r in caplog.records if r.exc_info and "secret internals" in str(r.exc_info)]
    assert len(logged) == 1


async def _raise_before_answering(scope, receive, send) -> None:
    raise RuntimeError("a middleware's fault")


async def _raise_mid_answer(scope, receive, send) -> None:
    await send({"type": "http.response.start", "status": 200, "headers": []})
    await send({"type": "http.response.body", "body": b"part", "more_body": True})
    raise RuntimeError("cut short")


def test_an_error_outside_the_framework_is_answered_with_the_500_problem(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """An error raised before anything was sent, where Starlette's handler cannot see it (a
    middleware outside it): `InternalErrorMiddleware` logs it and answers the whole 500
    problem document, with the headers it was given. One raised after part of an answer
    went out is raised again: closing the connection is the only way left to say the answer
    is cut short."""
    headers = {"X-Content-Type-Options": "nosniff"}
    app = InternalErrorMiddleware(_raise_before_answering, headers=headers)
    with caplog.at_level(logging.ERROR, "pacinglab.api.problems"):
        answer = TestClient(app).get("/anything")
    document = assert_problem(answer, 500)
    assert document == {
        "type": "urn:pacinglab:problem:internal-error",
        "title": "Internal Server Error",
        "status": 500,
        "detail": INTERNAL_ERROR_DETAIL,
    }
    assert answer.headers["x-content-type-options"] == "nosniff"
    assert any("a middleware's fault" in str(r.exc_info) for r in caplog.records)
    with pytest.raises(RuntimeError, match="cut short"):
        TestClient(InternalErrorMiddleware(_raise_mid_answer)).get("/anything")


def test_etag_and_if_none_match(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete = new_athlete(client, coach)
    url = f"{API}/athletes/{athlete['id']}"
    first = client.get(url, headers=coach.headers)
    tag = first.headers["etag"]
    assert tag.startswith('"') and len(tag) == 66  # a quoted SHA-256 of the body
    assert client.get(url, headers=coach.headers).headers["etag"] == tag  # same body, same tag
    cached = client.get(url, headers={**coach.headers, "If-None-Match": tag})
    assert cached.status_code == 304 and cached.content == b""
    assert cached.headers["etag"] == tag
    listed = client.get(f"{API}/athletes", headers={**coach.headers, "If-None-Match": f"W/{tag}"})
    assert listed.status_code == 200  # another body, another tag
    client.patch(url, json={"mass_kg": 61.0}, headers=coach.headers)
    changed = client.get(url, headers={**coach.headers, "If-None-Match": tag})
    assert changed.status_code == 200 and changed.headers["etag"] != tag
    assert changed.json()["profile"]["mass_kg"] == 61.0


def test_pagination(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    for name in ("Cecile", "Anna", "Bea"):
        client.post(
            f"{API}/athletes", json={"name": name, "profile": SUBJECT_14}, headers=coach.headers
        )
    first = client.get(f"{API}/athletes?limit=2", headers=coach.headers).json()
    assert (first["total"], first["limit"], first["offset"]) == (3, 2, 0)
    assert [a["name"] for a in first["items"]] == ["Anna", "Bea"]  # by name
    rest = client.get(f"{API}/athletes?limit=2&offset=2", headers=coach.headers).json()
    assert [a["name"] for a in rest["items"]] == ["Cecile"]
    beyond = client.get(f"{API}/athletes?offset=10", headers=coach.headers).json()
    assert beyond["items"] == [] and beyond["total"] == 3
    for query in ("limit=0", "limit=201", "offset=-1"):
        assert_problem(client.get(f"{API}/athletes?{query}", headers=coach.headers), 422)
