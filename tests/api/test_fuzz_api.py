"""Schemathesis against the OpenAPI document: every operation, with generated requests.

The service runs on a fresh database (SQLite, and PostgreSQL where a server is reachable)
seeded through the API with what every path, query, secret and plan edit can name
(`_seed`): a coach (whose API token authenticates every request), an athlete, a fitted 3MT lab
test, a ride of the course, a failed lab test, a course and a version of it, a done solve (and
its plan's segments, for an edit), a rerun of it and a copy, a done what-if run, an invitation
of a second athlete, and spare rows for the DELETEs.
Requests are generated from the document (valid input, `GenerationMode.POSITIVE`, and invalid
input, `NEGATIVE`). A valid case takes from the seeded rows what the document cannot know
(`Seed`): the ids in its path and query, the coach's email and password where it signs in or
changes the password, the invitation's token, and for its first case a readable file where it
uploads one; so every operation answers from real rows, and each gets at least one 2xx. The
DELETE operations and the two that end the token (signing out everywhere, changing the
password) run last, the DELETEs on spare rows of their own, so that they cannot take the rows
or the token away from the others.

Every answer must pass Schemathesis' response conformance checks: no 5xx
(`not_a_server_error`), a status the operation documents, the documented content type and
headers, and a body that validates against the documented schema. A valid request refused
with 422 conforms only where the refusal says which field broke a rule the document states
(`_unstated_rules`): each `errors[].loc` names a field of the operation (a body property, a
form field, a query or path parameter), and that field's schema states a rule, with a keyword
(`RULE_KEYWORDS`) or in words saying what is refused ("refused", "422"), or the operation's
description names the field with its 422. `RULES_THE_SERVER_CHECKS` holds the eleven rules
a Schemathesis run found unstated, each as the request that breaks it, the field it names and
what the document now says there. Hypothesis runs derandomized, without its example database,
with a fixed number of examples per operation: the same requests every run, about 15 s of CPU
per database.
"""

from __future__ import annotations

import struct
import warnings
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import httpx
import jsonschema_rs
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
from pacinglab.ranges import RANGES
from pacinglab.settings import Settings
from pacinglab.solves.schemas import NOT_BOTH_BOUNDS
from pacinglab.users import service as users_service

from support.api import (
    API,
    PASSWORD,
    SUBJECT_14,
    add_athlete,
    add_course,
    course_csv,
    make_person,
    ride_csv,
    solve_done,
    three_minute_test_fit,
    upload_test,
    wait_until,
)
from support.databases import postgres_schema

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
RULE_KEYWORDS = frozenset(
    {
        "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "enum", "const",
        "pattern", "minLength", "minItems", "maxItems", "minProperties", "oneOf", "not",
    }
)  # fmt: skip
"""The JSON Schema keywords that state a rule of a field."""
RULE_WORDS = ("refused", "422")
"""Words of a description that says what the field refuses."""


@dataclass(frozen=True)
class Seed:
    """What a valid case of one operation takes from the seeded rows: `path` and `query` ids
    (besides the ids every operation takes, `Seeded.ids`), `body` values (secrets: a password,
    an invitation's token), `headers` (a write's `If-Match`), and for the first case, a readable
    `file` (name, bytes, media type)."""

    path: dict[str, Any] = field(default_factory=dict)
    query: dict[str, Any] = field(default_factory=dict)
    body: dict[str, Any] = field(default_factory=dict)
    file: tuple[str, bytes, str] | None = None
    headers: dict[str, str] = field(default_factory=dict)


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def module_database(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """A database of this module's own: a SQLite file, or a PostgreSQL schema (skipped, with
    the reason, when no server is reachable), as tests/support/databases.py makes them per test."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path_factory.mktemp('fuzz-db') / 'pacinglab.db'}"
        return
    with postgres_schema() as (_, url):
        yield url


@pytest.fixture(scope="module")
def seeded(
    module_database: str, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[dict[str, Any]]:
    """A running service with the rows of `_seed`; the client, headers, ids and seeds."""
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
        ids, seeds = _seed(client, coach, folder)
        yield {
            "client": client,
            "headers": coach.headers,
            "ids": ids,
            "seeds": seeds,
            "coach_id": coach.user_id,
        }


def _accepted(answer: Any, status: int = 201) -> dict[str, Any]:
    assert answer.status_code == status, answer.text
    return answer.json()


def _seed(client: TestClient, coach: Any, folder: Any) -> tuple[dict[str, Any], dict[str, Seed]]:
    """The rows every operation can name, made through the API: the ids by parameter name
    (`athlete_id`, `course_id`, ...), and the `Seed` of each operation that needs more."""
    headers = coach.headers

    def post(path: str, status: int = 201, **kwargs: Any) -> dict[str, Any]:
        return _accepted(client.post(f"{API}{path}", headers=headers, **kwargs), status)

    def done(answer: dict[str, Any], path: str, state: str = "done") -> int:
        assert wait_until(client, f"{API}{path}/{answer['id']}", headers)["status"] == state
        return answer["id"]

    def upload(name: str, data: bytes, kind: str) -> dict[str, Any]:
        return _accepted(upload_test(client, athlete_id, name, data, headers, kind), 202)

    athlete_id = post("/athletes", json={"name": "Sub 14", "profile": SUBJECT_14})["id"]
    spare_athlete_id = post("/athletes", json={"name": "Sub 9", "profile": SUBJECT_14})["id"]
    invitation = post(f"/athletes/{spare_athlete_id}/invitations", json={"email": "r@example.org"})
    fit_3mt = three_minute_test_fit(folder)
    test_id = done(upload("3mt.fit", fit_3mt, "3mt"), "/tests")
    ride = ride_csv(folder, COURSE_M)
    ride_test_id = done(upload("ride.csv", ride, "ride"), "/tests")
    failed_test_id = done(upload("short.csv", ride, "3mt"), "/tests", "failed")  # 101 s, no 3MT
    misfiled_test_id = done(upload("misfiled.csv", ride, "3mt"), "/tests", "failed")
    hill = course_csv(COURSE_M)
    course_id = post("/courses", files={"file": ("hill.csv", hill, "text/csv")})["id"]
    version_id = post(f"/courses/{course_id}/versions", json={"smoothing_m": 0.0})["id"]
    request = {"athlete_id": athlete_id, "course_id": course_id}
    solve = post("/solves", 202, json={**request, "options": SEEDED_SOLVE_OPTIONS})
    solve_id = done(solve, "/solves")
    copy_id = post("/solves", 202, json={**request, "options": SEEDED_SOLVE_OPTIONS})["id"]
    plan = client.get(f"{API}/solves/{solve_id}/plan?format=segments-json", headers=headers)
    edit = [{k: s[k] for k in ("start_m", "end_m", "power_w")} for s in plan.json()["segments"]]
    rerun_id = done(post(f"/solves/{solve_id}/rerun", 202), "/solves")
    whatif = {**request, "options": {"preset": "paper"}, "vary": ["cda_m2=-2%"]}
    whatif_id = done(post("/solves/whatif", 202, json=whatif), "/solves/whatif")
    spare_whatif_id = post("/solves/whatif", 202, json=whatif)["id"]
    spare_token_id = post("/tokens", json={"name": "spare"})["id"]
    ids = {
        "athlete_id": athlete_id,
        "course_id": course_id,
        "test_id": test_id,
        "solve_id": solve_id,
        "token_id": coach.token_id,
        "whatif_id": whatif_id,
        "name": "3mt",  # a test protocol's name
        "ride_test_id": ride_test_id,
        "other_id": rerun_id,  # another done solve of the course
    }
    seeds = {
        "GET /api/v1/solves/{solve_id}/changes": Seed(path={"solve_id": rerun_id}),
        # the changes move the numbers to the ends of their ranges: not those the others solve
        "PATCH /api/v1/athletes/{athlete_id}": Seed(path={"athlete_id": spare_athlete_id}),
        "POST /api/v1/tests/{test_id}/retry": Seed(path={"test_id": failed_test_id}),
        # a ride uploaded as a 3MT: re-filed, it is analysed again, leaving the others' tests
        "PATCH /api/v1/tests/{test_id}": Seed(path={"test_id": misfiled_test_id}),
        "POST /api/v1/auth/login": Seed(body={"email": coach.email, "password": PASSWORD}),
        "POST /api/v1/invitations/accept": Seed(
            body={"token": invitation["url"].rsplit("/", 1)[1]}
        ),
        "POST /api/v1/users/me/password": Seed(body={"current_password": PASSWORD}),
        "POST /api/v1/courses": Seed(file=("hill.csv", hill, "text/csv")),
        "POST /api/v1/solves/{solve_id}/plan/preview": Seed(body={"segments": edit}),
        "PUT /api/v1/solves/{solve_id}/plan": Seed(
            body={"segments": edit}, headers={"If-Match": "*"}
        ),
        "DELETE /api/v1/solves/{solve_id}/plan": Seed(
            path={"solve_id": solve_id}, headers={"If-Match": "*"}
        ),
        "POST /api/v1/athletes/{athlete_id}/tests": Seed(
            file=("3mt.fit", fit_3mt, "application/vnd.ant.fit")
        ),
        "DELETE /api/v1/athletes/{athlete_id}": Seed(path={"athlete_id": spare_athlete_id}),
        "DELETE /api/v1/courses/{course_id}": Seed(path={"course_id": version_id}),
        "DELETE /api/v1/solves/{solve_id}": Seed(path={"solve_id": copy_id}),
        "DELETE /api/v1/solves/whatif/{whatif_id}": Seed(path={"whatif_id": spare_whatif_id}),
        "DELETE /api/v1/tests/{test_id}": Seed(path={"test_id": ride_test_id}),
        "DELETE /api/v1/tokens/{token_id}": Seed(path={"token_id": spare_token_id}),
    }
    return ids, seeds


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


def _runs_last(operation: Any) -> bool:
    return operation.method.upper() == "DELETE" or operation.label in RUN_LAST


def _operations(app_document: dict[str, Any]) -> list[Any]:
    """The document's operations, DELETEs and the token-ending ones last."""
    schema = schemathesis.openapi.from_dict(app_document)
    operations = [result.ok() for result in schema.get_all_operations()]
    return sorted(operations, key=lambda operation: (_runs_last(operation), operation.label))


def _send(
    client: TestClient,
    case: Any,
    headers: dict[str, str],
    file: tuple[str, bytes, str] | None = None,
) -> Any:
    """The case as a request to the in-process service (with `file` as its `file` part, when
    given); its answer. The cookies a sign-in sets are dropped: every request authenticates
    with `headers`."""
    kwargs = case.as_transport_kwargs(base_url="http://testserver", headers=headers)
    request = {key: kwargs[key] for key in ("method", "url", "params", "headers") if key in kwargs}
    if kwargs.get("json") is not None:
        request["json"] = kwargs["json"]
    if kwargs.get("files") is not None:
        request["files"] = [
            (name, file if file is not None and name == "file" else _file_part(part))
            for name, part in _items(kwargs["files"])
        ]
    data = kwargs.get("data")
    if isinstance(data, bytes | str):
        request["content"] = data
    elif data is not None:
        request["data"] = data
    response = client.request(**request)
    client.cookies.clear()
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


def _seeded_case(case: Any, operation: Any, seeded: dict[str, Any]) -> None:
    """A valid case with the seeded ids and secrets in place (`Seed`); the DELETEs and the
    operations that end the token take only their own seed's."""
    seed = seeded["seeds"].get(operation.label, Seed())
    ids = {} if _runs_last(operation) else seeded["ids"]
    for name in case.path_parameters or {}:
        if name in {**ids, **seed.path}:
            case.path_parameters[name] = {**ids, **seed.path}[name]
    for name in case.query or {}:
        if name in {**ids, **seed.query}:
            case.query[name] = {**ids, **seed.query}[name]
    if isinstance(case.body, dict):
        case.body.update({name: value for name, value in seed.body.items() if name in case.body})
    if seed.headers:
        case.headers = {**(case.headers or {}), **seed.headers}


def _exercise(
    operation: Any, seeded: dict[str, Any], mode: GenerationMode
) -> tuple[list[str], list[int]]:
    """Run the operation's generated cases: a line per failed check, and the statuses."""
    client, headers = seeded["client"], seeded["headers"]
    document = client.app.openapi()
    seed = seeded["seeds"].get(operation.label, Seed())
    failures: list[str] = []
    statuses: list[int] = []

    @settings(
        max_examples=EXAMPLES[mode],
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(case=operation.as_strategy(generation_mode=mode))
    def run(case: Any) -> None:
        file = None
        if mode is GenerationMode.POSITIVE:
            _seeded_case(case, operation, seeded)
            file = seed.file if not statuses else None
        response = _send(client, case, headers, file)
        statuses.append(response.status_code)
        where = f"{case.method} {case.formatted_path} -> {response.status_code}"
        try:
            case.validate_response(response, checks=CHECKS)
        except (AssertionError, BaseExceptionGroup) as error:  # the failed checks, named
            failures.append(f"{where}: {error}")
        if mode is GenerationMode.POSITIVE and response.status_code == 422:
            unstated = _unstated_rules(document, operation.path, operation.method, response)
            failures.extend(f"{where}: {line}" for line in unstated)

    try:
        run()
    except Unsatisfiable:  # nothing of the operation can be made invalid (no parameters)
        assert mode is GenerationMode.NEGATIVE
    return failures, statuses


def test_every_operation_answers_as_documented(signed_in: dict[str, Any]) -> None:
    """No server error and no answer outside the document, for any generated request; no 422
    for a valid one but for a rule the document states; and a 2xx for a valid request of
    every operation."""
    failures: list[str] = []
    without_success: list[str] = []
    for operation in _operations(signed_in["client"].app.openapi()):
        for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
            found, statuses = _exercise(operation, signed_in, mode)
            failures.extend(found)
            if mode is GenerationMode.POSITIVE and not any(200 <= s < 300 for s in statuses):
                without_success.append(f"{operation.label}: {sorted(set(statuses))}")
    shown = "\n\n".join(failures[:10])
    assert not failures, f"{len(failures)} answers failed the checks:\n{shown}"
    assert not without_success, "no 2xx for a valid request of:\n" + "\n".join(without_success)


# ---------------------------------------------------------------- the rules the document states


def _resolved(document: dict[str, Any], schema: dict[str, Any]) -> list[dict[str, Any]]:
    """`schema` and the schemas it stands for: its `$ref` followed, its `anyOf`, `oneOf` and
    `allOf` branches, each resolved the same way."""
    reference = schema.get("$ref")
    if reference is not None:
        return _resolved(document, document["components"]["schemas"][reference.rsplit("/", 1)[1]])
    found = [schema]
    for keyword in ("anyOf", "oneOf", "allOf"):
        for branch in schema.get(keyword, []):
            found.extend(_resolved(document, branch))
    return found


def _body_schema(operation: dict[str, Any]) -> dict[str, Any] | None:
    content = operation.get("requestBody", {}).get("content", {})
    for media in ("application/json", "multipart/form-data"):
        if media in content:
            return content[media]["schema"]
    return None


def field_schemas(
    document: dict[str, Any], path: str, method: str, loc: list[str | int]
) -> list[dict[str, Any]] | None:
    """The schemas of the field `loc` names in the operation (`["body", "options", "w0_j"]`,
    `["query", "segments"]`), outermost first, a parameter's own description beside its
    schema; None when `loc` names no field of the operation."""
    operation = document["paths"][path][method.lower()]
    if loc[:1] in (["query"], ["path"]) and len(loc) == 2:
        for parameter in operation.get("parameters", []):
            if [parameter["in"], parameter["name"]] == loc:
                own = {"description": parameter.get("description", "")}
                return [own, parameter["schema"]]
        return None
    schema = _body_schema(operation)
    if loc[:1] != ["body"] or schema is None:
        return None
    chain = [schema]
    for part in loc[1:]:
        key = "items" if isinstance(part, int) else "properties"
        branches = [branch for branch in _resolved(document, chain[-1]) if key in branch]
        if not branches:
            return None
        inner = branches[0][key] if isinstance(part, int) else branches[0][key].get(part)
        if inner is None:
            return None
        chain.append(inner)
    return chain


def states_rule(document: dict[str, Any], schema: dict[str, Any]) -> bool:
    """Whether `schema` (resolved, with its branches) states a rule: a `RULE_KEYWORDS` keyword,
    or a description saying what it refuses (`RULE_WORDS`)."""
    for branch in _resolved(document, schema):
        if RULE_KEYWORDS & set(branch):
            return True
        if any(word in branch.get("description", "") for word in RULE_WORDS):
            return True
    return False


def _unstated_rules(document: dict[str, Any], path: str, method: str, response: Any) -> list[str]:
    """What is wrong with a 422 to a valid request: an `errors[].loc` that names no field of
    the operation, or a field whose schema states no rule (nor does the operation's
    description, naming it in backquotes with its 422); no `errors` at all."""
    problem = response.json()
    issues = problem.get("errors") or []
    if not issues:
        return [f"a 422 that names no field: {problem.get('detail')}"]
    description = document["paths"][path][method.lower()].get("description", "")
    wrong = []
    for issue in issues:
        loc = issue["loc"]
        chain = field_schemas(document, path, method, loc)
        if chain is None:
            wrong.append(f"errors[].loc {loc} names no field of the operation: {issue['msg']}")
            continue
        named = [part for part in loc if isinstance(part, str)][-1]
        stated = states_rule(document, chain[-1]) or (
            isinstance(loc[-1], int) and states_rule(document, chain[-2])
        )
        if not (stated or ("422" in description and f"`{named}`" in description)):
            wrong.append(f"{loc} states no rule in the document: {issue['msg']}")
    return wrong


def _png() -> bytes:
    """A 1×1 grey PNG image."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0)
    pixels = zlib.compress(b"\x00\x80")
    return (
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", pixels) + chunk(b"IEND", b"")
    )


BOTH_BOUNDS = {"max_avg_power_w": 300.0, "target_time_s": 120.0}
PAIR = {"athlete_id": "{athlete_id}", "course_id": "{course_id}"}
"""The seeded athlete on the seeded course, in a request body (`_filled` puts the ids in)."""


@dataclass(frozen=True)
class Rule:
    """A rule the server checks, as the request that breaks it: the operation (its path with
    `{athlete_id}` and `{solve_id}` to fill), what is sent, the `loc` of the refusal, and what
    the document says at that field: `words` in its description, `keywords` with their values
    in its schema."""

    method: str
    path: str
    loc: list[str | int]
    send: dict[str, Any]
    words: tuple[str, ...] = ()
    keywords: dict[str, Any] = field(default_factory=dict)


RULES_THE_SERVER_CHECKS: dict[str, Rule] = {
    "a profile without cp_w and awc_j": Rule(
        "POST", "/athletes", ["body", "profile", "cp_w"],
        {"json": {"name": "Sub 14", "profile": {}}},
        words=("every profile has it",), keywords={"minimum": RANGES["cp_w"][0]},
    ),
    "cp_w cleared": Rule(
        "PATCH", "/athletes/{athlete_id}", ["body", "cp_w"], {"json": {"cp_w": None}},
        words=("null is refused",), keywords={"type": "number"},
    ),
    "an image as a course": Rule(
        "POST", "/courses", ["body", "file"],
        {"files": {"file": ("hill.png", _png(), "image/png")}},
        words=("GPX, TCX, FIT, GeoJSON or CSV", "Any other file (an image"),
    ),
    "an image as a lab test": Rule(
        "POST", "/athletes/{athlete_id}/tests", ["body", "file"],
        {"files": {"file": ("3mt.png", _png(), "image/png")}, "data": {"kind": "3mt"}},
        words=("FIT, TCX, GPX or CSV", "Any other file (an image"),
    ),
    "a power cap and a target time": Rule(
        "POST", "/solves", ["body", "options", "target_time_s"],
        {"json": {**PAIR, "options": BOTH_BOUNDS}},
        words=("with max_avg_power_w as well: give one of them",),
        keywords={"minimum": RANGES["target_time_s"][0]},
    ),
    "a power cap and a target time in a batch": Rule(
        "POST", "/solves/batch", ["body", "options", "target_time_s"],
        {"json": {"pairs": [PAIR], "options": BOTH_BOUNDS}},
        words=("with max_avg_power_w as well: give one of them",),
    ),
    "a wrong current password": Rule(
        "POST", "/users/me/password", ["body", "current_password"],
        {"json": {"current_password": "not the password", "new_password": "a new passphrase"}},
        words=("it must be your current password",),
    ),
    "an invitation to an email that is not an address": Rule(
        "POST", "/athletes/{athlete_id}/invitations", ["body", "email"],
        {"json": {"email": "0000000000"}},
        words=("like name@example.org",), keywords={"pattern": users_service.EMAIL_PATTERN},
    ),
    "the interval tests for an athlete without p_get_w": Rule(
        "GET", "/athletes/{athlete_id}/protocols/interval", ["query", "recovery"],
        {"params": {"format": "fit", "recovery": "0.9get"}},
        words=("0.9get and midway need p_get_w in the athlete's profile", "80w needs none"),
    ),
    "a negative smoothing": Rule(
        "POST", "/courses", ["body", "smoothing_m"],
        {"files": {"file": ("hill.csv", course_csv(COURSE_M), "text/csv")},
         "data": {"smoothing_m": "-1.6e64"}},
        keywords={"minimum": RANGES["smoothing_m"][0], "maximum": RANGES["smoothing_m"][1]},
    ),
    "segments of the default csv plan": Rule(
        "GET", "/solves/{solve_id}/plan", ["query", "segments"], {"params": {"segments": 1}},
        words=("(csv is the default) it is refused",),
    ),
}  # fmt: skip
"""The eleven rules a Schemathesis run found the server checking and the document not
stating, each now stated where its refusal points (`loc`); the same rules, in words, are the
table of docs/api.md's "Rules the OpenAPI document states"."""


def _filled(value: Any, ids: dict[str, Any]) -> Any:
    """`value` with "{athlete_id}"-like strings replaced by the ids."""
    if isinstance(value, dict):
        return {key: _filled(item, ids) for key, item in value.items()}
    if isinstance(value, list):
        return [_filled(item, ids) for item in value]
    if isinstance(value, str) and value.startswith("{") and value.endswith("}"):
        return ids[value[1:-1]]
    return value


@pytest.mark.parametrize("rule", list(RULES_THE_SERVER_CHECKS))
def test_a_rule_the_server_checks_is_stated_where_it_refuses(
    signed_in: dict[str, Any], rule: str
) -> None:
    """Each of `RULES_THE_SERVER_CHECKS`, sent: a 422 whose `errors[0].loc` is the rule's field,
    which the document names and where it states the rule: the rule's words in its
    description, its bounds or pattern in its schema. The athlete is a new one, without the
    p_get_w the generated changes may have given the seeded one."""
    client, headers = signed_in["client"], signed_in["headers"]
    document = client.app.openapi()
    case = RULES_THE_SERVER_CHECKS[rule]
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    )
    ids = {**signed_in["ids"], "athlete_id": _accepted(athlete)["id"]}
    answer = client.request(
        case.method, API + case.path.format(**ids), headers=headers, **_filled(case.send, ids)
    )
    assert answer.status_code == 422, answer.text
    assert answer.json()["errors"][0]["loc"] == case.loc, answer.json()
    template = API + case.path.replace("/interval", "/{name}")
    chain = field_schemas(document, template, case.method, case.loc)
    assert chain is not None, f"{case.loc} is no field of {case.method} {template}"
    assert states_rule(document, chain[-1])
    described = " ".join(
        branch.get("description", "")
        for schema in chain[-2:]
        for branch in _resolved(document, schema)
    )
    for words in case.words:
        assert words in " ".join(described.split()), described
    stated = {
        key: value for branch in _resolved(document, chain[-1]) for key, value in branch.items()
    }
    for keyword, value in case.keywords.items():
        assert stated.get(keyword) == value, (keyword, stated)


def test_the_document_states_the_rules_between_fields(signed_in: dict[str, Any]) -> None:
    """The rules JSON Schema can say about more than one field: a profile needs cp_w and awc_j
    (`required`), may not be null where it has no default (PATCH `mass_kg`: a number only), and
    solve options are `not` a power cap and a target time together; the upload's file part
    lists the media types the service reads (no image among them)."""
    document = signed_in["client"].app.openapi()
    schemas = document["components"]["schemas"]
    profile = schemas["AthleteCreate"]["properties"]["profile"]
    assert profile["required"] == ["cp_w", "awc_j"]
    assert profile["additionalProperties"] is False
    assert schemas["AthleteProfileChanges"]["properties"]["mass_kg"]["type"] == "number"
    assert {"type": "null"} in schemas["AthleteProfileChanges"]["properties"]["p_get_w"]["anyOf"]
    assert schemas["SolveOptions"]["not"] == NOT_BOTH_BOUNDS
    for path in ("/courses", "/athletes/{athlete_id}/tests"):
        body = document["paths"][API + path]["post"]["requestBody"]["content"]
        media = body["multipart/form-data"]["encoding"]["file"]["contentType"].split(", ")
        assert "text/csv" in media and "application/vnd.ant.fit" in media, media
        assert not [kind for kind in media if kind.startswith("image/")], media


@pytest.mark.parametrize(
    ("smoothing_m", "taken"),
    [(0.0, True), (1.0, True), (500.0, True), (-1.6e64, False), (0.5, False), (500.5, False)],
)
def test_the_document_and_the_server_take_the_same_smoothings(
    signed_in: dict[str, Any], smoothing_m: float, taken: bool
) -> None:
    """`smoothing_m` is 0 or 1–500 m (`check_smoothing`: under 1 m is finer than the smoothing
    grid): the document's schema of a new version's smoothing takes what the server takes, and
    refuses what it refuses, ends included."""
    client, headers = signed_in["client"], signed_in["headers"]
    schemas = client.app.openapi()["components"]["schemas"]
    stated = schemas["CourseVersionCreate"]["properties"]["smoothing_m"]
    course_id = signed_in["ids"]["course_id"]
    answer = client.post(
        f"{API}/courses/{course_id}/versions", json={"smoothing_m": smoothing_m}, headers=headers
    )
    assert jsonschema_rs.is_valid(stated, smoothing_m) is taken, stated
    assert answer.status_code == (201 if taken else 422), answer.text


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
