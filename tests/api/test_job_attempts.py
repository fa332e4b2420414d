"""A solve whose worker dies every time it runs (its lease expires three times,
`PACINGLAB_JOB_MAX_ATTEMPTS`) ends failed, and its solve document says why."""

from __future__ import annotations

from datetime import timedelta

from sqlalchemy import update

from pacinglab.db.base import utc_now
from pacinglab.jobs.reaper import reap
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve

from support.api import add_athlete, add_course, make_person

API = "/api/v1"
HOUR_S = 3600.0


def test_a_solve_that_loses_its_worker_three_times_shows_why_it_failed(recorded_client) -> None:
    client, queue = recorded_client
    runtime = client.app.state.runtime
    assert runtime.settings.job_max_attempts == 3
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    asked = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "options": {}},
        headers=coach.headers,
    )
    assert asked.status_code == 202, asked.text
    solve_id = asked.json()["id"]
    seen = []
    for _ in range(3):  # a worker takes it, and dies: its lease runs out
        with runtime.session_factory() as db_session:
            assert solves_service.claim(db_session=db_session, solve_id=solve_id)
            db_session.execute(
                update(Solve)
                .where(Solve.id == solve_id)
                .values(lease_until=utc_now() - timedelta(seconds=1))
            )
            db_session.commit()
        reap(
            runtime.session_factory,
            queue,
            requeue_after_s=HOUR_S,
            max_attempts=runtime.settings.job_max_attempts,
        )
        document = client.get(f"{API}/solves/{solve_id}", headers=coach.headers).json()
        seen.append(document["status"])
    assert seen == ["queued", "queued", "failed"]
    assert document["error"].startswith("the worker stopped while running this job 3 times; ")
    assert "coarser grid" in document["error"]
    assert document["result"] is None
