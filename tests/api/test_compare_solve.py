"""`GET /solves/{id}/compare-solve?other_id=`: two solves of one course side by side, the
kilometres adding up to the difference of the two finishes each solve reports."""

from __future__ import annotations

import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import API, add_athlete, add_course, make_person, solve_done


def test_two_athletes_on_one_course_side_by_side(client, runtime: Runtime) -> None:
    """Sub 14 and the same athlete with CP 30 W higher on the 2 km hill: the stronger plan
    is faster, the per-km time lost adds up to the difference of the finishes the solves
    report (exactly: the gaps at the km marks are differenced), and each solve is named with
    its athlete and finish. The solve itself, a solve of another course, and a solve another
    coach cannot see are refused, at `other_id` or as not found."""
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    first = add_athlete(client, coach)
    stronger = add_athlete(client, coach, cp_w=272.0)
    client.patch(f"{API}/athletes/{stronger}", json={"name": "Sub 14 +30 W"}, headers=headers)
    course_id = add_course(client, coach)
    a = solve_done(client, coach, first, course_id, {"preset": "paper"})
    b = solve_done(client, coach, stronger, course_id, {"preset": "paper"})

    answer = client.get(f"{API}/solves/{a['id']}/compare-solve?other_id={b['id']}", headers=headers)
    assert answer.status_code == 200, answer.text
    document = answer.json()
    finish_a, finish_b = a["result"]["total_time_s"], b["result"]["total_time_s"]
    assert finish_b < finish_a
    assert document["reference_time_s"] == pytest.approx(finish_a, rel=1e-12)
    assert document["other_time_s"] == pytest.approx(finish_b, rel=1e-12)
    assert document["time_difference_s"] == pytest.approx(finish_b - finish_a, rel=1e-9)
    assert sum(document["time_lost_per_km_s"]) == pytest.approx(finish_b - finish_a, abs=1e-6)
    assert len(document["time_lost_per_km_s"]) == 2  # a 2 km course
    assert document["labels"] == [f"plan of solve {a['id']}", f"plan of solve {b['id']}"]
    names = {s["id"]: s["athlete_name"] for s in document["solves"]}
    assert [s["id"] for s in document["solves"]] == [a["id"], b["id"]]
    assert names[a["id"]] == "Sub 14"
    assert [s["total_time_s"] for s in document["solves"]] == [finish_a, finish_b]
    grid = document["grid"]
    assert len(grid["reference_time_s"]) == len(grid["other_time_s"]) == len(grid["distance_m"])

    itself = client.get(f"{API}/solves/{a['id']}/compare-solve?other_id={a['id']}", headers=headers)
    assert itself.status_code == 422
    assert itself.json()["errors"][0]["loc"] == ["query", "other_id"]

    other_course = client.post(
        f"{API}/courses/{course_id}/versions", json={"smoothing_m": 0}, headers=headers
    )
    assert other_course.status_code == 201, other_course.text
    c = solve_done(client, coach, first, other_course.json()["id"], {"preset": "paper"})
    refused = client.get(
        f"{API}/solves/{a['id']}/compare-solve?other_id={c['id']}", headers=headers
    )
    assert refused.status_code == 422, refused.text
    assert "compare two solves of one course" in refused.json()["detail"]

    stranger = make_person(runtime, "other@example.org")
    hidden = client.get(
        f"{API}/solves/{a['id']}/compare-solve?other_id={b['id']}", headers=stranger.headers
    )
    assert hidden.status_code == 404
