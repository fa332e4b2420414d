"""`GET /solves/{id}/plan` rides the plan on the problem the solve solved — the hairpin's corner
cap included — and names the plan as the coach named the course, in every format.

The reason the numbers are right: the stored solve's plan, ridden on its problem, cannot finish
earlier than the solve by more than the `default` preset's accuracy (0.2 %); the same plan built
in-process from the same request (`SolveRequest.problem`) gives the same finish to the second.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest
from garmin_fit_sdk import Decoder, Stream

from pacinglab.jobs.runtime import Runtime
from pacinglab.plans import segment_solution
from pacinglab.solver.result import PacingSolution
from pacinglab.solves import service as solves_service

from support.api import SUBJECT_14, make_person, wait_until
from support.descents import ACCURACY, write_hairpin

API = "/api/v1"
NAME = "TdF24 s7 ITT"


@pytest.fixture
def solved(client, runtime: Runtime, tmp_path):
    headers = make_person(runtime, "coach@example.org").headers
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    path = write_hairpin(tmp_path / "hairpin-export-2024.geojson")
    course = client.post(
        f"{API}/courses",
        files={"file": (path.name, path.read_bytes(), "application/geo+json")},
        data={"name": NAME},
        headers=headers,
    )
    assert course.status_code == 201, course.text
    queued = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete["id"], "course_id": course.json()["id"]},
        headers=headers,
    )
    done = wait_until(client, queued.headers["location"], headers)
    assert done["status"] == "done", done["error"]
    return headers, done


def test_the_downloaded_plan_is_ridden_on_the_solved_problem(client, solved, runtime: Runtime):
    headers, solve = solved
    assert solve["result"]["speed_limits"]["binding"], "the hairpin's cap must bind"
    answer = client.get(f"{API}/solves/{solve['id']}/plan?format=segments-json", headers=headers)
    assert answer.status_code == 200, answer.text
    document = answer.json()
    total_s = solve["result"]["total_time_s"]
    assert document["solution_time_s"] == total_s
    assert document["cost"]["cost_percent"] >= -100.0 * ACCURACY
    with runtime.session_factory() as session:
        request = solves_service.request_of(db_session=session, solve_id=solve["id"])
    solution = PacingSolution.from_dict(solve["result"], source="the solve")
    again = segment_solution(solution, request.problem)
    assert document["total_time_s"] == pytest.approx(again.total_time_s, abs=0.05)
    assert document["finish"] == again.finish_statement()


def test_every_plan_file_carries_the_name_the_coach_gave(client, solved):
    headers, solve = solved
    url = f"{API}/solves/{solve['id']}/plan"
    assert client.get(f"{url}?format=segments-json", headers=headers).json()["name"] == NAME
    zwo = ET.fromstring(client.get(f"{url}?format=zwo", headers=headers).content)
    assert zwo.findtext("name") == NAME and zwo.findtext("description").startswith(NAME)
    assert f"<h1>Sub 14 · {NAME}</h1>" in client.get(f"{url}?format=html", headers=headers).text
    assert f"FILE NAME = {NAME}" in client.get(f"{url}?format=erg", headers=headers).text
    ns = {"g": "http://www.topografix.com/GPX/1/1"}
    gpx = ET.fromstring(client.get(f"{url}?format=gpx", headers=headers).content)
    assert gpx.findtext("g:metadata/g:name", namespaces=ns) == NAME
    for fmt, message, field in (
        ("fit", "workout_mesgs", "wkt_name"),
        ("fitcourse", "course_mesgs", "name"),
    ):
        data = client.get(f"{url}?format={fmt}", headers=headers).content
        messages, errors = Decoder(Stream.from_byte_array(bytearray(data))).read()
        assert errors == [] and messages[message][0][field] == NAME, fmt
    assert solve["result"]["provenance"]["course"]["name"] == NAME
