"""The job layer's database rules, on SQLite and PostgreSQL: the Celery workers' fair claim
(`claims.claim_next`, round-robin across coaches), the limit on attempts of a job whose
worker keeps dying, the per-coach queue limit under concurrent submissions, the indexed
request key of identical solves, and the reaper's removal of expired sessions and used
invitations. The real worker processes are in tests/faults."""

from __future__ import annotations

import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import func, inspect, select, update

from pacinglab.athletes import invitations
from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.models import AthleteInvitation
from pacinglab.db import job_rows
from pacinglab.db.base import utc_now
from pacinglab.db.job_rows import JobRows
from pacinglab.errors import QueueFull
from pacinglab.jobs import claims, limits
from pacinglab.jobs.fair import Waiting, turn_order
from pacinglab.jobs.kinds import job_kinds
from pacinglab.jobs.reaper import Reaper, Removed, reap, remove_expired
from pacinglab.jobs.runner import run_job, run_next_job
from pacinglab.jobs.runtime import Runtime, recover_interrupted
from pacinglab.settings import Settings
from pacinglab.solver.request import SOLVER_VERSION
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.users.models import BrowserSession, User

from support.service import (
    SUBJECT_14,
    add_course,
    claim,
    make_user,
    row,
    set_columns,
    tiny_course_csv,
)

HOUR_S = 3600.0


def coach_with_solves(runtime: Runtime, email: str, count: int, **options) -> list[int]:
    """A new coach `email` with `count` committed solves of subject 14 on the 2 km course
    (each with a temperature of its own unless given, so that none reuses another)."""
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, email)
        athlete = athletes_service.create(
            db_session=db_session, user=coach, name="A", profile=SUBJECT_14
        )
        course = add_course(runtime, db_session, coach, tiny_course_csv())
        ids = []
        for index in range(count):
            solve = solves_service.create(
                db_session=db_session,
                user=coach,
                athlete_id=athlete.id,
                course_id=course.id,
                options=options or {"temperature_c": 10.0 + index},
            )
            db_session.commit()
            ids.append(solve.id)
    return ids


def claim_next(runtime: Runtime) -> tuple[str, int] | None:
    with runtime.session_factory() as db_session:
        claimed = claims.claim_next(db_session, list(job_kinds().values()))
        db_session.commit()
    return claimed


# --- the fair claim -------------------------------------------------------------------------


def test_turn_order_serves_the_least_recently_served_first() -> None:
    t = [datetime(2026, 12, 22, 9, minute, tzinfo=UTC) for minute in range(6)]
    waiting = [
        Waiting("served last", served_at=t[5], first_waiting_at=t[0]),
        Waiting("served first", served_at=t[2], first_waiting_at=t[4]),
        Waiting("never, newer job", served_at=None, first_waiting_at=t[3]),
        Waiting("never, older job", served_at=None, first_waiting_at=t[1]),
    ]
    assert turn_order(waiting) == [
        "never, older job",
        "never, newer job",
        "served first",
        "served last",
    ]


def test_claim_next_goes_round_robin_across_coaches(recorded_runtime) -> None:
    """A asks for 5, then B for 1, then C for 2, none served yet: A (oldest job) first, then
    B and C (never served, in the order of their jobs), then A again (served before C), C,
    and A's last three. Each coach's own jobs go first in, first out."""
    runtime, queue = recorded_runtime
    a = coach_with_solves(runtime, "a@x.org", 5)
    b = coach_with_solves(runtime, "b@x.org", 1)
    c = coach_with_solves(runtime, "c@x.org", 2)
    order = []
    while (claimed := claim_next(runtime)) is not None:
        order.append(claimed[1])
    assert order == [a[0], b[0], c[0], a[1], c[1], a[2], a[3], a[4]]
    assert all(row(runtime, solve_id).status == "running" for solve_id in order)
    # a job queued again (its worker died) goes first in its coach's line
    set_columns(runtime, a[3], lease_until=utc_now() - timedelta(seconds=1))
    reap(runtime.session_factory, queue, requeue_after_s=HOUR_S)
    assert claim_next(runtime) == ("solve", a[3])
    assert claim_next(runtime) is None


def test_a_coach_served_long_ago_goes_before_the_flooding_one(recorded_runtime) -> None:
    runtime, _ = recorded_runtime
    (b_old,) = coach_with_solves(runtime, "b@x.org", 1)
    assert claim_next(runtime) == ("solve", b_old)  # B was served, long ago
    a = coach_with_solves(runtime, "a@x.org", 4)
    assert claim_next(runtime) == ("solve", a[0])  # A never was: first
    with runtime.session_factory() as db_session:
        b_user = db_session.scalar(select(User).where(User.email == "b@x.org"))
        athlete_id = db_session.scalar(select(Solve.athlete_id).where(Solve.id == b_old))
        course_id = db_session.scalar(select(Solve.course_id).where(Solve.id == b_old))
        b_new = solves_service.create(
            db_session=db_session,
            user=b_user,
            athlete_id=athlete_id,
            course_id=course_id,
            options={"temperature_c": 30.0},
        ).id
        db_session.commit()
    # B's new job, behind A's three queued ones, starts next: B was served before A
    assert claim_next(runtime) == ("solve", b_new)
    assert [claim_next(runtime)[1] for _ in range(3)] == a[1:]


def test_concurrent_claims_take_each_job_once(settings: Settings, recorded_runtime) -> None:
    """Four threads claim until nothing is left, from two coaches' 12 jobs: each job is
    claimed by exactly one of them (SKIP LOCKED on PostgreSQL, the guarded UPDATE on both)."""
    runtime, _ = recorded_runtime
    ids = coach_with_solves(runtime, "a@x.org", 8) + coach_with_solves(runtime, "b@x.org", 4)
    start = threading.Barrier(4)

    def claim_all() -> list[int]:
        start.wait(10.0)
        claimed = []
        while (found := claim_next(runtime)) is not None:
            claimed.append(found[1])
        return claimed

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda _: claim_all(), range(4)))
    assert Counter(solve_id for claimed in results for solve_id in claimed) == Counter(ids)


def test_run_next_job_runs_the_fair_one_and_then_nothing(recorded_runtime) -> None:
    runtime, _ = recorded_runtime
    a = coach_with_solves(runtime, "a@x.org", 2)
    (b,) = coach_with_solves(runtime, "b@x.org", 1)
    assert run_next_job(runtime.job_context) == ("solve", a[0], "done")
    assert run_next_job(runtime.job_context) == ("solve", b, "done")
    assert run_next_job(runtime.job_context) == ("solve", a[1], "done")
    assert run_next_job(runtime.job_context) is None
    assert [row(runtime, solve_id).attempts for solve_id in (*a, b)] == [1, 1, 1]


# --- attempts -------------------------------------------------------------------------------


def expire(runtime: Runtime, solve_id: int) -> None:
    set_columns(runtime, solve_id, lease_until=utc_now() - timedelta(seconds=1))


def test_a_job_whose_worker_dies_three_times_fails_with_the_reason(recorded_runtime) -> None:
    runtime, queue = recorded_runtime
    solve_id, healthy = coach_with_solves(runtime, "a@x.org", 2)
    for attempt in (1, 2):
        claim(runtime, solve_id)
        assert row(runtime, solve_id).attempts == attempt
        expire(runtime, solve_id)  # the worker died: its lease ran out
        reaped = reap(runtime.session_factory, queue, requeue_after_s=HOUR_S, max_attempts=3)
        assert (reaped.expired, reaped.failed) == ((("solve", solve_id),), ())
        assert row(runtime, solve_id).status == "queued"
    claim(runtime, solve_id)
    expire(runtime, solve_id)
    queue.jobs.clear()
    reaped = reap(runtime.session_factory, queue, requeue_after_s=HOUR_S, max_attempts=3)
    assert (reaped.expired, reaped.failed) == ((), (("solve", solve_id),))
    assert queue.jobs == []  # not enqueued again
    failed = row(runtime, solve_id)
    assert (failed.status, failed.attempts, failed.lease_until) == ("failed", 3, None)
    assert failed.error.startswith("the worker stopped while running this job 3 times; ")
    assert run_job(runtime.job_context, "solve", solve_id) is None  # failed: nothing runs
    assert row(runtime, healthy).status == "queued"  # the others are untouched


def test_a_start_given_back_after_a_database_error_is_not_an_attempt(recorded_runtime) -> None:
    runtime, _ = recorded_runtime
    (solve_id,) = coach_with_solves(runtime, "a@x.org", 1)
    for _ in range(5):
        claim(runtime, solve_id)
        with runtime.session_factory() as db_session:
            assert JobRows(Solve).release(db_session, solve_id)
            db_session.commit()
    assert (row(runtime, solve_id).status, row(runtime, solve_id).attempts) == ("queued", 0)


def test_the_embedded_queue_at_start_fails_a_job_it_stopped_on_three_times(
    recorded_runtime,
) -> None:
    """The single process of an SQLite database restarts: a row left running after its third
    start fails; one after its second is queued again."""
    runtime, queue = recorded_runtime
    third, second = coach_with_solves(runtime, "a@x.org", 2)
    claim(runtime, third)
    claim(runtime, second)
    set_columns(runtime, third, attempts=3)
    set_columns(runtime, second, attempts=2)
    queue.jobs.clear()
    assert recover_interrupted(runtime.session_factory, queue, max_attempts=3) == 1
    assert queue.jobs == [("solve", second)]
    assert row(runtime, third).status == "failed"
    assert row(runtime, third).error.startswith("the worker stopped while running this job 3")
    assert row(runtime, second).status == "queued"


def test_the_limit_is_a_setting(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    assert Settings(data_dir=tmp_path).job_max_attempts == job_rows.DEFAULT_MAX_ATTEMPTS == 3
    monkeypatch.setenv("PACINGLAB_JOB_MAX_ATTEMPTS", "5")
    assert Settings(data_dir=tmp_path).job_max_attempts == 5
    monkeypatch.setenv("PACINGLAB_JOB_MAX_ATTEMPTS", "0")
    with pytest.raises(ValueError, match="job_max_attempts"):
        Settings(data_dir=tmp_path)


# --- the queue limit under concurrent submissions ------------------------------------------


def submit_at_once(runtime: Runtime, count: int, limit: int) -> Counter[str]:
    """`count` threads each ask for one solve (all different) at the same instant, with
    `limit`; how many were queued and how many refused."""
    with runtime.session_factory() as db_session:
        coach = db_session.scalar(select(User).where(User.email == "a@x.org"))
        athlete_id, course_id = db_session.execute(
            select(Solve.athlete_id, Solve.course_id).limit(1)
        ).one()
    start = threading.Barrier(count)

    def submit(index: int) -> str:
        with runtime.session_factory() as db_session:
            start.wait(10.0)
            try:
                solves_service.create(
                    db_session=db_session,
                    user=coach,
                    athlete_id=athlete_id,
                    course_id=course_id,
                    options={"temperature_c": 30.0 + index},
                    max_queued=limit,
                )
                db_session.commit()
            except QueueFull:
                db_session.rollback()
                return "refused"
        return "queued"

    with ThreadPoolExecutor(count) as pool:
        return Counter(pool.map(submit, range(count)))


def slow_count(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make every count of queued jobs take 0.3 s, so that concurrent submissions overlap
    between their INSERT and their commit."""
    counted = limits.queued_count

    def slowly(db_session, user_id):
        time.sleep(0.3)
        return counted(db_session, user_id)

    monkeypatch.setattr(limits, "queued_count", slowly)


def queued_of(runtime: Runtime) -> int:
    with runtime.session_factory() as db_session:
        return db_session.scalar(select(func.count()).where(Solve.status == "queued"))


def test_concurrent_submissions_never_pass_the_limit(
    recorded_runtime, monkeypatch: pytest.MonkeyPatch
) -> None:
    """3 queued, a limit of 5, and 8 submissions at the same instant: exactly 2 are queued
    (the count of each waits for the others' commits: PostgreSQL's advisory lock on the
    coach, SQLite's write lock)."""
    runtime, _ = recorded_runtime
    coach_with_solves(runtime, "a@x.org", 3)
    slow_count(monkeypatch)
    assert submit_at_once(runtime, 8, limit=5) == Counter({"queued": 2, "refused": 6})
    assert queued_of(runtime) == 5


def test_without_the_lock_postgresql_lets_concurrent_submissions_past(
    recorded_runtime, settings: Settings, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same submissions with `lock_user_queue` a no-op: on PostgreSQL each count sees
    only its own new row, so more than 2 pass (the test above can fail)."""
    if not settings.url.startswith("postgresql"):
        pytest.skip("SQLite's single writer serialises the submissions without the lock")
    runtime, _ = recorded_runtime
    coach_with_solves(runtime, "a@x.org", 3)
    # Every count waits until all 8 have flushed their row, and no submission commits before
    # all have counted (barriers, not a sleep: on a loaded machine one submission's validation
    # can outlast another's whole transaction): each counts 3 + its own = 4, none refused.
    counted = limits.queued_count
    all_flushed, all_counted = threading.Barrier(8), threading.Barrier(8)

    def after_all_flushed(db_session, user_id):
        all_flushed.wait(30.0)
        queued = counted(db_session, user_id)
        all_counted.wait(30.0)
        return queued

    monkeypatch.setattr(limits, "queued_count", after_all_flushed)
    monkeypatch.setattr(limits, "lock_user_queue", lambda db_session, user_id: None)
    outcome = submit_at_once(runtime, 8, limit=5)
    assert outcome == Counter({"queued": 8})
    assert queued_of(runtime) == 11


# --- the request key ------------------------------------------------------------------------


def test_identical_requests_share_a_key_and_reuse_by_it(recorded_runtime) -> None:
    runtime, _ = recorded_runtime
    first, warmer = coach_with_solves(runtime, "a@x.org", 2)
    assert run_job(runtime.job_context, "solve", first) == "done"
    done = row(runtime, first)
    assert len(done.request_key) == 64
    assert row(runtime, warmer).request_key != done.request_key  # another temperature
    # the key is the hash of the canonical request, its course's fingerprint in it
    provenance = done.result["provenance"]
    assert done.request_key == solves_service.request_key(
        course_id=done.course_id,
        course_sha256=provenance["course"]["sha256"],
        athlete_profile=done.athlete_profile,
        options=done.options,
    )
    assert done.request_key != solves_service.request_key(
        course_id=done.course_id,
        course_sha256=provenance["course"]["sha256"],
        athlete_profile=done.athlete_profile,
        options=done.options,
        solver_version=SOLVER_VERSION + "-next",
    )
    again = resubmit(runtime, first)
    assert (again.status, again.request_key, again.reused_from_solve_id) == (
        "done",
        done.request_key,
        first,
    )


def resubmit(runtime: Runtime, solve_id: int) -> Solve:
    """The same request as solve `solve_id`'s, asked for again by its coach."""
    with runtime.session_factory() as db_session:
        earlier = db_session.get(Solve, solve_id)
        coach = db_session.get(User, earlier.created_by_id)
        again = solves_service.create(
            db_session=db_session,
            user=coach,
            athlete_id=earlier.athlete_id,
            course_id=earlier.course_id,
            options=earlier.options,
        )
        db_session.commit()
        return again


def test_a_solve_from_before_request_keys_is_still_reused(recorded_runtime) -> None:
    runtime, _ = recorded_runtime
    (first,) = coach_with_solves(runtime, "a@x.org", 1)
    assert run_job(runtime.job_context, "solve", first) == "done"
    set_columns(runtime, first, request_key=None)  # as the rows older than 0006 are
    again = resubmit(runtime, first)
    assert (again.status, again.reused_from_solve_id) == ("done", first)
    assert again.request_key is not None  # the new row has its key


def test_a_done_solve_with_the_key_but_another_solver_is_not_reused(recorded_runtime) -> None:
    """The key says what was asked; the provenance says what ran (a solve queued before an
    upgrade may run after it): both must match."""
    runtime, _ = recorded_runtime
    (first,) = coach_with_solves(runtime, "a@x.org", 1)
    assert run_job(runtime.job_context, "solve", first) == "done"
    result = row(runtime, first).result
    result["provenance"]["solver_version"] = "0.0-older"
    set_columns(runtime, first, result=result)
    assert resubmit(runtime, first).status == "queued"


# --- expired sessions and invitations -------------------------------------------------------


def add_sessions(runtime: Runtime, user_id: int, lifetimes_s: list[float]) -> None:
    """Browser sessions of the user ending `lifetime_s` from now (negative: expired), written
    as rows (a sign-in, `start_session`, would delete the user's expired ones)."""
    now = utc_now()
    with runtime.session_factory() as db_session:
        for index, lifetime_s in enumerate(lifetimes_s):
            db_session.add(
                BrowserSession(
                    user_id=user_id,
                    id_hash=f"{user_id:08d}{index:056d}",
                    csrf_token="x",
                    expires_at=now + timedelta(seconds=lifetime_s),
                )
            )
        db_session.commit()


def sessions_left(runtime: Runtime) -> list[str]:
    with runtime.session_factory() as db_session:
        return sorted(db_session.scalars(select(BrowserSession.id_hash)))


def test_the_reaper_removes_expired_sessions_and_used_invitations_in_batches(
    recorded_runtime,
) -> None:
    runtime, _ = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "a@x.org")
        other = make_user(db_session, "b@x.org")
    add_sessions(runtime, coach.id, [-10.0] * 5 + [HOUR_S])  # 5 expired, 1 live
    add_sessions(runtime, other.id, [-10.0, HOUR_S])
    live = sorted([f"{coach.id:08d}{5:056d}", f"{other.id:08d}{1:056d}"])
    with runtime.session_factory() as db_session:
        athlete = athletes_service.create(
            db_session=db_session, user=coach, name="A", profile=SUBJECT_14
        )
        second = athletes_service.create(
            db_session=db_session, user=coach, name="B", profile=SUBJECT_14
        )
        unused = invitations.invite(
            db_session=db_session, user=coach, athlete_id=second.id, email="b@y.org"
        )[0]
        _, token = invitations.invite(
            db_session=db_session, user=coach, athlete_id=athlete.id, email="a@y.org"
        )
        db_session.commit()
        invitations.accept(db_session=db_session, token=token, password_hash="x")
        db_session.commit()
        db_session.execute(  # both past their expiry: the used one goes, the unused stays
            update(AthleteInvitation).values(expires_at=utc_now() - timedelta(seconds=1))
        )
        db_session.commit()
    removed = remove_expired(runtime.session_factory, batch=2, max_batches=2)
    assert (removed.browser_sessions, removed.invitations) == (4, 1)  # 2 batches of 2
    assert len(sessions_left(runtime)) == 4  # 2 expired left for the next pass
    removed = remove_expired(runtime.session_factory, batch=2, max_batches=2)
    assert (removed.browser_sessions, removed.invitations) == (2, 0)
    assert sessions_left(runtime) == live
    with runtime.session_factory() as db_session:
        assert list(db_session.scalars(select(AthleteInvitation.id))) == [unused.id]
    assert remove_expired(runtime.session_factory) == Removed(0, 0)


def test_the_reaper_loop_removes_expired_sessions(recorded_runtime) -> None:
    runtime, queue = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "a@x.org")
    add_sessions(runtime, coach.id, [-10.0, -5.0, HOUR_S])
    reaper = Reaper(runtime.session_factory, queue, interval_s=0.05, requeue_after_s=HOUR_S).start()
    try:
        deadline = time.monotonic() + 10.0
        while len(sessions_left(runtime)) > 1 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        reaper.stop()
    assert sessions_left(runtime) == [f"{coach.id:08d}{2:056d}"]


# --- migration 0006 -------------------------------------------------------------------------


def test_0006_keeps_the_rows_of_0005_both_ways(settings: Settings) -> None:
    """A database of revision 0005 with a coach and a done solve, upgraded: the solve has 0
    attempts and no request key (so it is matched the old way), the coach was never served;
    downgraded again, every row is still there (the columns go, not the tables)."""
    from alembic import command
    from sqlalchemy import text

    from pacinglab.db import upgrade_database
    from pacinglab.db.engine import make_engine
    from pacinglab.db.migrate import alembic_config

    upgrade_database(settings, revision="0005_solve_reruns")
    engine = make_engine(settings.url)
    stamp = "2026-12-01 00:00:00+00:00"
    rows = (
        "INSERT INTO users (id, email, password_hash, role, created_at) "
        "VALUES (1, 'c@example.org', 'x', 'coach', :t)",
        "INSERT INTO blobs (sha256, size_bytes, created_at) VALUES ('ab', 1, :t)",
        "INSERT INTO courses (id, owner_id, name, filename, blob_sha256, length_m, climbing_m, "
        "summary, profile, created_at) VALUES (1, 1, 'c', 'c.csv', 'ab', 1000, 10, '{}', '{}', :t)",
        "INSERT INTO athletes (id, coach_id, name, profile, created_at, updated_at) "
        "VALUES (1, 1, 'a', '{}', :t, :t)",
        "INSERT INTO browser_sessions (id, user_id, id_hash, csrf_token, created_at, expires_at) "
        "VALUES (1, 1, 'h', 'x', :t, :t)",
        "INSERT INTO solves (id, athlete_id, course_id, options, athlete_profile, progress, "
        "status, created_by_id, created_at) VALUES (1, 1, 1, '{}', '{}', 1, 'done', 1, :t)",
    )
    with engine.begin() as connection:
        for statement in rows:
            connection.execute(text(statement), {"t": stamp})
    engine.dispose()
    upgrade_database(settings)
    engine = make_engine(settings.url)
    with engine.connect() as connection:
        solve = connection.execute(text("SELECT attempts, request_key FROM solves")).one()
        assert tuple(solve) == (0, None)
        served = connection.execute(text("SELECT jobs_served_at FROM users")).scalar_one()
        assert served is None
    engine.dispose()
    command.downgrade(alembic_config(settings.url), "0005_solve_reruns")
    engine = make_engine(settings.url)
    with engine.connect() as connection:
        counts = [
            connection.execute(text(f"SELECT count(*) FROM {table}")).scalar_one()
            for table in ("users", "courses", "athletes", "browser_sessions", "solves")
        ]
        columns = {column["name"] for column in inspect(connection).get_columns("solves")}
    engine.dispose()
    assert counts == [1, 1, 1, 1, 1]
    assert {"attempts", "request_key"} & columns == set()
