"""`POST /solves/{id}/plan/preview`: a coach's edit of the plan ridden on the solve's problem,
nothing saved (`pacinglab.plans.edits`)."""

from __future__ import annotations

import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import API, add_athlete, add_course, make_person, solve_done


def edit_of(plan: dict, change=lambda power: power) -> list[dict]:
    return [
        {"start_m": s["start_m"], "end_m": s["end_m"], "power_w": change(s["power_w"])}
        for s in plan["segments"]
    ]


def test_an_edit_is_ridden_and_a_bad_one_refused_naming_where(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    solve = solve_done(client, coach, athlete_id, course_id, {"preset": "default"})
    path = f"{API}/solves/{solve['id']}"
    plan = client.get(f"{path}/plan?format=segments-json", headers=coach.headers).json()

    def preview(segments: list[dict]):
        return client.post(
            f"{path}/plan/preview", json={"segments": segments}, headers=coach.headers
        )

    # the automatic plan as an edit: no faster than the full solution, W' kept
    same = preview(edit_of(plan))
    assert same.status_code == 200, same.text
    ridden = same.json()
    assert ridden["solution_time_s"] == pytest.approx(solve["result"]["total_time_s"])
    assert ridden["total_time_s"] >= ridden["solution_time_s"] - 0.05
    assert ridden["min_w_j"] >= 0.0 and ridden["segments"] == len(plan["segments"])
    # easier targets take longer; merging everything into one segment at 200 W rides too
    easier = preview(edit_of(plan, lambda p: p - 20.0)).json()
    assert easier["total_time_s"] > ridden["total_time_s"]
    end_m = plan["segments"][-1]["end_m"]
    one = preview([{"start_m": 0.0, "end_m": end_m, "power_w": 200.0}])
    assert one.status_code == 200 and one.json()["segments"] == 1
    # 150 W more everywhere empties the tank: refused at the body's segments, with the km
    harder = preview(edit_of(plan, lambda p: p + 150.0))
    assert harder.status_code == 422, harder.text
    assert harder.json()["errors"][0]["loc"] == ["body", "segments"]
    assert "empties W' at km" in harder.json()["detail"]
    # a gap between segments, and a plan that stops short of the finish
    gap = edit_of(plan)
    gap[1]["start_m"] += 50.0
    assert "segment 2 starts at km" in preview(gap).json()["detail"]
    short = preview([{"start_m": 0.0, "end_m": end_m - 100.0, "power_w": 200.0}])
    assert short.status_code == 422 and "must reach the finish" in short.json()["detail"]
    # a boolean for a target is not a number; nothing was saved by any of it
    wrong = preview([{"start_m": 0.0, "end_m": end_m, "power_w": True}])
    assert wrong.status_code == 422 and wrong.json()["errors"][0]["loc"][-1] == "power_w"
    again = client.get(f"{path}/plan?format=segments-json", headers=coach.headers).json()
    assert again == plan
