"""Demo data: a coach, the paper's Table II subject 14 as an athlete, and a 20 km rolling course.

Idempotent: a second run finds what the first made and changes nothing. The coach's password
is generated on the first run and printed once (only its hash is stored).
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.models import Athlete
from pacinglab.blobs import BlobStore
from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.users import service as users_service

DEMO_COACH_EMAIL = "coach@demo.pacinglab.org"
DEMO_ATHLETE_NAME = "Subject 14 (Table II)"
DEMO_COURSE_NAME = "Demo rolling 20 km"
DEMO_COURSE_FILENAME = "demo-rolling-20km.csv"

SUBJECT_14_PROFILE = {
    "cp_w": 242.0,
    "awc_j": 7841.0,
    "recovery_a": 0.0772,
    "recovery_b_w": 222.5,
    "alpha_per_s": 0.0441,
}
"""Table II of the paper, subject 14: CP (W), AWC (J), a, b (W), alpha (1/s)."""

DEMO_COURSE_LENGTH_M = 20_000.0
DEMO_COURSE_STEP_M = 20.0
DEMO_COURSE_HILLS = ((45.0, 6_000.0, 0.0), (15.0, 1_700.0, 1.1), (6.0, 650.0, 2.3))
"""Rolling hills as sine waves: (amplitude m, wavelength m, phase rad). Their slopes 2π·A/λ add
up to at most 16 %; where they meet, the cleaned course climbs at 14.0 % and descends at 14.6 %."""


@dataclass(frozen=True)
class DemoSeed:
    """What the seed made or found. `password` is None when the coach already existed."""

    coach_id: int
    coach_email: str
    password: str | None
    athlete_id: int
    course_id: int


def demo_course_csv(
    *, length_m: float = DEMO_COURSE_LENGTH_M, step_m: float = DEMO_COURSE_STEP_M
) -> bytes:
    """A rolling course as `distance_m,elevation_m` CSV: 100 m plus a sum of sine hills."""
    distance_m = np.arange(0.0, length_m + step_m / 2, step_m)
    elevation_m = np.full_like(distance_m, 100.0)
    for amplitude_m, wavelength_m, phase in DEMO_COURSE_HILLS:
        elevation_m += amplitude_m * np.sin(2 * math.pi * distance_m / wavelength_m + phase)
    lines = ["distance_m,elevation_m"]
    lines += [f"{d:.1f},{e:.2f}" for d, e in zip(distance_m, elevation_m, strict=True)]
    return ("\n".join(lines) + "\n").encode("ascii")


def seed_demo(
    *,
    db_session: Session,
    blob_store: BlobStore,
    email: str = DEMO_COACH_EMAIL,
    echo: Callable[[str], None] = print,
) -> DemoSeed:
    """Create the demo coach, athlete and course where missing; print the coach's sign-in.

    The caller commits.
    """
    password: str | None = None
    coach = users_service.get_by_email(db_session=db_session, email=email)
    if coach is None:
        password = secrets.token_urlsafe(12)
        coach = users_service.create(
            db_session=db_session, email=email, password=password, role="coach"
        )
        echo(f"demo coach: {coach.email}  password: {password}  (shown once; note it down)")
    else:
        echo(f"demo coach: {coach.email} already exists; its password is unchanged")

    athlete = db_session.scalars(
        select(Athlete).where(Athlete.coach_id == coach.id, Athlete.name == DEMO_ATHLETE_NAME)
    ).first()
    if athlete is None:
        athlete = athletes_service.create(
            db_session=db_session, user=coach, name=DEMO_ATHLETE_NAME, profile=SUBJECT_14_PROFILE
        )
        echo(f"demo athlete: {athlete.name} (id {athlete.id})")

    course = db_session.scalars(
        select(Course).where(Course.owner_id == coach.id, Course.name == DEMO_COURSE_NAME)
    ).first()
    if course is None:
        course = courses_service.create(
            db_session=db_session,
            blob_store=blob_store,
            user=coach,
            filename=DEMO_COURSE_FILENAME,
            data=demo_course_csv(),
            name=DEMO_COURSE_NAME,
        )
        echo(
            f"demo course: {course.name} (id {course.id}), {course.length_m / 1000:.1f} km, "
            f"{course.climbing_m:.0f} m climbing"
        )
    return DemoSeed(
        coach_id=coach.id,
        coach_email=coach.email,
        password=password,
        athlete_id=athlete.id,
        course_id=course.id,
    )
