"""A done solve lists the formats its plan downloads in, and puts the optimal plan beside the
best constant power and a self-paced ride (`GET /solves/{id}/strategies`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import SUBJECT_14, course_csv, make_person, ride_csv, wait_until

API = "/api/v1"


def _athlete_and_course(client, headers: dict) -> tuple[dict, dict]:
    """Table II subject 14 and the 2 km hill, added by the coach of `headers`."""
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    course = client.post(
        f"{API}/courses",
        files={"file": ("hill.csv", course_csv(), "text/csv")},
        data={"name": "Hill 2 km"},
        headers=headers,
    ).json()
    return athlete, course


def test_a_solve_beside_the_best_constant_power_and_a_ride(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    headers = make_person(runtime, "coach@example.org").headers
    athlete, course = _athlete_and_course(client, headers)
    solve = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete["id"], "course_id": course["id"]},
        headers=headers,
    )
    queued = solve.json()
    assert queued["plan_formats"][:3] == [
        {
            "format": "csv",
            "media_type": "text/csv",
            "label": "CSV",
            "needs_positions": False,
            "devices": "pacinglab simulate --plan; a spreadsheet",
        },
        {
            "format": "json",
            "media_type": "application/json",
            "label": "JSON",
            "needs_positions": False,
            "devices": "your own scripts",
        },
        {
            "format": "segments-csv",
            "media_type": "text/csv",
            "label": "Segments CSV",
            "needs_positions": False,
            "devices": "a spreadsheet; pacinglab simulate --plan",
        },
    ]
    # the route's formats, which a course without positions cannot give
    assert [f["format"] for f in queued["plan_formats"] if f["needs_positions"]] == [
        "fitcourse",
        "gpx",
    ]
    assert len(queued["plan_formats"]) == 12  # tests/api/test_plan_downloads.py reads each
    early = client.get(f"{API}/solves/{queued['id']}/strategies", headers=headers)
    assert early.status_code in (200, 409)  # 409 while it runs
    done = wait_until(client, solve.headers["location"], headers)
    assert done["status"] == "done", done["error"]
    for entry in done["plan_formats"]:
        if entry["needs_positions"]:
            plan = client.get(
                f"{API}/solves/{done['id']}/plan?format={entry['format']}", headers=headers
            )
            assert plan.status_code == 422 and "no positions" in plan.json()["detail"]
            continue  # the route: this course has no positions
        plan = client.get(
            f"{API}/solves/{done['id']}/plan?format={entry['format']}", headers=headers
        )
        assert plan.status_code == 200
        assert plan.headers["content-type"].startswith(entry["media_type"])

    ride = client.post(
        f"{API}/athletes/{athlete['id']}/tests",
        files={"file": ("ride.csv", ride_csv(tmp_path), "text/csv")},
        data={"kind": "ride"},
        headers=headers,
    ).json()
    answer = client.get(
        f"{API}/solves/{done['id']}/strategies?ride_test_id={ride['id']}", headers=headers
    )
    assert answer.status_code == 200, answer.text
    document = answer.json()
    by_name = {entry["name"]: entry for entry in document["strategies"]}
    assert list(by_name) == ["optimal", "constant-power", "self-paced"]
    optimal, constant, ridden = by_name.values()
    assert optimal["total_time_s"] == pytest.approx(done["result"]["total_time_s"])
    # the optimal plan is the fastest: no constant power beats it (within the DP's grid error)
    assert constant["total_time_s"] >= optimal["total_time_s"] - 1.0
    # one power throughout: its normalised power is its average power; above CP (242 W) on a
    # 2 km course, it ends with what is left of the 7841 J tank
    assert constant["normalised_power_w"] == pytest.approx(constant["average_power_w"], abs=0.5)
    assert constant["average_power_w"] > 242.0
    assert 0.0 <= constant["w_finish_j"] < 7841.0
    # the ride: 250 W for 200 s (tests/support/api.py ride_csv)
    assert ridden["total_time_s"] == pytest.approx(200.0, abs=1.0)
    assert ridden["average_power_w"] == pytest.approx(250.0, abs=0.5)
    assert len(ridden["power_w"]) == len(ridden["distance_m"]) - 1
    # speed and W' along the course, one value per point: the ride's steady 10 m/s, and the
    # tank drained by (250 − 242) W × 200 s = 1600 J above CP (Eq. 10), nothing below zero
    assert len(ridden["speed_mps"]) == len(ridden["w_j"]) == len(ridden["distance_m"])
    assert ridden["speed_mps"][len(ridden["speed_mps"]) // 2] == pytest.approx(10.0, abs=0.01)
    assert ridden["w_j"][-1] == ridden["w_finish_j"] == pytest.approx(7841.0 - 1600.0, abs=20.0)
    assert ridden["warnings"] == [] and constant["warnings"] == []
    assert len(constant["speed_mps"]) == len(constant["w_j"]) == len(constant["distance_m"])
    assert constant["w_j"][-1] == constant["w_finish_j"]
    # 2 km: a row at 1 km and one at the finish, the finish row at the optimal finish time
    splits = document["km_splits"]
    assert [round(row["distance_m"]) for row in splits] == [1000, 2000]
    assert splits[-1]["time_s"] == pytest.approx(done["result"]["time_s"][-1])
    assert document["notes"] == []

    # 400 W for 200 s drains (400 − 242) W × 200 s = 31.6 kJ from a 7.8 kJ tank: the ride
    # finishes near −23.8 kJ, harder than the profile allows, and says so
    hard = client.post(
        f"{API}/athletes/{athlete['id']}/tests",
        files={"file": ("hard.csv", ride_csv(tmp_path, power_w=400.0), "text/csv")},
        data={"kind": "ride"},
        headers=headers,
    ).json()
    hard_document = client.get(
        f"{API}/solves/{done['id']}/strategies?ride_test_id={hard['id']}", headers=headers
    ).json()
    too_hard = hard_document["strategies"][-1]
    assert too_hard["w_finish_j"] == pytest.approx(7841.0 - 158.0 * 200.0, abs=200.0)
    assert len(too_hard["warnings"]) == 1
    assert "W' balance finishes at -23." in too_hard["warnings"][0]
    assert "CP or AWC is likely set too low" in too_hard["warnings"][0]

    three_mt = client.get(
        f"{API}/solves/{done['id']}/strategies?ride_test_id=999999", headers=headers
    )
    assert three_mt.status_code == 404


def test_a_plan_held_to_a_target_is_set_beside_a_constant_power_held_to_it_too(
    client, runtime: Runtime
) -> None:
    """A least-work plan within a target time is compared with the least constant power that
    finishes within it, not with the fastest constant power (which would "beat" it by minutes):
    both finish by the target, and the constant power does more work."""
    headers = make_person(runtime, "coach@example.org").headers
    athlete, course = _athlete_and_course(client, headers)
    ids = {"athlete_id": athlete["id"], "course_id": course["id"]}
    fastest = client.post(f"{API}/solves", json=ids, headers=headers)
    fastest = wait_until(client, fastest.headers["location"], headers)
    target_s = round(fastest["result"]["total_time_s"] + 40.0)
    held = client.post(
        f"{API}/solves", json={**ids, "options": {"target_time_s": target_s}}, headers=headers
    )
    held = wait_until(client, held.headers["location"], headers)
    assert held["status"] == "done", held["error"]
    document = client.get(f"{API}/solves/{held['id']}/strategies", headers=headers).json()
    optimal, constant = document["strategies"]
    assert optimal["label"].startswith("Optimal within ")
    assert constant["label"].startswith("Constant power within the target (")
    assert optimal["total_time_s"] <= target_s + 0.5 and constant["total_time_s"] <= target_s
    assert constant["total_time_s"] > target_s - 1.0  # the least power that makes it
    assert constant["average_power_w"] > optimal["average_power_w"] - 1.0


def test_the_best_constant_power_is_found_once_and_kept(client, runtime: Runtime, monkeypatch):
    """Found when the solve's job ends and stored with it: reading the strategies searches for
    nothing (the search's count stays), and gives what a search now would. A solve stored
    before (no stored power) finds it on its first read, keeps it, and reads alike again."""
    from pacinglab.solver import baselines
    from pacinglab.solves.models import Solve

    searches = []
    search = baselines.constant_power_within

    def counted(*args, **kwargs):
        searches.append(1)
        return search(*args, **kwargs)

    monkeypatch.setattr(baselines, "constant_power_within", counted)
    headers = make_person(runtime, "coach@example.org").headers
    athlete, course = _athlete_and_course(client, headers)
    queued = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete["id"], "course_id": course["id"]},
        headers=headers,
    ).json()
    assert wait_until(client, f"{API}/solves/{queued['id']}", headers)["status"] == "done"
    assert len(searches) == 1  # the job's
    with runtime.session_factory() as db_session:
        stored = db_session.get(Solve, queued["id"]).constant_power
    assert stored["limited_by"] in baselines.LIMITS and stored["power_w"] > 0.0
    url = f"{API}/solves/{queued['id']}/strategies"
    first = client.get(url, headers=headers).json()
    again = client.get(url, headers=headers).json()
    assert len(searches) == 1 and first == again
    constant = first["strategies"][1]
    assert constant["name"] == "constant-power"
    assert constant["average_power_w"] == pytest.approx(stored["power_w"], abs=0.5)
    # as stored before: none kept; the first read searches once and keeps what it found
    with runtime.session_factory() as db_session:
        db_session.get(Solve, queued["id"]).constant_power = None
        db_session.commit()
    assert client.get(url, headers=headers).json() == first
    assert client.get(url, headers=headers).json() == first
    assert len(searches) == 2
    with runtime.session_factory() as db_session:
        assert db_session.get(Solve, queued["id"]).constant_power == stored
