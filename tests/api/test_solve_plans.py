"""Solves through HTTP from a standing start, and plans downloaded as CSV that the simulator
rides within the power limit with W' ≥ 0 (`pacinglab simulate --plan`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings

from support.api import SUBJECT_14, course_csv, make_person, wait_until

API = "/api/v1"
TDF_COURSES = (
    "tdf2022_stage20_ITT_Lacapelle-Marival_Rocamadour.geojson",
    "tdf2023_stage16_ITT_Passy_Combloux.geojson",
    "tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin.geojson",
    "tdf2024_stage21_ITT_Monaco_Nice.geojson",
)


@pytest.fixture
def settings(settings: Settings) -> Settings:
    """The tests' service with room for the Tour de France courses (up to about 2 MB)."""
    return settings.model_copy(update={"max_upload_bytes": 10_000_000})


def _athlete(client, headers) -> int:
    created = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    )
    assert created.status_code == 201, created.text
    return created.json()["id"]


def _course(client, headers, name: str, content: bytes, media_type: str) -> int:
    created = client.post(
        f"{API}/courses", files={"file": (name, content, media_type)}, data={"name": name},
        headers=headers,
    )  # fmt: skip
    assert created.status_code == 201, created.text
    return created.json()["id"]


def test_a_standing_start_solves_through_the_api(client, runtime: Runtime) -> None:
    headers = make_person(runtime, "coach@example.org").headers
    athlete_id = _athlete(client, headers)
    course_id = _course(client, headers, "hill.csv", course_csv(), "text/csv")
    body = {"athlete_id": athlete_id, "course_id": course_id, "options": {"v0_mps": 0.1}}
    queued = client.post(f"{API}/solves", json=body, headers=headers)
    assert queued.status_code == 202, queued.text
    done = wait_until(client, queued.headers["location"], headers)
    assert done["status"] == "done", done["error"]
    assert done["result"]["start"]["v_mps"] == 0.1
    assert done["result"]["speed_mps"][0] == 0.1
    # 0 m/s is not a start the distance-domain model can take: refused before any job
    body["options"] = {"v0_mps": 0.0}
    refused = client.post(f"{API}/solves", json=body, headers=headers)
    assert refused.status_code == 422, refused.text


def test_the_tdf_plans_as_downloaded_are_rideable(
    client, runtime: Runtime, shared_data: Path, tmp_path: Path, cli
) -> None:
    headers = make_person(runtime, "coach@example.org").headers
    athlete_id = _athlete(client, headers)
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps(SUBJECT_14))
    for name in TDF_COURSES:
        path = shared_data / "courses" / name
        course_id = _course(client, headers, name, path.read_bytes(), "application/geo+json")
        body = {"athlete_id": athlete_id, "course_id": course_id}
        queued = client.post(f"{API}/solves", json=body, headers=headers)
        assert queued.status_code == 202, queued.text
        done = wait_until(client, queued.headers["location"], headers)
        assert done["status"] == "done", done["error"]
        plan = client.get(f"{API}/solves/{done['id']}/plan?format=csv", headers=headers)
        assert plan.status_code == 200
        plan_path = tmp_path / f"{name}.csv"
        plan_path.write_text(plan.text)
        code, out, err = cli(
            "simulate", "--course", path, "--athlete", athlete, "--plan", plan_path, "--json"
        )
        assert code == 0, err
        ride = json.loads(out)
        assert ride["violations"] == [] and ride["limited"] == [], name
        assert ride["min_w_j"] >= 0.0, name
        # the plan as written (powers rounded down) is ridden within 0.05 % of the solve
        assert abs(ride["total_time_s"] / done["result"]["total_time_s"] - 1.0) < 5e-4, name
        _check_default_plan_as_downloaded(client, headers, done, path, athlete, tmp_path, cli)


def _check_default_plan_as_downloaded(client, headers, done, path, athlete, tmp_path, cli):
    """The default segmented plan, downloaded as its segments CSV and ridden by `pacinglab
    simulate --plan --ignore-power-limit` from the solve's start (speed, W', corner grip):
    rider-sized (no segment under 30 s but the start, at most one per whole 1.6 km), never
    over CP + alpha·w, W' ≥ 0, and within 0.5 % of the solve's time (item 1's limits)."""
    import csv
    import io
    import itertools

    segments = client.get(f"{API}/solves/{done['id']}/plan?format=segments-csv", headers=headers)
    assert segments.status_code == 200 and segments.headers["PacingLab-Plan"] == "default"
    rows = list(csv.DictReader(io.StringIO(segments.text)))
    length_m = float(rows[-1]["end_m"])
    assert len(rows) <= max(2, int(length_m // 1600.0)), path.name
    times = [0.0] + [float(row["end_time_s"]) for row in rows]
    assert min(b - a for a, b in itertools.pairwise(times[1:])) >= 30.0, path.name
    plan_path = tmp_path / f"{path.stem}-segments.csv"
    plan_path.write_text(segments.text)
    start = done["result"]["start"]
    grip = done["result"]["speed_limits"]["lateral_accel_mps2"]
    code, out, err = cli(
        "simulate", "--course", path, "--athlete", athlete, "--plan", plan_path,
        "--ignore-power-limit", "--v0-mps", start["v_mps"], "--w0-j", start["w_j"],
        "--lateral-accel-mps2", grip, "--json",
    )  # fmt: skip
    assert code == 0, err
    ride = json.loads(out)
    assert ride["finished"] and ride["violations"] == [], path.name
    assert ride["min_w_j"] >= 0.0, path.name
    assert ride["total_time_s"] / done["result"]["total_time_s"] - 1.0 <= 0.005, path.name
