"""Courses (import, storage, round trip) and solves (queue, progress, result) through the
services."""

from __future__ import annotations

import numpy as np
import pytest
from sqlalchemy import select
from sqlalchemy.orm import Session

import pacinglab
from pacinglab.athletes import service as athletes_service
from pacinglab.blobs import Blob
from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.errors import Forbidden, InputError, NotFound
from pacinglab.io.courses import read_course_bytes
from pacinglab.jobs import runner
from pacinglab.jobs.runner import run_job
from pacinglab.jobs.runtime import Runtime
from pacinglab.seed import DEMO_ATHLETE_NAME, SUBJECT_14_PROFILE, demo_course_csv, seed_demo
from pacinglab.solver import solve as solver_solve
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.result import PacingSolution
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.users.models import User

from support.service import (
    SUBJECT_14,
    TINY_COURSE_M,
    add_course,
    link_athlete_user,
    make_user,
    tiny_course_csv,
    wait_for_jobs,
)


def test_course_upload_stores_summary_profile_and_original(
    runtime: Runtime, db_session: Session, coach: User
) -> None:
    data = demo_course_csv()
    row = add_course(runtime, db_session, coach, data)
    expected = read_course_bytes(data, "course.csv")
    assert row.length_m == pytest.approx(20_000.0)  # the CSV's own distances are kept
    assert row.summary["length_m"] == pytest.approx(expected.length_m)
    assert row.summary["climbing_m"] == pytest.approx(expected.climbing_m)
    assert runtime.blob_store.read(row.blob_sha256) == data

    db_session.expire_all()
    stored = courses_service.road_course(db_session.get(Course, row.id))
    np.testing.assert_array_equal(stored.distance_m, expected.distance_m)
    np.testing.assert_array_equal(stored.elevation_m, expected.elevation_m)
    assert stored.heading_deg is None and stored.latitude_deg is None
    assert stored.repairs == expected.repairs


def test_bad_course_file_writes_nothing(runtime: Runtime, db_session: Session, coach: User) -> None:
    with pytest.raises(InputError, match=r"course\.csv"):
        add_course(runtime, db_session, coach, b"distance_m,elevation_m\n0,1\n")
    db_session.rollback()
    assert db_session.scalars(select(Course)).all() == []
    assert db_session.scalars(select(Blob)).all() == []
    assert not any(runtime.blob_store.root.glob("??/*"))


def test_courses_are_private_to_their_owner(
    runtime: Runtime, db_session: Session, coach: User, other_coach: User
) -> None:
    row = add_course(runtime, db_session, coach, tiny_course_csv())
    with pytest.raises(NotFound):
        courses_service.get(db_session=db_session, user=other_coach, course_id=row.id)
    assert courses_service.list_courses(db_session=db_session, user=other_coach).total == 0
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name="R", profile=SUBJECT_14
    )
    rider = link_athlete_user(db_session, coach, athlete.id, "rider@example.org")
    assert courses_service.get(db_session=db_session, user=rider, course_id=row.id).id == row.id
    with pytest.raises(Forbidden):
        courses_service.delete(db_session=db_session, user=rider, course_id=row.id)


def test_solves_are_enqueued_after_commit_and_only_then(recorded_runtime) -> None:
    runtime, queue = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athletes = [
            athletes_service.create(
                db_session=db_session, user=coach, name=f"A{i}", profile=SUBJECT_14
            )
            for i in range(2)
        ]
        course = add_course(runtime, db_session, coach, tiny_course_csv())
        pairs = [(a.id, course.id) for a in athletes]
        rows = solves_service.create_batch(
            db_session=db_session, user=coach, pairs=pairs, options={"preset": "paper"}
        )
        assert queue.jobs == []  # not before the commit
        db_session.rollback()
        assert queue.jobs == [] and db_session.scalars(select(Solve)).all() == []

        rows = solves_service.create_batch(db_session=db_session, user=coach, pairs=pairs)
        db_session.commit()
        assert queue.jobs == [("solve", r.id) for r in rows]
        assert len({r.batch_id for r in rows}) == 1
        listed = solves_service.list_solves(
            db_session=db_session, user=coach, batch_id=rows[0].batch_id, athlete_id=athletes[0].id
        )
        assert [s.id for s in listed.items] == [rows[0].id]


def test_solve_options_are_validated(runtime: Runtime, db_session: Session, coach: User) -> None:
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name="A", profile=SUBJECT_14
    )
    course = add_course(runtime, db_session, coach, tiny_course_csv())
    for options, message in (
        ({"preset": "huge"}, "preset"),
        ({"v0_mps": -1}, "v0_mps"),
        ({"speed": 3}, "speed"),
        ({"from_distance_m": 5_000.0}, "beyond the end"),
    ):
        with pytest.raises(InputError, match=message):
            solves_service.create(
                db_session=db_session,
                user=coach,
                athlete_id=athlete.id,
                course_id=course.id,
                options=options,
            )


def test_solve_job_writes_progress_and_result(
    recorded_runtime, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The job's wiring, with a stand-in solver that reports progress and returns a known
    solution: the row ends done, progress 1, with the solution document; progress reported
    again at once is not written (each write is a commit)."""
    runtime, _ = recorded_runtime
    seen: dict = {}

    def solve_problem(problem, *, preset, progress, **settings):
        course, physiology = problem.course, problem.physiology
        seen.update(length_m=course.length_m, cp_w=physiology.cp_w, preset=preset)
        with runtime.session_factory() as db_session:
            seen["status_while_running"] = db_session.get(Solve, seen["id"]).status
        progress(0.5)
        progress(0.9)  # within PROGRESS_MIN_INTERVAL_S of the last write: not written
        with runtime.session_factory() as db_session:
            seen["progress_midway"] = db_session.get(Solve, seen["id"]).progress
        n = 3
        return PacingSolution(
            distance_m=np.linspace(0, course.length_m, n + 1),
            power_w=np.full(n, 250.0),
            speed_mps=np.full(n + 1, 10.0),
            w_j=np.linspace(physiology.awc_j, 0, n + 1),
            time_s=np.linspace(0, 200, n + 1),
            mode=("cp",) * n,
            total_time_s=200.0,
            dp_time_s=199.0,
            preset=preset,
            grid={},
            start={"distance_m": 0.0, "v_mps": 1.0, "w_j": physiology.awc_j},
            solve_time_s=0.01,
        ), None

    monkeypatch.setattr(solver_solve, "solve_problem", solve_problem)
    # an hour between writes: the second report is skipped however slow the first commit was
    monkeypatch.setattr(runner, "PROGRESS_MIN_INTERVAL_S", 3600.0)
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = athletes_service.create(
            db_session=db_session, user=coach, name="A", profile=SUBJECT_14
        )
        course = add_course(runtime, db_session, coach, tiny_course_csv())
        row = solves_service.create(
            db_session=db_session, user=coach, athlete_id=athlete.id, course_id=course.id
        )
        db_session.commit()
    seen["id"] = row.id
    assert run_job(runtime.job_context, "solve", row.id) == "done"
    assert seen["status_while_running"] == "running" and seen["progress_midway"] == 0.5
    assert (seen["length_m"], seen["cp_w"], seen["preset"]) == (TINY_COURSE_M, 242.0, "default")
    with runtime.session_factory() as db_session:
        done = db_session.get(Solve, row.id)
        assert (done.status, done.progress) == ("done", 1.0)
        assert done.result["format"] == "pacinglab.solution"
        assert done.result["total_time_s"] == 200.0
    assert run_job(runtime.job_context, "solve", row.id) is None


def test_real_solve_on_a_tiny_course(runtime: Runtime, db_session: Session, coach: User) -> None:
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name="Sub 14", profile=SUBJECT_14
    )
    course = add_course(runtime, db_session, coach, tiny_course_csv())
    row = solves_service.create(
        db_session=db_session,
        user=coach,
        athlete_id=athlete.id,
        course_id=course.id,
        options={"preset": "default"},
    )
    db_session.commit()
    wait_for_jobs(runtime)
    db_session.expire_all()
    done = db_session.get(Solve, row.id)
    assert done.status == "done", done.error
    assert done.progress == 1.0
    # 2 km at a CP of 242 W and AWC of 7.8 kJ: between 150 s (48 km/h) and 300 s (24 km/h)
    assert 150.0 < done.result["total_time_s"] < 300.0
    assert done.result["distance_m"][-1] == pytest.approx(TINY_COURSE_M)
    rider = make_user(db_session, "rider@example.org", role="athlete")
    with pytest.raises(NotFound):
        solves_service.get(db_session=db_session, user=rider, solve_id=row.id)


def test_a_stored_solve_solves_again_from_its_provenance(
    runtime: Runtime, db_session: Session, coach: User
) -> None:
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name="Sub 14", profile=SUBJECT_14
    )
    course = add_course(runtime, db_session, coach, tiny_course_csv())
    options = {"preset": "default", "wind_speed_mps": 3.0, "v0_mps": 0.5, "w0_j": 6_000.0}
    row = solves_service.create(
        db_session=db_session, user=coach, athlete_id=athlete.id, course_id=course.id,
        options=options,
    )  # fmt: skip
    db_session.commit()
    # the athlete's profile changes after the solve was asked for
    athletes_service.update_profile(
        db_session=db_session, user=coach, athlete_id=athlete.id, changes={"cp_w": 300.0}
    )
    db_session.commit()
    wait_for_jobs(runtime)
    db_session.expire_all()
    done = db_session.get(Solve, row.id)
    assert done.status == "done", done.error
    provenance = done.result["provenance"]
    assert provenance["course"]["id"] == course.id
    assert provenance["athlete"]["cp_w"] == SUBJECT_14["cp_w"]  # the snapshot, not 300 W
    assert provenance["options"] == done.options  # as validated: every option named
    assert {name: done.options[name] for name in options} == options
    assert provenance["solver_version"] == pacinglab.__version__
    again = SolveRequest.from_provenance(
        courses_service.road_course(db_session.get(Course, course.id)), provenance
    ).solve()
    assert again.total_time_s == done.result["total_time_s"]


def test_seed_is_idempotent(runtime: Runtime, db_session: Session) -> None:
    printed: list[str] = []
    first = seed_demo(db_session=db_session, blob_store=runtime.blob_store, echo=printed.append)
    db_session.commit()
    assert first.password is not None and first.password in printed[0]
    second = seed_demo(db_session=db_session, blob_store=runtime.blob_store, echo=printed.append)
    db_session.commit()
    assert second.password is None
    assert (second.athlete_id, second.course_id) == (first.athlete_id, first.course_id)
    assert len(db_session.scalars(select(Course)).all()) == 1
    athlete = athletes_service.get(
        db_session=db_session,
        user=db_session.get(User, first.coach_id),
        athlete_id=first.athlete_id,
    )
    assert athlete.name == DEMO_ATHLETE_NAME
    assert {k: athlete.profile[k] for k in SUBJECT_14_PROFILE} == SUBJECT_14_PROFILE
    course = db_session.get(Course, first.course_id)
    assert course.length_m == pytest.approx(20_000.0)
    assert 50.0 < course.climbing_m < 1_000.0


def test_a_solve_job_builds_its_problem_once_and_keeps_its_constant_power(
    recorded_runtime, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One solve job rebuilds the stored request (course, profile, options) once: the best
    constant power is found on the course the solve was solved on, and stored with the
    solution. Ridden, it is no faster than the optimum: the `default` preset's finish is within
    0.6 % of it on a course under 3 km (docs/solver.md, "Stated accuracy")."""
    runtime, _ = recorded_runtime
    built = []
    stored_request = solves_service.stored_request

    def counting(**kwargs):
        built.append(kwargs["what"])
        return stored_request(**kwargs)

    monkeypatch.setattr(solves_service, "stored_request", counting)
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = athletes_service.create(
            db_session=db_session, user=coach, name="A", profile=SUBJECT_14
        )
        course = add_course(runtime, db_session, coach, tiny_course_csv())
        row = solves_service.create(
            db_session=db_session, user=coach, athlete_id=athlete.id, course_id=course.id
        )
        db_session.commit()
    assert run_job(runtime.job_context, "solve", row.id) == "done"
    assert built == [f"solve {row.id}"]
    with runtime.session_factory() as db_session:
        done = db_session.get(Solve, row.id)
        power_w = done.constant_power["power_w"]
        assert 0.0 < power_w < SUBJECT_14["cp_w"] + SUBJECT_14["awc_j"] / done.total_time_s
        request = solves_service.request_of(db_session=db_session, solve_id=row.id)
    from pacinglab.physics.simulate import constant_power_plan

    ridden = request.problem.ride(constant_power_plan(request.problem.course, power_w))
    assert ridden.total_time_s >= done.total_time_s * (1.0 - 6e-3)
