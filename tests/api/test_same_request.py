"""The same request through `pacinglab solve` and through `POST /solves` is the same problem:
the same finish time, to the last bits of a float."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import SUBJECT_14, make_person, wait_until
from support.writers import write_gpx

API = "/api/v1"
METRES_PER_DEGREE = 111_319.490793  # of latitude, and of longitude on the equator

REQUESTS = [
    # every option that changes the problem, away from its default
    {
        "temperature_c": 31.0, "wind_speed_mps": 4.0, "wind_from_deg": 45.0,
        "max_power_w": 600.0, "wheel_inertia_kg_m2": 0.14, "preset": "default",
        "step_m": 80.0, "v_nodes": 21, "w_nodes": 25, "u_nodes": 25, "v0_mps": 2.0,
        "w0_j": 6_000.0, "from_distance_m": 400.0, "elapsed_s": 45.0, "reserve_j": 1_500.0,
        "insights": True,
    },
    {"trainer": True, "trainer_resistance_n": 20.0, "preset": "paper", "v0_mps": 0.5},
]  # fmt: skip


def bent_course(path: Path) -> Path:
    """2 km on the equator: 1 km east, then 1 km north, over a 12 m hill (a GPX with
    headings, so that the wind counts)."""
    along_m = np.arange(0.0, 2_001.0, 10.0)
    east_m = np.minimum(along_m, 1_000.0)
    north_m = np.maximum(along_m - 1_000.0, 0.0)
    return write_gpx(
        path,
        None,
        None,
        latitude_deg=north_m / METRES_PER_DEGREE,
        longitude_deg=east_m / METRES_PER_DEGREE,
        altitude_m=50.0 + 12.0 * np.sin(np.pi * along_m / 2_000.0),
    )


def flags_of(options: dict) -> list[str]:
    """The `pacinglab solve` flags of API options: the same names, with dashes."""
    flags: list[str] = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        flags += [flag] if value is True else [flag, str(value)]
    return flags


@pytest.mark.parametrize("options", REQUESTS, ids=["every-option", "trainer"])
def test_the_cli_and_the_api_solve_the_same_problem(
    client, runtime: Runtime, cli, tmp_path: Path, options: dict
) -> None:
    course_path = bent_course(tmp_path / "bent.gpx")
    athlete_path = tmp_path / "athlete.json"
    athlete_path.write_text(json.dumps(SUBJECT_14))

    code, out, err = cli(
        "solve", "--course", course_path, "--athlete", athlete_path, *flags_of(options), "--json"
    )
    assert code == 0, err
    by_cli = json.loads(out)

    coach = make_person(runtime, "coach@example.org")
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=coach.headers
    )
    course = client.post(
        f"{API}/courses",
        files={"file": ("bent.gpx", course_path.read_bytes(), "application/gpx+xml")},
        data={"name": "Bent 2 km"},
        headers=coach.headers,
    )
    assert course.status_code == 201, course.text
    asked = client.post(
        f"{API}/solves",
        json={
            "athlete_id": athlete.json()["id"],
            "course_id": course.json()["id"],
            "options": options,
        },
        headers=coach.headers,
    )
    assert asked.status_code == 202, asked.text
    done = wait_until(client, asked.headers["location"], coach.headers)
    assert done["status"] == "done", done["error"]
    by_api = done["result"]

    assert by_api["total_time_s"] == pytest.approx(by_cli["total_time_s"], abs=1e-9)
    # the same options as validated, and the same course as the solver saw it
    assert by_api["provenance"]["options"] == by_cli["provenance"]["options"]
    assert by_api["provenance"]["course"]["sha256"] == by_cli["provenance"]["course"]["sha256"]
    assert by_api["start"] == by_cli["start"]
    assert by_api.get("insights") == by_cli.get("insights")
    if options.get("insights"):  # from the re-plan point, then every whole km
        assert by_api["insights"]["km_start_m"] == [400.0, 1000.0]
    # the wind was felt: the course has headings
    assert not any("wind was left out" in note for note in by_api["notes"])
