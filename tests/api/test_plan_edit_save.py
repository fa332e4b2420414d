"""`PUT` and `DELETE /solves/{id}/plan`: a coach's edit saved with the solve, served by the
segment formats in place of the automatic plan (`plan=edited`, the default once saved;
`plan=default` the automatic one), every write naming the plan's `plan_etag` in `If-Match`."""

from __future__ import annotations

import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import (
    API,
    add_athlete,
    add_course,
    make_person,
    ride_csv,
    solve_done,
    upload_test,
    wait_until,
)


def edit_of(plan: dict, change=lambda n, power: power) -> list[dict]:
    return [
        {"start_m": s["start_m"], "end_m": s["end_m"], "power_w": change(n, s["power_w"])}
        for n, s in enumerate(plan["segments"])
    ]


def split(plan: dict) -> list[dict]:
    """The automatic plan with its last segment split at its middle, the first half 10 W
    easier: one segment more (the test course's plan has two)."""
    edit = edit_of(plan)
    last = edit[-1]
    middle_m = 0.5 * (last["start_m"] + last["end_m"])
    return [*edit[:-1], {**last, "end_m": middle_m, "power_w": last["power_w"] - 10.0},
            {**last, "start_m": middle_m}]  # fmt: skip


def test_an_edit_is_saved_served_and_undone_naming_its_version(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    solve = solve_done(client, coach, athlete_id, course_id, {"preset": "default"})
    path = f"{API}/solves/{solve['id']}"
    automatic = client.get(f"{path}/plan?format=segments-json", headers=coach.headers)
    assert automatic.headers["PacingLab-Plan"] == "default"
    automatic = automatic.json()
    state = client.get(path, headers=coach.headers).json()["plan"]
    assert state["plan"] == "default" and state["saved_by"] is None
    first_tag = state["plan_etag"]
    edit = split(automatic)

    def put(segments, if_match):
        headers = dict(coach.headers) | ({"If-Match": if_match} if if_match else {})
        return client.put(f"{path}/plan", json={"segments": segments}, headers=headers)

    # no If-Match, or one naming another version: refused, nothing saved
    missing = put(edit, None)
    assert missing.status_code == 428, missing.text
    assert "send If-Match with its plan_etag" in missing.json()["detail"]
    stale = put(edit, '"0123"')
    assert stale.status_code == 412 and first_tag in stale.json()["detail"]
    assert client.get(path, headers=coach.headers).json()["plan"]["plan_etag"] == first_tag
    # an edit that empties W' is refused as the preview refuses it, nothing saved
    harder = put(edit_of(automatic, lambda n, p: p + 150.0), first_tag)
    assert harder.status_code == 422 and "empties W' at km" in harder.json()["detail"]
    assert client.get(path, headers=coach.headers).json()["plan"]["plan_etag"] == first_tag

    saved = put(edit, first_tag)
    assert saved.status_code == 200, saved.text
    document = saved.json()
    assert document["plan"] == "edited" and document["saved_by"] == "coach@example.org"
    assert saved.headers["ETag"] == document["plan_etag"] != first_tag
    preview = client.post(f"{path}/plan/preview", json={"segments": edit}, headers=coach.headers)
    assert document["ride"] == preview.json()  # the save rides the edit as the preview does
    assert client.get(path, headers=coach.headers).json()["plan"] == {
        key: document[key] for key in ("plan", "plan_etag", "saved_at", "saved_by", "error")
    }

    # served in place of the automatic plan: its edges and targets, its own ride's time
    served = client.get(f"{path}/plan?format=segments-json", headers=coach.headers)
    assert served.headers["PacingLab-Plan"] == "edited"
    plan = served.json()
    assert [(s["start_m"], s["end_m"]) for s in plan["segments"]] == [
        (pytest.approx(s["start_m"]), pytest.approx(s["end_m"])) for s in edit
    ]
    assert [s["power_w"] for s in plan["segments"]] == pytest.approx([s["power_w"] for s in edit])
    assert plan["cost"]["limit_cuts"] == []
    assert plan["cost"]["total_time_s"] == pytest.approx(document["ride"]["total_time_s"], 1e-12)
    assert plan["total_time_s"] == pytest.approx(document["ride"]["total_time_s"], abs=1e-6)
    assert "the plan as a coach edited it" in plan["notes"]
    assert client.get(f"{path}/plan?format=segments-json&plan=edited", headers=coach.headers
                      ).json() == plan  # fmt: skip
    # every segment format is of the edit; the race card names its targets
    card = client.get(f"{path}/plan?format=html", headers=coach.headers)
    assert card.status_code == 200 and card.headers["PacingLab-Plan"] == "edited"
    assert f"{edit[-2]['power_w']:.0f}" in card.text
    for entry in solve["plan_formats"]:
        if entry["format"] in ("csv", "json") or entry["needs_positions"]:
            continue
        got = client.get(f"{path}/plan?format={entry['format']}", headers=coach.headers)
        assert got.status_code == 200 and got.headers["PacingLab-Plan"] == "edited", entry
    # the automatic plan stays at plan=default, and a count asks for it
    again = client.get(f"{path}/plan?format=segments-json&plan=default", headers=coach.headers)
    assert again.headers["PacingLab-Plan"] == "default" and again.json() == automatic
    counted = client.get(f"{path}/plan?format=segments-json&segments=5", headers=coach.headers)
    assert counted.headers["PacingLab-Plan"] == "default"
    both = client.get(f"{path}/plan?format=segments-json&plan=edited&segments=5",
                      headers=coach.headers)  # fmt: skip
    assert both.status_code == 422 and both.json()["errors"][0]["loc"] == ["query", "segments"]
    steps = client.get(f"{path}/plan?format=csv&plan=edited", headers=coach.headers)
    assert steps.status_code == 422 and steps.json()["errors"][0]["loc"] == ["query", "plan"]

    # a second write naming the first version is refused: the edit stays
    lost = put(edit_of(automatic), first_tag)
    assert lost.status_code == 412, lost.text
    assert client.get(path, headers=coach.headers).json()["plan"]["plan"] == "edited"

    # back to the automatic plan, naming the edit's version: the first tag again
    undone = client.delete(
        f"{path}/plan", headers=coach.headers | {"If-Match": saved.headers["ETag"]}
    )
    assert undone.status_code == 200, undone.text
    assert undone.json()["plan"] == "default" and undone.json()["plan_etag"] == first_tag
    gone = client.get(f"{path}/plan?format=segments-json&plan=edited", headers=coach.headers)
    assert gone.status_code == 404 and "has no edited plan" in gone.json()["detail"]
    back = client.get(f"{path}/plan?format=segments-json", headers=coach.headers)
    assert back.headers["PacingLab-Plan"] == "default" and back.json() == automatic
    twice = client.delete(f"{path}/plan", headers=coach.headers | {"If-Match": "*"})
    assert twice.status_code == 200 and twice.json()["plan_etag"] == first_tag


def test_a_ride_is_compared_with_the_saved_edit(client, runtime: Runtime, tmp_path) -> None:
    """Once saved, the plan-against-race table is of the edit: its segments, `plan` edited."""
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    solve = solve_done(client, coach, athlete_id, course_id, {"preset": "default"})
    path = f"{API}/solves/{solve['id']}"
    automatic = client.get(f"{path}/plan?format=segments-json", headers=coach.headers).json()
    uploaded = upload_test(client, athlete_id, "ride.csv", ride_csv(tmp_path), coach.headers,
                           kind="ride")  # fmt: skip
    assert uploaded.status_code == 202, uploaded.text
    ride_id = uploaded.json()["id"]
    wait_until(client, f"{API}/tests/{ride_id}", coach.headers)
    before = client.get(f"{path}/compare?ride_test_id={ride_id}", headers=coach.headers).json()
    assert before["plan"] == "default"
    assert len(before["segments"]) == len(automatic["segments"])
    tag = client.get(path, headers=coach.headers).json()["plan"]["plan_etag"]
    edit = split(automatic)
    put = client.put(f"{path}/plan", json={"segments": edit},
                     headers=coach.headers | {"If-Match": tag})  # fmt: skip
    assert put.status_code == 200, put.text
    after = client.get(f"{path}/compare?ride_test_id={ride_id}", headers=coach.headers).json()
    assert after["plan"] == "edited" and len(after["segments"]) == len(edit)
    assert [s["target_w"] for s in after["segments"]] == pytest.approx([s["power_w"] for s in edit])
