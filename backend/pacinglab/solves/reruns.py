"""Reruns: a done solve solved again with today's solver and the athlete's current profile,
and what changed between the two.

A rerun keeps the recorded request's course row (the course version that was solved: its
profile's fingerprint must still be the recorded one), its options as validated and its race
date; the solver version and the athlete profile are today's. A rerun always runs: it is never
answered with a copy of an identical done solve (`service.find_reusable`), since its point is
to solve the problem again.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.courses import service as courses_service
from pacinglab.errors import Conflict, NotFound
from pacinglab.solver.request import course_fingerprint
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.users.models import User


def rerun(
    *, db_session: Session, user: User, solve_id: int, max_queued: int | None = None
) -> Solve:
    """Queue a new solve of a done solve's recorded request (its course row and options) with
    today's solver and the athlete's current profile, `rerun_of_solve_id` naming the original.

    NotFound for a solve `user` cannot see; Forbidden unless they are the athlete's coach;
    Conflict when the original has no stored request (not done: queued, running, failed or
    cancelled) or its course no longer has the profile that was solved; FieldError when a
    recorded option no longer fits the current profile (a `w0_j` above a lowered AWC);
    QueueFull as for any solve.
    """
    solves_service.get(db_session=db_session, user=user, solve_id=solve_id)
    athletes_service.require_coach(user, "solve a solve again")
    original = solves_service.get_done(
        db_session=db_session, user=user, solve_id=solve_id, then="solve it again"
    )
    recorded = (original.result or {}).get("provenance", {}).get("course", {})
    if not recorded.get("sha256"):
        raise Conflict(f"solve {solve_id} has no recorded request to solve again")
    course = courses_service.get(db_session=db_session, user=user, course_id=original.course_id)
    if course_fingerprint(courses_service.road_course(course)) != recorded["sha256"]:
        raise Conflict(
            f"course {course.id} no longer has the profile solve {solve_id} solved; ask for "
            "a new solve on it instead"
        )
    return solves_service.create(
        db_session=db_session,
        user=user,
        athlete_id=original.athlete_id,
        course_id=original.course_id,
        options=original.options,
        max_queued=max_queued,
        rerun_of_solve_id=original.id,
        race_date=original.race_date,
    )


def changes_of(*, db_session: Session, user: User, solve_id: int) -> dict[str, Any]:
    """A rerun beside its original: the finish time of each (s, null until done), the
    difference (rerun − original, s), the solver version of each, and each athlete profile key
    whose value differs (`old` → `new`). NotFound for a solve that is not a rerun."""
    rerun_row = solves_service.get(db_session=db_session, user=user, solve_id=solve_id)
    if rerun_row.rerun_of_solve_id is None:
        raise NotFound(
            f"solve {solve_id} is not a rerun of another solve (or its original was deleted); "
            f"POST /solves/{solve_id}/rerun solves it again"
        )
    original = solves_service.get(
        db_session=db_session, user=user, solve_id=rerun_row.rerun_of_solve_id
    )
    old_profile, new_profile = original.athlete_profile, rerun_row.athlete_profile
    profile_changes = [
        {"key": key, "old": old_profile.get(key), "new": new_profile.get(key)}
        for key in sorted(set(old_profile) | set(new_profile))
        if old_profile.get(key) != new_profile.get(key)
    ]
    old_version, new_version = _solver_version(original), _solver_version(rerun_row)
    times = (original.total_time_s, rerun_row.total_time_s)
    return {
        "solve_id": rerun_row.id,
        "rerun_of_solve_id": original.id,
        "original": _side(original),
        "rerun": _side(rerun_row),
        "difference_s": None if None in times else times[1] - times[0],
        "solver_version_changed": (
            None if new_version is None or old_version is None else new_version != old_version
        ),
        "profile_changes": profile_changes,
    }


def _solver_version(row: Solve) -> str | None:
    return (row.result or {}).get("provenance", {}).get("solver_version")


def _side(row: Solve) -> dict[str, Any]:
    return {
        "solve_id": row.id,
        "status": row.status,
        "total_time_s": row.total_time_s,
        "solver_version": _solver_version(row),
    }
