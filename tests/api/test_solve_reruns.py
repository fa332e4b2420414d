"""Reruns: `POST /solves/{id}/rerun` solves a done solve's recorded request again with today's
solver and the athlete's current profile, always running the DP, and
`GET /solves/{id}/changes` sets the two side by side."""

from __future__ import annotations

from support.api import (
    SUBJECT_14,
    add_athlete,
    add_course,
    count_solve_runs,
    invite_person,
    make_person,
    wait_until,
)

API = "/api/v1"
COARSE = {"preset": "paper", "temperature_c": 25.0}
RAISED_CP_W = 262.0


def test_a_rerun_solves_again_with_the_current_profile(client, runtime, monkeypatch) -> None:
    runs = count_solve_runs(monkeypatch)
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    asked = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "options": COARSE},
        headers=coach.headers,
    ).json()
    original = wait_until(client, f"{API}/solves/{asked['id']}", coach.headers)
    assert original["status"] == "done" and original["rerun_of_solve_id"] is None

    # nothing changed: the rerun still runs the DP (no copy), and finds the same finish time
    same = client.post(f"{API}/solves/{original['id']}/rerun", headers=coach.headers)
    assert same.status_code == 202, same.text
    assert same.headers["location"].endswith(f"/solves/{same.json()['id']}")
    assert same.json()["rerun_of_solve_id"] == original["id"]
    same_done = wait_until(client, f"{API}/solves/{same.json()['id']}", coach.headers)
    assert same_done["reused_from_solve_id"] is None
    assert same_done["total_time_s"] == original["total_time_s"]  # the same problem, same DP
    assert runs == [original["id"], same_done["id"]]
    unchanged = client.get(f"{API}/solves/{same_done['id']}/changes", headers=coach.headers)
    assert unchanged.status_code == 200, unchanged.text
    assert unchanged.json()["profile_changes"] == []
    assert unchanged.json()["difference_s"] == 0.0
    assert unchanged.json()["solver_version_changed"] is False

    # a higher CP: the old plan stays feasible (less W' drawn at every power), so the new
    # optimum is no slower; on this hill it is strictly faster
    patched = client.patch(
        f"{API}/athletes/{athlete_id}", json={"cp_w": RAISED_CP_W}, headers=coach.headers
    )
    assert patched.status_code == 200, patched.text
    again = client.post(f"{API}/solves/{original['id']}/rerun", headers=coach.headers).json()
    rerun = wait_until(client, f"{API}/solves/{again['id']}", coach.headers)
    assert rerun["status"] == "done", rerun["error"]
    assert rerun["result"]["provenance"]["athlete"]["cp_w"] == RAISED_CP_W
    assert rerun["options"] == original["options"]
    changes = client.get(f"{API}/solves/{rerun['id']}/changes", headers=coach.headers).json()
    assert changes["rerun_of_solve_id"] == original["id"]
    assert changes["profile_changes"] == [
        {"key": "cp_w", "old": SUBJECT_14["cp_w"], "new": RAISED_CP_W}
    ]
    assert changes["original"]["total_time_s"] == original["total_time_s"]
    assert changes["rerun"]["total_time_s"] == rerun["total_time_s"]
    assert changes["difference_s"] == rerun["total_time_s"] - original["total_time_s"]
    assert changes["difference_s"] < 0.0

    # the original deleted: the rerun stays, no longer a rerun of anything
    deleted = client.delete(f"{API}/solves/{original['id']}", headers=coach.headers)
    assert deleted.status_code == 204
    kept = client.get(f"{API}/solves/{rerun['id']}", headers=coach.headers).json()
    assert kept["rerun_of_solve_id"] is None
    gone = client.get(f"{API}/solves/{rerun['id']}/changes", headers=coach.headers)
    assert gone.status_code == 404 and "not a rerun" in gone.json()["detail"]


def test_a_rerun_is_refused_before_the_solve_is_done_and_to_others(recorded_client) -> None:
    client, _queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    other = make_person(runtime, "other@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    queued = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id},
        headers=coach.headers,
    ).json()
    early = client.post(f"{API}/solves/{queued['id']}/rerun", headers=coach.headers)
    assert early.status_code == 409, early.text
    assert "solve it again once it is done" in early.json()["detail"]
    hidden = client.post(f"{API}/solves/{queued['id']}/rerun", headers=other.headers)
    assert hidden.status_code == 404
    missing = client.post(f"{API}/solves/999999/rerun", headers=coach.headers)
    assert missing.status_code == 404
    rider = invite_person(client, runtime, coach, athlete_id, "rider@example.org")
    assert client.get(f"{API}/solves/{queued['id']}", headers=rider.headers).status_code == 200
    forbidden = client.post(f"{API}/solves/{queued['id']}/rerun", headers=rider.headers)
    assert forbidden.status_code == 403, forbidden.text
    not_a_rerun = client.get(f"{API}/solves/{queued['id']}/changes", headers=coach.headers)
    assert not_a_rerun.status_code == 404
