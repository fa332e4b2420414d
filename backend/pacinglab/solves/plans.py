"""A done solve's plan as a file to ride: the solution merged into segments
(`pacinglab.plans.segment_solution`), ridden in the simulator on the solve's problem (its course,
rider, day, corner caps and start), and written in one of the segment formats
(`pacinglab.plans.files`).

A coach may save an edit of the plan (`save_edit`), which the segment formats then serve in
place of the automatic plan (`plan=edited`, the default once one is saved; `plan=default` the
automatic one), and go back to the automatic plan (`delete_edit`). Each state of the plan has
an entity tag (`plan_tag`: the SHA-256 of the saved segments, or of "automatic"), which a save
or a delete must name in `If-Match`, so that two coaches editing one plan do not overwrite
each other unseen: the write takes the solve's row lock (a no-op UPDATE, which both SQLite and
PostgreSQL lock on) before it compares the tag and writes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy import update
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.models import Athlete
from pacinglab.courses.models import Course
from pacinglab.db.base import utc_now
from pacinglab.errors import (
    Conflict,
    FieldError,
    InputError,
    NotFound,
    PreconditionFailed,
    PreconditionRequired,
)
from pacinglab.plans.files import PlanFileFormat, file_format, ftp_note, plan_file
from pacinglab.plans.names import download_names
from pacinglab.plans.sheet import CardHeading
from pacinglab.solves import service as solves_service
from pacinglab.solves.models import Solve
from pacinglab.solves.plan_state import plan_state, plan_tag, stored_edit
from pacinglab.users.models import User

PLAN_CHOICES = ("edited", "default")
"""The `plan=` of a segment-format download: the saved edit, or the automatic plan."""


@dataclass(frozen=True)
class PlanDownload:
    """A plan file: its bytes or text, its format, for ZWO and MRC what FTP it assumes, and
    its file name, in ASCII and with the names as given (`pacinglab.plans.names`)."""

    body: str | bytes
    format: PlanFileFormat
    ftp_note: str | None
    file_name: str = ""
    original_name: str = ""
    plan: str = "default"


def done_solution(
    *, db_session: Session, user: User, solve_id: int, then: str
) -> tuple[Any, Any, Any]:
    """A done solve's row, its request as stored (`request_of`: the problem it solved) and
    its solution; NotFound when `user` cannot see it, Conflict (naming `then`) while it is
    not done."""
    from pacinglab.solver.result import PacingSolution

    row = solves_service.get_done(db_session=db_session, user=user, solve_id=solve_id, then=then)
    request = solves_service.request_of(db_session=db_session, solve_id=solve_id)
    solution = PacingSolution.from_dict(row.result, source=f"the result of solve {solve_id}")
    return row, request, solution


def segment_plan_file(
    *,
    db_session: Session,
    user: User,
    solve_id: int,
    fmt: str,
    segments: int | None,
    plan_choice: str | None = None,
) -> PlanDownload:
    """The segmented plan of a done solve in format `fmt`: the coach's saved edit where one is
    saved (`plan_choice` None or "edited"), else the automatic plan of at most `segments`
    segments (default: the fewest the road needs, at most one per 1.6 km; `segments-json` with
    the cost curve of other counts). A `segments` count asks for the automatic plan.
    NotFound when `user` cannot see the solve, or for "edited" when no edit is saved;
    Conflict while it is not done, or for "edited" when the saved edit no longer reads;
    FieldError at the query's `segments` for a count the plan cannot be ridden in (it stalls)
    or given with "edited", at its `format` for a course the format cannot draw (GPX and the
    FIT course without positions)."""
    entry = file_format(fmt)
    row, request, solution = done_solution(
        db_session=db_session, user=user, solve_id=solve_id, then="download its plan"
    )
    plan, chosen = chosen_plan(
        row, request, solution, segments=segments, plan_choice=plan_choice,
        cost_curve=fmt == "segments-json",
    )  # fmt: skip
    heading = card_heading(db_session=db_session, row=row, solution=solution)
    try:
        body = plan_file(fmt, plan, request.course, created=row.finished_at, heading=heading)
    except InputError as error:
        raise FieldError(str(error), loc=("format",), part="query") from None
    file_name, original_name = download_names(heading.athlete, heading.course, entry.suffix)
    return PlanDownload(
        body, entry, ftp_note(plan) if entry.ftp_is_cp else None, file_name, original_name, chosen
    )


def chosen_plan(
    row: Solve,
    request: Any,
    solution: Any,
    *,
    segments: int | None = None,
    plan_choice: str | None = None,
    cost_curve: bool = False,
) -> tuple[Any, str]:
    """The plan a download or a comparison is of, and which it is ("edited" or "default"):
    the saved edit unless `plan_choice` is "default" or a `segments` count asks for the
    automatic plan (`segment_plan_file`'s errors)."""
    from pacinglab.plans import segment_solution
    from pacinglab.plans.edits import edited_plan

    if plan_choice is not None and plan_choice not in PLAN_CHOICES:
        raise FieldError(
            f"plan {plan_choice!r} is not one of {', '.join(PLAN_CHOICES)}",
            loc=("plan",),
            part="query",
        )
    saved, unreadable = stored_edit(row)
    if plan_choice == "edited":
        if segments is not None:
            raise FieldError(
                "segments sets the automatic plan's count, and the edited plan has the "
                "segments it was saved with: leave segments out, or ask for plan=default",
                loc=("segments",),
                part="query",
            )
        if unreadable is not None:
            raise Conflict(f"solve {row.id}'s saved plan {unreadable}; save the plan again")
        if saved is None:
            raise NotFound(
                f"solve {row.id} has no edited plan: save one (PUT /solves/{row.id}/plan), "
                "or ask for plan=default"
            )
    if saved is not None and plan_choice != "default" and segments is None:
        try:
            return edited_plan(solution, request.problem, saved), "edited"
        except InputError as error:
            if plan_choice == "edited":
                raise Conflict(
                    f"solve {row.id}'s saved plan can no longer be ridden ({error}); save the "
                    "plan again"
                ) from None
    try:
        plan = segment_solution(solution, request.problem, segments=segments, cost_curve=cost_curve)
    except InputError as error:
        raise FieldError(str(error), loc=("segments",), part="query") from None
    return plan, "default"


def _locked_row(db_session: Session, row: Solve, if_match: str | None) -> None:
    """Take the solve's row lock and check `If-Match` against the plan's tag as it is now:
    PreconditionRequired without it, PreconditionFailed when it names another version."""
    if if_match is None or not if_match.strip():
        raise PreconditionRequired(
            f"say which version of solve {row.id}'s plan this replaces: send If-Match with its "
            f"plan_etag (GET /solves/{row.id}), or If-Match: * to replace whatever is there"
        )
    db_session.execute(
        update(Solve)
        .where(Solve.id == row.id)
        .values(edited_plan=Solve.edited_plan)
        .execution_options(synchronize_session=False)
    )
    db_session.refresh(row)
    current = plan_tag(row)
    named = [tag.strip() for tag in if_match.split(",")]
    if "*" not in named and current not in named:
        raise PreconditionFailed(
            f"solve {row.id}'s plan has changed since you read it (its plan_etag is now "
            f"{current}): read it again (GET /solves/{row.id}) and make your edit on it"
        )


def save_edit(
    *,
    db_session: Session,
    user: User,
    solve_id: int,
    segments: list[tuple[float, float, float, tuple[tuple[float, float], ...]]],
    if_match: str | None,
) -> dict[str, Any]:
    """Save a coach's edit of a done solve's plan (the athlete's coach only), checked and
    ridden as the preview is: the plan state (`plan_state`) with the ride under `ride`.
    Forbidden for an athlete, NotFound, Conflict while not done, FieldError at the body's
    `segments` as the preview; PreconditionRequired / PreconditionFailed for `If-Match`."""
    from pacinglab.plans.edits import EditedSegment, check_edit, edited_plan_and_ride

    row, request, solution = done_solution(
        db_session=db_session, user=user, solve_id=solve_id, then="save an edit of its plan"
    )
    athletes_service.require_coach(user, "edit a plan")
    start_m, end_m = float(solution.distance_m[0]), float(solution.distance_m[-1])
    edit = [EditedSegment(*segment) for segment in segments]
    try:
        checked = check_edit(edit, start_m, end_m)
        _, ride = edited_plan_and_ride(solution, request.problem, checked)
    except InputError as error:
        raise FieldError(str(error), loc=("segments",), part="body") from None
    _locked_row(db_session, row, if_match)
    row.edited_plan = {
        "segments": [segment.to_dict() for segment in checked],
        "saved_at": utc_now().isoformat(),
        "saved_by": user.email,
    }
    db_session.flush()
    return {**plan_state(row), "ride": ride.to_dict()}


def delete_edit(
    *, db_session: Session, user: User, solve_id: int, if_match: str | None
) -> dict[str, Any]:
    """Go back to the automatic plan (the athlete's coach only): the plan state after. A solve
    with no saved edit is answered as it is (nothing to undo); `If-Match` as `save_edit`."""
    row = solves_service.get(db_session=db_session, user=user, solve_id=solve_id)
    athletes_service.require_coach(user, "edit a plan")
    _locked_row(db_session, row, if_match)
    row.edited_plan = None
    db_session.flush()
    return plan_state(row)


def card_heading(*, db_session: Session, row: Any, solution: Any) -> CardHeading:
    """What heads the race card of a done solve: the athlete's and the course's names as
    stored, the solve's race date, and its finish band."""
    athlete = db_session.get(Athlete, row.athlete_id)
    course = db_session.get(Course, row.course_id)
    return CardHeading(
        athlete=athlete.name if athlete is not None else "",
        course=course.name if course is not None else "",
        race_date=row.race_date,
        finish_band_s=solution.finish_band_s,
    )


def step_plan_names(*, db_session: Session, row: Any, fmt: str) -> tuple[str, str]:
    """The file names of a done solve's own steps as `fmt` (csv, json): ASCII and as given."""
    athlete = db_session.get(Athlete, row.athlete_id)
    course = db_session.get(Course, row.course_id)
    return download_names(
        athlete.name if athlete is not None else "",
        course.name if course is not None else "",
        f"steps.{fmt}",
    )


def preview_edit(
    *,
    db_session: Session,
    user: User,
    solve_id: int,
    segments: list[tuple[float, float, float, tuple[tuple[float, float], ...]]],
) -> dict[str, Any]:
    """An edited plan of a done solve, ridden on the solve's problem (`pacinglab.plans.edits`)
    without saving it: its finish and lowest W'. NotFound when `user` cannot see the solve,
    Conflict while it is not done; FieldError at the body's `segments` for an edit that does
    not tile the plan, or whose ride empties W' or stalls."""
    from pacinglab.plans.edits import EditedSegment, check_edit, ride_edit

    _, request, solution = done_solution(
        db_session=db_session, user=user, solve_id=solve_id, then="preview an edit of its plan"
    )
    start_m, end_m = float(solution.distance_m[0]), float(solution.distance_m[-1])
    edit = [EditedSegment(*segment) for segment in segments]
    try:
        checked = check_edit(edit, start_m, end_m)
        ride = ride_edit(request.problem, checked, solution.total_time_s)
    except InputError as error:
        raise FieldError(str(error), loc=("segments",), part="body") from None
    return ride.to_dict()
