"""Input the service once answered with a 500: ids beyond 64 bits, a path word where an id
goes, the same new file uploaded ten times at once, and a database too busy to write."""

from __future__ import annotations

import sqlite3
import threading
import warnings
from pathlib import Path

import pytest
from fastapi import FastAPI
from sqlalchemy.exc import OperationalError

from pacinglab.api import create_app
from pacinglab.api.params import MAX_ID, MAX_OFFSET
from pacinglab.api.problems import RETRY_AFTER_S, install_problem_handlers
from pacinglab.settings import Settings

from support.api import (
    API,
    SUBJECT_14,
    assert_problem,
    make_person,
    three_minute_test_fit,
    upload_test,
)

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

TOO_LARGE = 2**63  # SQLite's driver raised OverflowError converting it (a 500)
PAST_POSTGRES = 2**31  # PostgreSQL's INTEGER id columns raised "integer out of range" (a 500)
CONCURRENT_UPLOADS = 10


@pytest.mark.parametrize(
    ("path", "loc"),
    [
        (f"/athletes/{TOO_LARGE}", ["path", "athlete_id"]),
        (f"/courses/{TOO_LARGE}", ["path", "course_id"]),
        (f"/tests/{TOO_LARGE}", ["path", "test_id"]),
        (f"/solves/{TOO_LARGE}/plan", ["path", "solve_id"]),
        (f"/solves?athlete_id={TOO_LARGE}", ["query", "athlete_id"]),
        (f"/tests?athlete_id={TOO_LARGE}", ["query", "athlete_id"]),
        (f"/athletes?offset={MAX_OFFSET + 1}", ["query", "offset"]),
        (f"/athletes/{PAST_POSTGRES}", ["path", "athlete_id"]),
        (f"/solves?course_id={PAST_POSTGRES}", ["query", "course_id"]),
        ("/athletes/0", ["path", "athlete_id"]),
    ],
)
def test_an_id_outside_1_to_2_31_minus_1_is_a_422_naming_it(client, path: str, loc: list) -> None:
    coach = make_person(client.app.state.runtime, "coach@example.org")
    problem = assert_problem(client.get(f"{API}{path}", headers=coach.headers), 422)
    assert problem["errors"][0]["loc"] == loc


def test_the_largest_id_is_valid_and_names_no_athlete(client) -> None:
    # on PostgreSQL too, whose INTEGER columns end at 2^31 - 1
    coach = make_person(client.app.state.runtime, "coach@example.org")
    answer = client.get(f"{API}/athletes/{MAX_ID}", headers=coach.headers)
    assert_problem(answer, 404, f"no athlete {MAX_ID}")


def test_a_body_id_beyond_64_bits_is_a_422(client) -> None:
    coach = make_person(client.app.state.runtime, "coach@example.org")
    answer = client.post(
        f"{API}/solves", json={"athlete_id": TOO_LARGE, "course_id": 1}, headers=coach.headers
    )
    problem = assert_problem(answer, 422)
    assert problem["errors"][0]["loc"] == ["body", "athlete_id"]


def test_a_profile_number_too_large_for_a_float_is_a_422_naming_it(client) -> None:
    # 10^400 is a JSON integer Python cannot make a float of: OverflowError in the range check
    coach = make_person(client.app.state.runtime, "coach@example.org")
    body = '{"name": "Big", "profile": {"cp_w": 250, "awc_j": 20000, "mass_kg": 1%s}}' % ("0" * 400)
    answer = client.post(
        f"{API}/athletes",
        content=body,
        headers={**coach.headers, "Content-Type": "application/json"},
    )
    assert_problem(answer, 422, "mass_kg = inf is outside 30–150 kg")


def test_the_document_bounds_every_id(client) -> None:
    """The OpenAPI document says what the service checks: ids from 1 to 2^31 - 1."""
    document = client.get("/openapi.json").json()
    athlete_id = next(
        p for p in document["paths"]["/api/v1/athletes/{athlete_id}"]["get"]["parameters"]
    )
    assert athlete_id["schema"]["minimum"] == 1
    assert athlete_id["schema"]["maximum"] == 2**31 - 1


def test_get_solves_batch_is_405_of_the_batch_route(client) -> None:
    # it was a 422 "solve_id: Input should be a valid integer": /solves/{solve_id} caught it
    coach = make_person(client.app.state.runtime, "coach@example.org")
    answer = client.get(f"{API}/solves/batch", headers=coach.headers)
    assert_problem(answer, 405, "GET is not allowed on /api/v1/solves/batch; it allows POST")
    assert answer.headers["allow"] == "POST"


def test_a_wrong_method_lists_every_method_of_the_path(client) -> None:
    # it listed only the methods of the first route of the path (`Allow: GET`)
    coach = make_person(client.app.state.runtime, "coach@example.org")
    answer = client.put(f"{API}/athletes/1", headers=coach.headers)
    assert_problem(answer, 405)
    assert answer.headers["allow"] == "DELETE, GET, HEAD, PATCH"


def test_ten_concurrent_uploads_of_one_new_file_are_all_stored(
    recorded_client, tmp_path: Path
) -> None:
    client, _ = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=coach.headers
    ).json()
    data = three_minute_test_fit(tmp_path)
    answers: list[int] = []
    start = threading.Barrier(CONCURRENT_UPLOADS)

    def upload(index: int) -> None:
        start.wait()
        answer = upload_test(client, athlete["id"], f"3mt-{index}.fit", data, coach.headers)
        answers.append(answer.status_code)

    threads = [threading.Thread(target=upload, args=(i,)) for i in range(CONCURRENT_UPLOADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert answers == [202] * CONCURRENT_UPLOADS
    tests = client.get(f"{API}/tests", headers=coach.headers).json()
    assert tests["total"] == CONCURRENT_UPLOADS
    assert len({test["id"] for test in tests["items"]}) == CONCURRENT_UPLOADS


def _raising(error: Exception) -> TestClient:
    app = FastAPI()
    install_problem_handlers(app)

    @app.get("/write")
    def write() -> None:
        raise error

    return TestClient(app, raise_server_exceptions=False)


def test_a_locked_database_is_503_with_retry_after() -> None:
    locked = OperationalError(
        "INSERT INTO blobs …", {}, sqlite3.OperationalError("database is locked")
    )
    answer = _raising(locked).get("/write")
    problem = assert_problem(answer, 503, "the database is busy")
    assert problem["type"] == "urn:pacinglab:problem:database-busy"
    assert answer.headers["retry-after"] == str(RETRY_AFTER_S)


def test_another_database_error_stays_a_500() -> None:
    broken = OperationalError("SELECT …", {}, sqlite3.OperationalError("no such table: blobs"))
    answer = _raising(broken).get("/write")
    problem = assert_problem(answer, 500)
    assert problem["type"] == "urn:pacinglab:problem:internal-error"


def test_a_write_behind_another_writer_is_503(tmp_path: Path, monkeypatch) -> None:
    """A real SQLite write lock, held past the busy timeout (0.2 s here, 30 s in service)."""
    monkeypatch.setattr("pacinglab.db.engine.SQLITE_BUSY_TIMEOUT_S", 0.2)
    settings = Settings(env="development", data_dir=tmp_path / "data", workers=1)
    with TestClient(create_app(settings)) as client:
        coach = make_person(client.app.state.runtime, "coach@example.org")
        holder = sqlite3.connect(tmp_path / "data" / "pacinglab.db", isolation_level=None)
        holder.execute("BEGIN IMMEDIATE")
        try:
            answer = client.post(
                f"{API}/athletes", json={"name": "A", "profile": SUBJECT_14}, headers=coach.headers
            )
        finally:
            holder.execute("ROLLBACK")
            holder.close()
        assert_problem(answer, 503, "nothing was changed")
        assert answer.headers["retry-after"] == str(RETRY_AFTER_S)
        # nothing was half-written: the same request now succeeds, and only once
        again = client.post(
            f"{API}/athletes", json={"name": "A", "profile": SUBJECT_14}, headers=coach.headers
        )
        assert again.status_code == 201, again.text
        assert client.get(f"{API}/athletes", headers=coach.headers).json()["total"] == 1
