"""The whole path through HTTP: an athlete, a 3MT fitted in the background and applied, a
course, an optimal solve and its plan, a batch, and a recorded ride against the plan."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest

from pacinglab.jobs.runtime import Runtime
from pacinglab.solves.exports import PLAN_COLUMNS

from support.api import (
    CP_W,
    SUBJECT_14,
    course_csv,
    make_person,
    ride_csv,
    three_minute_test_fit,
    wait_until,
)

CP_TOLERANCE_W = 1.5  # the fit's CP SE is 0.11 W per W of noise (tests/support/synthetic.py)
API = "/api/v1"


def test_from_a_3mt_to_a_pacing_plan(client, runtime: Runtime, tmp_path: Path) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    profile = {k: v for k, v in SUBJECT_14.items() if k not in ("cp_w", "awc_j", "alpha_per_s")}
    created = client.post(
        f"{API}/athletes",
        json={"name": "Sub 14", "profile": {**profile, "cp_w": 230.0, "awc_j": 10_000.0}},
        headers=headers,
    )
    assert created.status_code == 201, created.text
    athlete = created.json()
    assert athlete["profile"]["cp_w"] == 230.0
    assert created.headers["location"] == f"{API}/athletes/{athlete['id']}"

    # the 3MT: accepted at once, fitted in the background
    upload = client.post(
        f"{API}/athletes/{athlete['id']}/tests",
        files={"file": ("3mt.fit", three_minute_test_fit(tmp_path), "application/octet-stream")},
        data={"kind": "3mt"},
        headers=headers,
    )
    assert upload.status_code == 202, upload.text
    assert upload.json()["status"] in ("queued", "running", "done")
    assert upload.headers["location"] == f"{API}/tests/{upload.json()['id']}"
    test = wait_until(client, upload.headers["location"], headers)
    assert test["status"] == "done", test["error"]
    fit = test["fit"]
    # the values applying it gives the profile, each with its standard error beside it
    assert set(fit) == {"cp_w", "awc_j", "alpha_per_s", "cp_se_w", "awc_se_j", "alpha_se_per_s"}
    assert fit["cp_se_w"] == test["result"]["fit"]["cp_se_w"] > 0.0
    assert fit["cp_w"] == test["result"]["fit"]["cp_w"]
    # the synthetic test is generated from CP = 242 W (Table II, subject 14)
    assert fit["cp_w"] == pytest.approx(CP_W, abs=CP_TOLERANCE_W)
    assert test["quality"]["r_squared"] > 0.9
    assert isinstance(test["warnings"], list)

    applied = client.post(f"{API}/tests/{test['id']}/apply", headers=headers)
    assert applied.status_code == 200, applied.text
    read = client.get(f"{API}/athletes/{athlete['id']}", headers=headers).json()
    assert read["profile"]["cp_w"] == pytest.approx(fit["cp_w"])
    assert read["profile"]["awc_j"] == pytest.approx(fit["awc_j"])
    history = client.get(f"{API}/athletes/{athlete['id']}/history?key=cp_w", headers=headers)
    entries = history.json()["items"]
    # newest first: the fit, then the value given at creation
    assert [(e["source"], e["value"]) for e in entries] == [
        ("lab_test", pytest.approx(fit["cp_w"])),
        ("manual", 230.0),
    ]
    assert entries[0]["lab_test_id"] == test["id"]

    # a 2 km course
    course = client.post(
        f"{API}/courses",
        files={"file": ("hill.csv", course_csv(), "text/csv")},
        data={"name": "Hill 2 km"},
        headers=headers,
    )
    assert course.status_code == 201, course.text
    assert course.headers["location"] == f"{API}/courses/{course.json()['id']}"
    assert course.json()["name"] == "Hill 2 km"
    assert course.json()["length_m"] == pytest.approx(2_000.0)
    detail = client.get(f"{API}/courses/{course.json()['id']}", headers=headers).json()
    assert detail["distance_m"][0] == 0.0 and detail["distance_m"][-1] == pytest.approx(2_000.0)
    assert len(detail["elevation_m"]) == len(detail["distance_m"]) == detail["points"]
    # one 10 m hill: 10 m of climbing, and the grades of a sine of 10 m over 2 km
    assert detail["climbing_m"] == pytest.approx(10.0, abs=0.5)
    assert 0.0 < detail["max_grade"] < 0.02 and -0.02 < detail["min_grade"] < 0.0
    assert {"raw_climbing_m", "repairs"} <= set(detail)

    # the optimal solve, computed by the job queue
    solve = client.post(
        f"{API}/solves",
        json={
            "athlete_id": athlete["id"],
            "course_id": course.json()["id"],
            "options": {"preset": "default", "v0_mps": 1.0},
        },
        headers=headers,
    )
    assert solve.status_code == 202, solve.text
    assert solve.json()["status"] in ("queued", "running", "done")
    assert solve.headers["location"] == f"{API}/solves/{solve.json()['id']}"
    done = wait_until(client, solve.headers["location"], headers)
    assert done["status"] == "done", done["error"]
    assert done["progress"] == 1.0
    result = done["result"]
    # 2 km at a CP of 242 W and AWC of 7.8 kJ: between 150 s (48 km/h) and 300 s (24 km/h)
    assert 150.0 < result["total_time_s"] < 300.0
    steps = len(result["power_w"])
    assert len(result["distance_m"]) == steps + 1

    plan = client.get(f"{API}/solves/{done['id']}/plan?format=csv", headers=headers)
    assert plan.status_code == 200
    assert plan.headers["content-type"].startswith("text/csv")
    assert plan.headers["content-disposition"].startswith("attachment")
    lines = plan.text.splitlines()
    assert lines[0] == "distance_m,power_w,speed_mps,time_s,w_j,mode"
    rows = list(csv.DictReader(io.StringIO(plan.text)))
    assert len(rows) == steps
    # row i: the start of step i, its power, the state at its start
    assert float(rows[0]["distance_m"]) == pytest.approx(result["distance_m"][0], abs=0.05)
    assert float(rows[-1]["distance_m"]) == pytest.approx(result["distance_m"][-2], abs=0.05)
    # powers rounded down to 0.1 W, toward feasibility (docs/solver.md)
    assert result["power_w"][1] - 0.1 < float(rows[1]["power_w"]) <= result["power_w"][1]
    assert float(rows[-1]["time_s"]) == pytest.approx(result["time_s"][-2], abs=0.005)
    assert [r["mode"] for r in rows] == result["mode"]
    as_json = client.get(f"{API}/solves/{done['id']}/plan?format=json", headers=headers).json()
    assert len(as_json["steps"]) == steps and set(as_json["steps"][0]) == set(PLAN_COLUMNS)

    # a recorded ride of the course against the plan
    ride = client.post(
        f"{API}/athletes/{athlete['id']}/tests",
        files={"file": ("ride.csv", ride_csv(tmp_path), "text/csv")},
        data={"kind": "ride"},
        headers=headers,
    )
    assert ride.status_code == 202, ride.text
    comparison = client.get(
        f"{API}/solves/{done['id']}/compare?ride_test_id={ride.json()['id']}", headers=headers
    )
    assert comparison.status_code == 200, comparison.text
    compared = comparison.json()
    # the ride takes 200 s at 10 m/s; the kilometres' time lost adds up to the difference
    assert compared["other_time_s"] == pytest.approx(200.0, abs=1.0)
    assert compared["time_difference_s"] == pytest.approx(200.0 - result["total_time_s"], abs=1.0)
    assert sum(compared["time_lost_per_km_s"]) == pytest.approx(compared["time_difference_s"])
    assert len(compared["kms"]) == 2
    # and against each segment of the plan as downloaded: 250 W throughout, 10 m/s, so each
    # segment's ridden power is 250 W and its time its length over 10 m/s; the planned times
    # add up to the plan's predicted time
    plan = client.get(
        f"{API}/solves/{done['id']}/plan?format=segments-json", headers=headers
    ).json()
    splits = compared["segments"]
    assert [(s["start_m"], s["end_m"], s["target_w"]) for s in splits] == [
        (s["start_m"], s["end_m"], s["power_w"]) for s in plan["segments"]
    ]
    for split in splits:
        assert split["ridden_power_w"] == pytest.approx(250.0, abs=0.5)
        length_m = split["end_m"] - split["start_m"]
        assert split["ridden_time_s"] == pytest.approx(length_m / 10.0, abs=0.2)
        assert split["time_lost_s"] == pytest.approx(
            split["ridden_time_s"] - split["planned_time_s"]
        )
    assert sum(s["planned_time_s"] for s in splits) == pytest.approx(plan["total_time_s"])
    assert sum(s["ridden_time_s"] for s in splits) == pytest.approx(compared["other_time_s"])
    two = client.get(
        f"{API}/solves/{done['id']}/compare?ride_test_id={ride.json()['id']}&segments=2",
        headers=headers,
    )
    assert two.status_code == 200, two.text
    assert 1 <= len(two.json()["segments"]) <= 2

    # a ride of 4 km is not a ride of this course; a 3MT is not a ride at all
    long_ride = client.post(
        f"{API}/athletes/{athlete['id']}/tests",
        files={"file": ("ride.csv", ride_csv(tmp_path, 4_000.0), "text/csv")},
        data={"kind": "ride"},
        headers=headers,
    )
    for test_id, words in ((long_ride.json()["id"], "not a ride of course"), (test["id"], "3mt")):
        refused = client.get(
            f"{API}/solves/{done['id']}/compare?ride_test_id={test_id}", headers=headers
        )
        assert refused.status_code == 422
        assert refused.headers["content-type"] == "application/problem+json"
        assert words in refused.json()["detail"]

    # a batch of two solves, one batch_id
    second = client.post(
        f"{API}/athletes",
        json={"name": "Sub 14 again", "profile": SUBJECT_14},
        headers=headers,
    ).json()
    batch = client.post(
        f"{API}/solves/batch",
        json={
            "pairs": [
                {"athlete_id": athlete["id"], "course_id": course.json()["id"]},
                {"athlete_id": second["id"], "course_id": course.json()["id"]},
            ],
            "options": {"preset": "default"},
        },
        headers=headers,
    )
    assert batch.status_code == 202, batch.text
    batch_id = batch.json()["batch_id"]
    assert [s["batch_id"] for s in batch.json()["solves"]] == [batch_id, batch_id]
    listed = client.get(f"{API}/solves?batch_id={batch_id}", headers=headers).json()
    assert listed["total"] == 2
    for item in batch.json()["solves"]:
        finished = wait_until(client, f"{API}/solves/{item['id']}", headers)
        assert finished["status"] == "done", finished["error"]
    # the same athlete, course and options give the same plan as the first solve
    again = client.get(f"{API}/solves/{batch.json()['solves'][0]['id']}", headers=headers)
    assert again.json()["result"]["total_time_s"] == pytest.approx(result["total_time_s"], rel=0.05)
