"""Schemathesis against the OpenAPI document: every operation, with generated requests.

The service runs on a fresh database (SQLite, and PostgreSQL where a server is reachable)
seeded through the API with one of each thing a
path can name: a coach (whose API token authenticates every request), an athlete, a course, a
fitted 3MT lab test, a done solve and a done what-if run. Requests are generated from the
document (valid input, `GenerationMode.POSITIVE`, and invalid input, `NEGATIVE`); the path ids
are the seeded ones, so
the operations answer from real rows rather than 404 alone. DELETE operations and the two that
end the token (signing out everywhere, changing the password) keep their generated ids and
bodies and run last, so they cannot take the rows or the token away from the others.

Every answer must pass Schemathesis' response conformance checks: no 5xx
(`not_a_server_error`), a status the operation documents, the documented content type and
headers, and a body that validates against the documented schema. Hypothesis runs
derandomized, without its example database, with a fixed number of examples per operation:
the same requests every run, about 15 s of CPU per database.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)

from pacinglab.api import create_app
from pacinglab.settings import Settings
from pacinglab.users import service as users_service

from .api_setup import (
    API,
    SUBJECT_14,
    add_athlete,
    add_course,
    course_csv,
    make_person,
    solve_done,
    three_minute_test_fit,
    upload_test,
    wait_until,
)
from databases import postgres_schema

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

EXAMPLES = {GenerationMode.POSITIVE: 10, GenerationMode.NEGATIVE: 5}
CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
]
RUN_LAST = ("POST /api/v1/users/me/sign-out-everywhere", "POST /api/v1/users/me/password")
COURSE_M = 1_000.0  # a short course, so the seeded solve is done in a second or two
SEEDED_SOLVE_OPTIONS = {"reserve_j": 1000.0, "insights": True, "wind_speed_mps": 3.0}
"""The seeded solve's options: its solution document has a `constraint`, `insights`, a `wind`
and a finish band, so that the response checks cover them too."""


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def module_database(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """A database of this module's own: a SQLite file, or a PostgreSQL schema (skipped, with
    the reason, when no server is reachable), as tests/databases.py makes them per test."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path_factory.mktemp('fuzz-db') / 'pacinglab.db'}"
        return
    with postgres_schema() as (_, url):
        yield url


@pytest.fixture(scope="module")
def seeded(
    module_database: str, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[dict[str, Any]]:
    """A running service with one row of each kind; the client, headers and ids."""
    folder = tmp_path_factory.mktemp("fuzz-api")
    app_settings = Settings(
        env="development",
        database_url=module_database,
        data_dir=folder / "data",
        workers=2,
        max_upload_bytes=200_000,
    )
    with TestClient(create_app(app_settings)) as client:
        coach = make_person(client.app.state.runtime, "coach@example.org")
        headers = coach.headers
        athlete = client.post(
            f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
        )
        assert athlete.status_code == 201, athlete.text
        athlete_id = athlete.json()["id"]
        test = upload_test(client, athlete_id, "3mt.fit", three_minute_test_fit(folder), headers)
        assert test.status_code == 202, test.text
        assert wait_until(client, test.headers["location"], headers)["status"] == "done"
        course = client.post(
            f"{API}/courses",
            files={"file": ("hill.csv", course_csv(COURSE_M), "text/csv")},
            headers=headers,
        )
        assert course.status_code == 201, course.text
        solve = client.post(
            f"{API}/solves",
            json={
                "athlete_id": athlete_id,
                "course_id": course.json()["id"],
                "options": SEEDED_SOLVE_OPTIONS,
            },
            headers=headers,
        )
        assert solve.status_code == 202, solve.text
        assert wait_until(client, solve.headers["location"], headers)["status"] == "done"
        whatif = client.post(
            f"{API}/solves/whatif",
            json={
                "athlete_id": athlete_id,
                "course_id": course.json()["id"],
                "options": {"preset": "paper"},
                "vary": ["cda_m2=-2%"],
            },
            headers=headers,
        )
        assert whatif.status_code == 202, whatif.text
        assert wait_until(client, whatif.headers["location"], headers)["status"] == "done"
        ids = {
            "athlete_id": athlete_id,
            "course_id": course.json()["id"],
            "test_id": test.json()["id"],
            "solve_id": solve.json()["id"],
            "token_id": coach.token_id,
            "whatif_id": whatif.json()["id"],
            "name": "3mt",  # a test protocol's name
        }
        yield {"client": client, "headers": headers, "ids": ids, "coach_id": coach.user_id}


@pytest.fixture
def signed_in(seeded: dict[str, Any]) -> dict[str, Any]:
    """`seeded` with headers of a new API token of the coach: a test before may have signed
    the coach out everywhere."""
    runtime = seeded["client"].app.state.runtime
    with runtime.session_factory() as db_session:
        coach = users_service.get(db_session=db_session, user_id=seeded["coach_id"])
        _, token = users_service.create_token(db_session=db_session, user=coach, name="fuzz")
        db_session.commit()
    return {**seeded, "headers": {"Authorization": f"Bearer {token}"}}


def _operations(app_document: dict[str, Any]) -> list[Any]:
    """The document's operations, DELETEs and the token-ending ones last."""
    schema = schemathesis.openapi.from_dict(app_document)
    operations = [result.ok() for result in schema.get_all_operations()]

    def order(operation: Any) -> tuple[int, str]:
        last = operation.method.upper() == "DELETE" or operation.label in RUN_LAST
        return (1 if last else 0, operation.label)

    return sorted(operations, key=order)


def _send(client: TestClient, case: Any, headers: dict[str, str]) -> Any:
    """The case as a request to the in-process service; its answer."""
    kwargs = case.as_transport_kwargs(base_url="http://testserver", headers=headers)
    request = {key: kwargs[key] for key in ("method", "url", "params", "headers") if key in kwargs}
    if kwargs.get("json") is not None:
        request["json"] = kwargs["json"]
    if kwargs.get("files") is not None:
        request["files"] = [(name, _file_part(part)) for name, part in _items(kwargs["files"])]
    data = kwargs.get("data")
    if isinstance(data, bytes | str):
        request["content"] = data
    elif data is not None:
        request["data"] = data
    response = client.request(**request)
    response.request.read()  # a multipart body is a stream; the checks read what was sent
    return response


def _items(files: Any) -> list[tuple[str, Any]]:
    return list(files.items()) if isinstance(files, dict) else list(files)


def _file_part(part: Any) -> Any:
    """A multipart part as httpx takes it: a generated value that is not bytes (an integer
    where a file goes, in negative cases) is sent as its text."""
    if not isinstance(part, tuple):
        part = (None, part)
    filename, content, *rest = part
    if not isinstance(content, bytes | str):
        content = str(content)
    return (filename, content, *rest)


def _exercise(operation: Any, seeded: dict[str, Any], mode: GenerationMode) -> list[str]:
    """Run the operation's generated cases; a line per failed check."""
    client, headers, ids = seeded["client"], seeded["headers"], seeded["ids"]
    keep_generated = operation.method.upper() == "DELETE" or operation.label in RUN_LAST
    failures: list[str] = []

    @settings(
        max_examples=EXAMPLES[mode],
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(case=operation.as_strategy(generation_mode=mode))
    def run(case: Any) -> None:
        if not keep_generated and mode is GenerationMode.POSITIVE and case.path_parameters:
            for name in case.path_parameters:
                if name in ids:
                    case.path_parameters[name] = ids[name]
        response = _send(client, case, headers)
        try:
            case.validate_response(response, checks=CHECKS)
        except (AssertionError, BaseExceptionGroup) as error:  # the failed checks, named
            failures.append(
                f"{case.method} {case.formatted_path} -> {response.status_code}: {error}"
            )

    try:
        run()
    except Unsatisfiable:  # nothing of the operation can be made invalid (no parameters)
        assert mode is GenerationMode.NEGATIVE
    return failures


def test_every_operation_answers_as_documented(signed_in: dict[str, Any]) -> None:
    """No server error and no answer outside the document, for any generated request."""
    failures: list[str] = []
    for operation in _operations(signed_in["client"].app.openapi()):
        for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
            failures.extend(_exercise(operation, signed_in, mode))
    shown = "\n\n".join(failures[:10])
    assert not failures, f"{len(failures)} answers failed the checks:\n{shown}"


def test_a_solve_answer_is_checked_down_to_its_solution_document(client, runtime) -> None:
    """The response schema check of `GET /solves/{id}` reaches into `result`: a solve with the
    seeded solve's options (on a service of its own: the operations above may have deleted the
    seeded rows) passes it, with its `constraint`, `insights`, `wind` and finish band, and the
    same answer fails it with its `total_time_s` as text, a key of its `constraint` or of a term
    of its band missing, or a key its `wind` does not name."""
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    solve = solve_done(client, coach, athlete_id, course_id, SEEDED_SOLVE_OPTIONS)
    schema = schemathesis.openapi.from_dict(client.app.openapi())
    case = schema[f"{API}/solves/{{solve_id}}"]["GET"].Case(
        path_parameters={"solve_id": solve["id"]}
    )
    response = _send(client, case, coach.headers)
    case.validate_response(response, checks=[response_schema_conformance])
    written = set(response.json()["result"])
    assert {"constraint", "insights", "wind", "finish_band_s", "finish_uncertainty"} <= written

    def as_text(result: dict[str, Any]) -> None:
        result["total_time_s"] = str(result["total_time_s"])

    def without_sweeps(result: dict[str, Any]) -> None:
        del result["constraint"]["sweeps"]

    def without_a_terms_sd(result: dict[str, Any]) -> None:
        del result["finish_uncertainty"]["terms"][0]["sd"]

    def with_unknown_key(result: dict[str, Any]) -> None:
        result["wind"]["gust_mps"] = 12.0

    passed = []
    for change in (as_text, without_sweeps, without_a_terms_sd, with_unknown_key):
        body = response.json()
        change(body["result"])
        forged = httpx.Response(
            200, json=body, headers={"content-type": "application/json"}, request=response.request
        )
        forged.elapsed = response.elapsed
        try:
            case.validate_response(forged, checks=[response_schema_conformance])
        except (AssertionError, BaseExceptionGroup):
            continue
        passed.append(change.__name__)
    assert not passed, f"the response check passed a result {', '.join(passed)}"


METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")


def test_a_method_a_path_lacks_is_405_listing_all_its_methods(signed_in: dict[str, Any]) -> None:
    """RFC 9110 §15.5.6: a 405 carries `Allow` with the methods the resource has. Each
    documented path, at the seeded ids, is sent every method it does not document; `Allow`
    must name exactly the methods the document gives the path, and HEAD where it gives GET
    (HTTP implies HEAD wherever GET is; the document lists GET alone). Before, `Allow` named
    only those of one of its routes: `PUT /athletes/1` said `Allow: GET`, and
    `GET /solves/batch` was a 422 about solve "batch"."""
    client, headers, ids = signed_in["client"], signed_in["headers"], signed_in["ids"]
    wrong: list[str] = []
    for template, item in client.app.openapi()["paths"].items():
        documented = sorted(method.upper() for method in item)
        allowed = sorted({*documented, "HEAD"} if "GET" in documented else documented)
        path = template.format(**ids)
        for method in METHODS:
            if method in allowed:
                continue
            answer = client.request(method, path, headers=headers)
            allow = answer.headers.get("allow", "")
            if answer.status_code != 405 or allow != ", ".join(allowed):
                wrong.append(f"{method} {path}: {answer.status_code}, Allow: {allow!r}")
    assert not wrong, "\n".join(wrong)


def test_head_answers_every_get_as_get_does_without_a_body(signed_in: dict[str, Any]) -> None:
    """RFC 9110 §9.3.2: HEAD is GET without the content. Every documented GET path, at the
    seeded ids, answers HEAD with GET's status and headers (its media type, length, ETag,
    security headers) and an empty body; the date and the per-request headers aside."""
    client, headers, ids = signed_in["client"], signed_in["headers"], signed_in["ids"]
    per_request = {"date", "x-request-id"}
    wrong: list[str] = []
    for template, item in client.app.openapi()["paths"].items():
        if "get" not in item:
            continue
        path = template.format(**ids)
        got = client.get(path, headers=headers)
        head = client.head(path, headers=headers)
        got_headers = {k: v for k, v in got.headers.items() if k not in per_request}
        head_headers = {k: v for k, v in head.headers.items() if k not in per_request}
        if head.status_code != got.status_code or head_headers != got_headers or head.content:
            wrong.append(
                f"HEAD {path}: {head.status_code} {head_headers} {len(head.content)} bytes; "
                f"GET: {got.status_code} {got_headers}"
            )
    assert not wrong, "\n".join(wrong)
