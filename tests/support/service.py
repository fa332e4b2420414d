"""Accounts, athlete data and job waiting shared by the service tests."""

from __future__ import annotations

from sqlalchemy.orm import Session

from pacinglab.jobs.queue import ThreadJobQueue
from pacinglab.jobs.runtime import Runtime
from pacinglab.users import service as users_service
from pacinglab.users.models import User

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
