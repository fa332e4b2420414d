"""`PATCH /tests/{id}` with `{"kind": ...}`: a ride uploaded as a 3MT by mistake is filed as a
ride and analysed again as one, a new job; what cannot be re-filed says why."""

from __future__ import annotations

from pathlib import Path

import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import (
    API,
    add_athlete,
    make_person,
    ride_csv,
    three_minute_test_fit,
    upload_test,
    wait_until,
)


def test_a_ride_uploaded_as_a_3mt_is_filed_as_a_ride(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    """Uploaded as a 3MT, a 2 km ride at a constant 250 W fails its analysis (not a 3MT);
    re-filed as a ride it is analysed again from no attempts, and its summary is the ride's:
    250 W on average over 200 s (2 km at 10 m/s) and 50 kJ of work. The same kind again
    changes nothing; an unknown kind is refused at `kind`."""
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    athlete_id = add_athlete(client, coach)
    uploaded = upload_test(client, athlete_id, "ride.csv", ride_csv(tmp_path), headers)
    assert uploaded.status_code == 202, uploaded.text
    url = f"{API}/tests/{uploaded.json()['id']}"
    failed = wait_until(client, url, headers)
    assert (failed["status"], failed["kind"]) == ("failed", "3mt")

    refiled = client.patch(url, json={"kind": "ride"}, headers=headers)
    assert refiled.status_code == 200, refiled.text
    assert refiled.json()["kind"] == "ride" and refiled.json()["error"] is None
    assert refiled.json()["status"] in ("queued", "running", "done")
    done = wait_until(client, url, headers)
    assert (done["status"], done["kind"]) == ("done", "ride"), done["error"]
    summary = done["result"]["summary"]
    assert summary["mean_power_elapsed_w"] == pytest.approx(250.0, abs=0.5)
    assert summary["work_kj"] == pytest.approx(250.0 * summary["duration_s"] / 1000.0, rel=0.01)

    again = client.patch(url, json={"kind": "ride"}, headers=headers)
    assert again.status_code == 200 and again.json()["finished_at"] == done["finished_at"]
    wrong = client.patch(url, json={"kind": "ramp"}, headers=headers)
    assert wrong.status_code == 422
    assert wrong.json()["errors"][0]["loc"] == ["body", "kind"]
    extra = client.patch(url, json={"kind": "3mt", "filename": "x"}, headers=headers)
    assert extra.status_code == 422


def test_an_applied_test_is_not_refiled(client, runtime: Runtime, tmp_path: Path) -> None:
    """A 3MT whose fit the profile took keeps its kind: its values stay in the profile
    whatever the file is called (409, saying so)."""
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    athlete_id = add_athlete(client, coach)
    uploaded = upload_test(client, athlete_id, "3mt.fit", three_minute_test_fit(tmp_path), headers)
    url = f"{API}/tests/{uploaded.json()['id']}"
    assert wait_until(client, url, headers)["status"] == "done"
    assert client.post(f"{url}/apply", headers=headers).status_code == 200
    refused = client.patch(url, json={"kind": "ride"}, headers=headers)
    assert refused.status_code == 409
    assert "applied to the athlete's profile" in refused.json()["detail"]
    assert client.get(url, headers=headers).json()["kind"] == "3mt"
