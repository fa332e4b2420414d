"""Accounts, athletes, courses, lab tests, solves and job waiting shared by the service tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from sqlalchemy import update
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.models import Athlete
from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.jobs.queue import ThreadJobQueue
from pacinglab.jobs.runtime import Runtime
from pacinglab.labtests import service as labtests_service
from pacinglab.labtests.models import LabTest
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.users import service as users_service
from pacinglab.users.models import User

from support.synthetic import synthetic_three_minute_test
from support.writers import write_csv, write_fit

PASSWORD = "correct horse battery staple"
JOB_TIMEOUT_S = 60.0

SUBJECT_14 = {
    "cp_w": 242.0,
    "awc_j": 7841.0,
    "recovery_a": 0.0772,
    "recovery_b_w": 222.5,
    "alpha_per_s": 0.0441,
}
"""Table II of the paper, subject 14: CP (W), AWC (J), a, b (W), alpha (1/s)."""


def make_user(db_session: Session, email: str, role: str = "coach") -> User:
    """A committed user with the test password."""
    user = users_service.create(db_session=db_session, email=email, password=PASSWORD, role=role)
    db_session.commit()
    return user


def wait_for_jobs(runtime: Runtime) -> None:
    """Block until the thread queue has run every job enqueued so far."""
    assert isinstance(runtime.job_queue, ThreadJobQueue)
    assert runtime.job_queue.wait_idle(JOB_TIMEOUT_S), "jobs did not finish in time"


def link_athlete_user(db_session: Session, coach: User, athlete_id: int, email: str) -> User:
    """The athlete's own account with the test password, made by the coach's invitation
    (`pacinglab.athletes.invitations`); committed."""
    from pacinglab.athletes import invitations
    from pacinglab.users.passwords import hash_password

    _, token = invitations.invite(
        db_session=db_session, user=coach, athlete_id=athlete_id, email=email
    )
    user = invitations.accept(
        db_session=db_session, token=token, password_hash=hash_password(PASSWORD)
    )
    db_session.commit()
    return user


TINY_COURSE_M = 2_000.0


def tiny_course_csv() -> bytes:
    """A 2 km course with one 10 m hill (steps of 20 m)."""
    distance_m = np.arange(0.0, TINY_COURSE_M + 1.0, 20.0)
    elevation_m = 100.0 + 10.0 * np.sin(np.pi * distance_m / TINY_COURSE_M)
    rows = [f"{d:.1f},{e:.3f}" for d, e in zip(distance_m, elevation_m, strict=True)]
    return ("distance_m,elevation_m\n" + "\n".join(rows) + "\n").encode()


def add_course(runtime: Runtime, db_session: Session, user: User, data: bytes) -> Course:
    """A committed course of `user` from the file `data`."""
    row = courses_service.create(
        db_session=db_session,
        blob_store=runtime.blob_store,
        user=user,
        filename="course.csv",
        data=data,
    )
    db_session.commit()
    return row


def queue_solves(runtime: Runtime, count: int) -> list[int]:
    """`count` committed solves of subject 14 on the 2 km course."""
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = athletes_service.create(
            db_session=db_session, user=coach, name="A", profile=SUBJECT_14
        )
        course = add_course(runtime, db_session, coach, tiny_course_csv())
        rows = [
            solves_service.create(
                db_session=db_session, user=coach, athlete_id=athlete.id, course_id=course.id
            )
            for _ in range(count)
        ]
        db_session.commit()
    return [row.id for row in rows]


def claim(runtime: Runtime, solve_id: int) -> None:
    with runtime.session_factory() as db_session:
        assert solves_service.claim(db_session=db_session, solve_id=solve_id)
        db_session.commit()


def set_columns(runtime: Runtime, solve_id: int, **values) -> None:
    with runtime.session_factory() as db_session:
        db_session.execute(update(Solve).where(Solve.id == solve_id).values(**values))
        db_session.commit()


def row(runtime: Runtime, solve_id: int) -> Solve:
    with runtime.session_factory() as db_session:
        return db_session.get(Solve, solve_id)


def three_minute_test_bytes(tmp_path: Path, *, seed: int = 14, fit_file: bool = False) -> bytes:
    """A synthetic 3-minute all-out test of subject 14 (`SUBJECT_14`), as CSV or FIT bytes."""
    truth = (SUBJECT_14["cp_w"], SUBJECT_14["awc_j"], SUBJECT_14["alpha_per_s"])
    time_s, power_w = synthetic_three_minute_test(*truth, seed=seed)
    if fit_file:
        return write_fit(tmp_path / f"3mt-{seed}.fit", time_s, power_w).read_bytes()
    return write_csv(tmp_path / f"3mt-{seed}.csv", time_s, power_w).read_bytes()


def new_athlete(db_session: Session, coach: User, name: str = "Sub 14", **profile) -> Athlete:
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name=name, profile={**SUBJECT_14, **profile}
    )
    db_session.commit()
    return athlete


def stage(
    runtime: Runtime,
    db_session: Session,
    coach: User,
    athlete: Athlete,
    data: bytes,
    *,
    kind: str = "3mt",
    filename: str = "3mt.csv",
) -> LabTest:
    """A lab test created in the session's transaction, not committed."""
    return labtests_service.create(
        db_session=db_session,
        blob_store=runtime.blob_store,
        user=coach,
        athlete_id=athlete.id,
        kind=kind,
        filename=filename,
        data=data,
        max_upload_bytes=runtime.settings.max_upload_bytes,
    )


def upload(runtime: Runtime, db_session: Session, *args: Any, **options: str) -> LabTest:
    """A lab test created as `stage` makes it (coach, athlete, data), and committed."""
    test = stage(runtime, db_session, *args, **options)
    db_session.commit()
    return test


def reload(db_session: Session, test_id: int) -> LabTest:
    db_session.expire_all()
    test = db_session.get(LabTest, test_id)
    assert test is not None
    return test
