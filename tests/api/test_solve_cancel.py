"""Cancelling a solve: `DELETE /solves/{id}` on a queued or running solve, the job stopping
at its next stage without writing a result; a finished solve deleted by a plain DELETE as before
cancelling existed, and refused with 409 under `cancel_only=true`."""

from __future__ import annotations

import threading

import pytest

from pacinglab.jobs import runner
from pacinglab.solver.request import SolveRequest

from support.api import SUBJECT_14, course_csv, make_person, wait_until

API = "/api/v1"
WAIT_S = 30.0


def athlete_and_course(client, headers) -> tuple[int, int]:
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    course = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=headers
    ).json()
    return athlete["id"], course["id"]


def ask(client, headers) -> str:
    athlete_id, course_id = athlete_and_course(client, headers)
    answer = client.post(
        f"{API}/solves", json={"athlete_id": athlete_id, "course_id": course_id}, headers=headers
    )
    assert answer.status_code == 202, answer.text
    return answer.headers["location"]


def test_a_queued_solve_is_cancelled_and_stays_cancelled(recorded_client) -> None:
    client, queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    url = ask(client, coach.headers)
    cancelled = client.delete(url, headers=coach.headers)
    assert cancelled.status_code == 204, cancelled.text
    row = client.get(url, headers=coach.headers).json()
    assert row["status"] == "cancelled"
    assert row["result"] is None and row["finished_at"] is not None
    # idempotent under cancel_only: the same answer again, and the row stays as it was
    again = client.delete(f"{url}?cancel_only=true", headers=coach.headers)
    assert again.status_code == 204, again.text
    assert client.get(url, headers=coach.headers).json() == row
    listed = client.get(f"{API}/solves?status=cancelled", headers=coach.headers).json()
    assert [item["id"] for item in listed["items"]] == [row["id"]]
    # its job, when a worker gets to it, does nothing: a cancelled solve is not claimed
    kind, solve_id = queue.jobs[-1]
    assert runner.run_job(runtime.job_context, kind, solve_id) is None
    assert client.get(url, headers=coach.headers).json()["status"] == "cancelled"


@pytest.mark.parametrize("reports_after_cancel", [True, False], ids=["next-stage", "last-stage"])
def test_a_running_solve_stops_and_writes_no_result(
    recorded_client, monkeypatch, reports_after_cancel: bool
) -> None:
    client, queue = recorded_client
    runtime = client.app.state.runtime
    coach = make_person(runtime, "coach@example.org")
    url = ask(client, coach.headers)
    stages_after_cancel: list[float] = []
    prepared, cancel_sent = threading.Event(), threading.Event()

    class Finished:
        def to_dict(self) -> dict:
            return {"total_time_s": 1.0}

    def solve(_request, progress=None):
        progress(0.05)  # the course prepared
        prepared.set()
        assert cancel_sent.wait(WAIT_S)
        if reports_after_cancel:
            stages_after_cancel.append(0.35)
            progress(0.35)  # the first DP sweep done: the callback sees the cancel
            stages_after_cancel.append(0.9)  # never reached
        return Finished()

    monkeypatch.setattr(SolveRequest, "solve", solve)
    outcome: list[str | None] = []
    kind, solve_id = queue.jobs[-1]
    worker = threading.Thread(
        target=lambda: outcome.append(runner.run_job(runtime.job_context, kind, solve_id))
    )
    worker.start()
    assert prepared.wait(WAIT_S)
    assert client.get(url, headers=coach.headers).json()["status"] == "running"
    assert client.delete(url, headers=coach.headers).status_code == 204
    cancel_sent.set()
    worker.join(WAIT_S)
    assert outcome == ["cancelled"]
    assert stages_after_cancel == ([0.35] if reports_after_cancel else [])
    row = client.get(url, headers=coach.headers).json()
    assert (row["status"], row["result"], row["error"]) == ("cancelled", None, None)
    assert row["progress"] < 1.0


def test_a_done_solve_is_not_cancelled(client, runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    url = ask(client, coach.headers)
    done = wait_until(client, url, coach.headers)
    assert done["status"] == "done", done
    refused = client.delete(f"{url}?cancel_only=true", headers=coach.headers)
    assert refused.status_code == 409, refused.text
    detail = refused.json()["detail"]
    assert "is done, so there is nothing left to cancel (its solution stays)" in detail
    after = client.get(url, headers=coach.headers).json()
    assert after["status"] == "done" and after["result"] == done["result"]


def test_a_plain_delete_of_a_finished_solve_deletes_it(client, runtime) -> None:
    """`DELETE /solves/{id}` deleted a solve before cancelling existed, and still does once it
    has finished: done, and cancelled (the second DELETE after a cancel)."""
    coach = make_person(runtime, "coach@example.org")
    url = ask(client, coach.headers)
    assert wait_until(client, url, coach.headers)["status"] == "done"
    assert client.delete(url, headers=coach.headers).status_code == 204
    assert client.get(url, headers=coach.headers).status_code == 404
