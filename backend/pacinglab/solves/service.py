"""Pacing solves: asked for by a coach, computed by a job, read by the coach and the athlete."""

from __future__ import annotations

import copy
import hashlib
import json
import logging
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import date
from typing import Any

from pydantic import ValidationError
from sqlalchemy import select, update
from sqlalchemy.orm import Session

from pacinglab.athlete_profile import AthleteProfile, parse_athlete
from pacinglab.athletes import service as athletes_service
from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.db.base import json_safe, utc_now
from pacinglab.db.engine import defer_job
from pacinglab.db.job_rows import CANCELLABLE_JOB_STATUSES, JobRows
from pacinglab.db.pagination import DEFAULT_PAGE_LIMIT, Page, paginate
from pacinglab.errors import Conflict, FieldError, InputError, NotFound
from pacinglab.jobs.limits import require_queue_room
from pacinglab.solver.request import (
    SOLVER_VERSION,
    SolveRequest,
    changed_options,
    course_fingerprint,
)
from pacinglab.solves.models import Solve
from pacinglab.solves.result_schema import SolutionDocument
from pacinglab.solves.schemas import SolveOptions
from pacinglab.stored import readable_result, unreadable_words
from pacinglab.users.models import User

logger = logging.getLogger(__name__)

JOB_KIND = "solve"
MAX_BATCH_SOLVES = 100


def validate_options(options: dict[str, Any] | None) -> SolveOptions:
    """Solve options with their types checked; FieldError naming the first bad one (its
    values are checked against the athlete and the course by `SolveRequest.validate()`)."""
    try:
        return SolveOptions.model_validate(options or {})
    except ValidationError as error:
        first = error.errors()[0]
        loc = tuple(part if isinstance(part, int) else str(part) for part in first["loc"])
        field = ".".join(str(part) for part in loc) or "options"
        raise FieldError(f"solve option {field}: {first['msg']}", loc=("options", *loc)) from None


def request_for(
    *, course: Course, profile: AthleteProfile, options: dict[str, Any] | None
) -> SolveRequest:
    """The validated solve request of a stored course, an athlete profile and the options;
    FieldError (loc under `options`) naming the first bad option."""
    validated = validate_options(options)
    try:
        return SolveRequest.from_options(
            courses_service.road_course(course),
            profile,
            validated.model_dump(exclude_unset=True),
            course_id=course.id,
        ).validate()
    except FieldError as error:
        raise error.within("options") from None


def create(
    *,
    db_session: Session,
    user: User,
    athlete_id: int,
    course_id: int,
    options: dict[str, Any] | None = None,
    batch_id: str | None = None,
    max_queued: int | None = None,
    rerun_of_solve_id: int | None = None,
    race_date: date | None = None,
) -> Solve:
    """Queue a solve of the athlete on the course (enqueued once the transaction commits).

    Only the athlete's coach asks for solves (Forbidden otherwise); the course must be one they
    can see. Everything the solve would refuse is refused now: FieldError for a bad option
    (`SolveRequest.validate()`: a start speed outside 0.1–30 m/s, a W' balance above the
    athlete's AWC, a re-plan point beyond the course's end, ...). The options are stored as
    validated, every option named.

    A request identical to a done solve the user can see (`find_reusable`) is not solved
    again: the new row is done at once with a copy of that solve's result (`reuse`). Otherwise
    QueueFull when the user would have more than `max_queued` jobs queued (solves, what-if
    runs, lab tests; None: no limit). A rerun (`rerun_of_solve_id`,
    `pacinglab.solves.reruns`) always runs. `race_date`, the day of the race, heads its race
    card.
    """
    athlete = athletes_service.get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="ask for solves"
    )
    course = courses_service.get(db_session=db_session, user=user, course_id=course_id)
    request = request_for(
        course=course, profile=athletes_service.profile_of(athlete), options=options
    )
    row = Solve(
        athlete_id=athlete.id,
        course_id=course.id,
        batch_id=batch_id,
        race_date=race_date,
        options=json_safe(request.options()),
        athlete_profile=dict(athlete.profile),
        status="queued",
        progress=0.0,
        created_by_id=user.id,
        rerun_of_solve_id=rerun_of_solve_id,
    )
    row.request_key = request_key(
        course_id=course.id,
        course_sha256=course_fingerprint(request.course),
        athlete_profile=row.athlete_profile,
        options=row.options,
    )
    earlier = None
    if rerun_of_solve_id is None:
        earlier = find_reusable(db_session=db_session, user=user, row=row, request=request)
    if earlier is not None:
        reuse(row, earlier)
    db_session.add(row)
    db_session.flush()
    if row.status == "queued":
        require_queue_room(
            db_session, user_id=user.id, added=1, limit=max_queued, what="this solve"
        )
        defer_job(db_session, JOB_KIND, row.id)
    return row


def request_key(
    *,
    course_id: int,
    course_sha256: str,
    athlete_profile: dict[str, Any],
    options: dict[str, Any],
    solver_version: str = SOLVER_VERSION,
) -> str:
    """The SHA-256 (hex) of a solve's request in canonical JSON (keys sorted, no spaces): the
    course row and its profile's fingerprint (`course_fingerprint`), the athlete profile
    snapshot, the options as validated and stored, and the solver version. Two requests with
    one key solve the same problem (`find_reusable`)."""
    canonical = json.dumps(
        {
            "course_id": course_id,
            "course_sha256": course_sha256,
            "athlete_profile": athlete_profile,
            "options": options,
            "solver_version": solver_version,
        },
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def find_reusable(
    *, db_session: Session, user: User, row: Solve, request: SolveRequest
) -> Solve | None:
    """The newest done solve `user` can see that solved the same problem as the unsaved `row`
    of `request`: the same course row whose profile has the same fingerprint
    (`course_fingerprint`), the same athlete profile snapshot, the same options as validated,
    and the same solver version (`SOLVER_VERSION`); None when there is none.

    Looked up by `row.request_key` (an indexed column), its result's provenance checked (a
    solve queued under one solver version may have run under the next). Solves asked for
    before request keys existed (NULL) are compared column by column, as before."""
    visible = Solve.athlete_id.in_(athletes_service.visible_athlete_ids(user))
    fingerprint = course_fingerprint(request.course)
    if row.request_key is not None:
        keyed = db_session.scalars(
            select(Solve)
            .where(Solve.request_key == row.request_key, Solve.status == "done", visible)
            .order_by(Solve.id.desc())
        )
        for earlier in keyed:
            if _solved_with(earlier, fingerprint):
                return earlier
    candidates = db_session.execute(
        select(Solve.id, Solve.options, Solve.athlete_profile)
        .where(
            Solve.course_id == row.course_id,
            Solve.status == "done",
            Solve.request_key.is_(None),
            visible,
        )
        .order_by(Solve.id.desc())
    ).all()
    for solve_id, options, athlete_profile in candidates:
        if options != row.options or athlete_profile != row.athlete_profile:
            continue
        earlier = db_session.get(Solve, solve_id)
        if earlier is not None and _solved_with(earlier, fingerprint):
            return earlier
    return None


def _solved_with(earlier: Solve, fingerprint: str) -> bool:
    """Whether a done solve's result was computed by this solver version on the course
    profile of `fingerprint` (its provenance)."""
    provenance = (earlier.result or {}).get("provenance", {})
    return (
        provenance.get("solver_version") == SOLVER_VERSION
        and provenance.get("course", {}).get("sha256") == fingerprint
    )


def reuse(row: Solve, earlier: Solve) -> None:
    """Make `row` done with a copy of `earlier`'s result, its provenance saying so
    (`reused_from_solve_id`). A copy, not a reference: the new solve stays whole when the
    earlier one is deleted, and every reader of a result reads it unchanged."""
    result = copy.deepcopy(earlier.result or {})
    result.setdefault("provenance", {})["reused_from_solve_id"] = earlier.id
    now = utc_now()
    row.status, row.progress, row.result = "done", 1.0, result
    row.started_at = row.finished_at = now


def create_batch(
    *,
    db_session: Session,
    user: User,
    pairs: Sequence[tuple[int, int]],
    options: dict[str, Any] | None = None,
    pair_options: Sequence[dict[str, Any] | None] | None = None,
    max_queued: int | None = None,
    race_date: date | None = None,
) -> list[Solve]:
    """Queue one solve per (athlete_id, course_id) pair, all with one `batch_id` and the
    batch's `options`, each pair's own `pair_options` (one per pair, or None) merged over
    them: a key of the pair's wins. Each pair is validated as the one request it makes; a
    FieldError names the pair, its `loc` under `("pairs", index)` when the bad key is the
    pair's own. Nothing is queued if any pair is refused (the caller rolls back), nor when
    the batch's solves to run (each one counts; those reused from done solves do not) would
    give the user more than `max_queued` solves and lab tests queued (QueueFull). Every solve
    of the batch has the `race_date`."""
    if not pairs:
        raise InputError("a batch needs at least one (athlete, course) pair")
    if len(pairs) > MAX_BATCH_SOLVES:
        raise FieldError(
            f"a batch has at most {MAX_BATCH_SOLVES} solves; got {len(pairs)}", loc=("pairs",)
        )
    if pair_options is not None and len(pair_options) != len(pairs):
        raise InputError(
            f"a batch of {len(pairs)} pairs has {len(pair_options)} sets of pair options"
        )
    batch_id = uuid.uuid4().hex
    rows = []
    for index, (athlete_id, course_id) in enumerate(pairs):
        own = dict((pair_options or [None] * len(pairs))[index] or {})
        try:
            row = create(
                db_session=db_session,
                user=user,
                athlete_id=athlete_id,
                course_id=course_id,
                options={**(options or {}), **own},
                batch_id=batch_id,
                race_date=race_date,
            )
        except FieldError as error:
            where = f"pairs[{index}] (athlete {athlete_id} on course {course_id})"
            message = f"{where}: {error}"
            if error.loc[:1] == ("options",) and error.loc[1:2] and error.loc[1] in own:
                raise error.within("pairs", index, message=message) from None
            raise error.within(message=message) from None
        rows.append(row)
    added = sum(row.status == "queued" for row in rows)
    require_queue_room(
        db_session, user_id=user.id, added=added, limit=max_queued, what=f"{added} solves"
    )
    return rows


def get(*, db_session: Session, user: User, solve_id: int) -> Solve:
    """A solve of an athlete `user` may see; NotFound otherwise."""
    row = db_session.scalars(
        select(Solve).where(
            Solve.id == solve_id, Solve.athlete_id.in_(athletes_service.visible_athlete_ids(user))
        )
    ).first()
    if row is None:
        raise NotFound(f"no solve {solve_id} among the solves you can see")
    return row


def list_solves(
    *,
    db_session: Session,
    user: User,
    athlete_id: int | None = None,
    course_id: int | None = None,
    batch_id: str | None = None,
    status: str | None = None,
    limit: int = DEFAULT_PAGE_LIMIT,
    offset: int = 0,
) -> Page[Solve]:
    """The solves `user` may see, newest first, optionally of one athlete, course, batch or
    status."""
    query = select(Solve).where(Solve.athlete_id.in_(athletes_service.visible_athlete_ids(user)))
    if athlete_id is not None:
        query = query.where(Solve.athlete_id == athlete_id)
    if course_id is not None:
        query = query.where(Solve.course_id == course_id)
    if batch_id is not None:
        query = query.where(Solve.batch_id == batch_id)
    if status is not None:
        if status not in CANCELLABLE_JOB_STATUSES:
            known = ", ".join(CANCELLABLE_JOB_STATUSES)
            raise InputError(f"status {status!r} is not one of {known}")
        query = query.where(Solve.status == status)
    return paginate(db_session, query.order_by(Solve.id.desc()), limit=limit, offset=offset)


def get_done(*, db_session: Session, user: User, solve_id: int, then: str) -> Solve:
    """A done solve `user` may see (NotFound otherwise); Conflict while it is not done, saying
    what they can do `then` ("download its plan")."""
    row = get(db_session=db_session, user=user, solve_id=solve_id)
    if row.status != "done" or row.result is None:
        raise Conflict(f"solve {solve_id} is {row.status}; {then} once it is done")
    error = readable_result(SolutionDocument, row.result, kind="solve", row_id=solve_id)
    if error is not None:
        raise Conflict(
            f"{unreadable_words('solve', solve_id, error)} (POST /solves/{solve_id}/rerun), "
            f"then {then}"
        )
    return row


def delete(*, db_session: Session, user: User, solve_id: int) -> None:
    """Delete a solve (the athlete's coach only)."""
    row = get(db_session=db_session, user=user, solve_id=solve_id)
    athletes_service.require_coach(user, "delete solves")
    db_session.execute(
        update(Solve)
        .where(Solve.rerun_of_solve_id == solve_id)
        .values(rerun_of_solve_id=None)
        .execution_options(synchronize_session=False)
    )
    db_session.delete(row)
    db_session.flush()


def cancel(*, db_session: Session, user: User, solve_id: int) -> Solve:
    """Cancel a queued or running solve (the athlete's coach only): status cancelled, the row
    kept without a result. A cancelled solve is returned as it is; Conflict for a done or
    failed one, which has nothing left to cancel. A running job sees the status at its next
    progress report and stops (`pacinglab.jobs.runner`), and writes nothing."""
    row = get(db_session=db_session, user=user, solve_id=solve_id)
    athletes_service.require_coach(user, "cancel solves")
    if row.status == "cancelled":
        return row
    outcome = db_session.execute(
        update(Solve)
        .where(Solve.id == solve_id, Solve.status.in_(("queued", "running")))
        .values(status="cancelled", finished_at=utc_now())
        .execution_options(synchronize_session=False)
    )
    db_session.refresh(row)
    if outcome.rowcount != 1:
        kept = "its solution stays" if row.status == "done" else "its reason stays"
        raise Conflict(
            f"solve {solve_id} is {row.status}, so there is nothing left to cancel ({kept}); "
            "only a queued or running solve can be cancelled"
        )
    return row


def cancel_or_delete(
    *, db_session: Session, user: User, solve_id: int, remove: bool, cancel_only: bool
) -> None:
    """`DELETE /solves/{id}`: cancel a queued or running solve (`cancel`), delete a finished
    one (`delete`); `cancel_only` never deletes, `remove` always does."""
    if remove:
        delete(db_session=db_session, user=user, solve_id=solve_id)
        return
    row = get(db_session=db_session, user=user, solve_id=solve_id)
    if cancel_only or row.status in ("queued", "running"):
        cancel(db_session=db_session, user=user, solve_id=solve_id)
    else:
        delete(db_session=db_session, user=user, solve_id=solve_id)


def claim(*, db_session: Session, solve_id: int) -> bool:
    """Mark a queued solve running with progress 0; False when it is not queued."""
    claimed = JobRows(Solve).claim(db_session, solve_id)
    if claimed:
        db_session.execute(
            update(Solve)
            .where(Solve.id == solve_id)
            .values(progress=0.0)
            .execution_options(synchronize_session=False)
        )
    return claimed


def request_of(*, db_session: Session, solve_id: int) -> SolveRequest:
    """The request of a stored solve: its course (rebuilt from the stored profile), the athlete
    profile snapshot taken when it was asked for, and its options."""
    row = db_session.get(Solve, solve_id)
    if row is None:
        raise NotFound(f"no solve {solve_id}")
    return stored_request(db_session=db_session, row=row, what=f"solve {solve_id}")


def stored_request(*, db_session: Session, row: Any, what: str) -> SolveRequest:
    """The request a stored job row asked for (a solve, a what-if run: its `course_id`,
    `athlete_profile` snapshot and `options`), its course rebuilt from the stored profile;
    NotFound naming `what` when the course was deleted. The options are stored with every
    name, so those away from their defaults count as given (`changed_options`)."""
    course_row = db_session.get(Course, row.course_id)
    if course_row is None:
        raise NotFound(f"{what}: its course was deleted")
    profile = parse_athlete(row.athlete_profile, source=f"athlete profile of {what}")
    return request_for(course=course_row, profile=profile, options=changed_options(row.options))


@dataclass(frozen=True)
class ComputedSolve:
    """What a solve's job found, to store (`record_result`): the solution document and the
    best constant power on the same problem (`constant_power_document`; None where finding it
    failed unexpectedly, and then its first read finds it)."""

    document: dict[str, Any]
    constant_power: dict[str, Any] | None


def compute(
    *, db_session: Session, solve_id: int, progress: Callable[[float], None] | None = None
) -> ComputedSolve:
    """The solution document of a stored solve (`SolveRequest.solution_document`: with its
    provenance, and the `wind` object where the solve has a wind), reporting progress from 0
    to 1, and the best constant power on its problem, found on the course already built. The
    session's read transaction ends before the solve starts, so that a long solve holds no
    database snapshot. InputError for a course the athlete cannot finish (naming where)."""
    request = request_of(db_session=db_session, solve_id=solve_id)
    db_session.rollback()
    document = request.solution_document(request.solve(progress))
    try:
        constant_power: dict[str, Any] | None = constant_power_document(request)
    except Exception:  # the solution is kept; its first read finds the baseline instead
        logger.exception("the best constant power of solve %d was not found", solve_id)
        constant_power = None
    return ComputedSolve(document, constant_power)


def set_progress(*, db_session: Session, solve_id: int, progress: float) -> bool:
    """Write the progress (clipped to 0–1) of a running solve; False when it is not running
    (cancelled or deleted), and then nothing is written."""
    outcome = db_session.execute(
        update(Solve)
        .where(Solve.id == solve_id, Solve.status == "running")
        .values(progress=min(max(float(progress), 0.0), 1.0))
        .execution_options(synchronize_session=False)
    )
    return outcome.rowcount == 1


def constant_power_document(request: Any) -> dict[str, Any]:
    """The best constant power on a solve's problem (`pacinglab.solver.baselines`), held to
    the bound the solve was held to, as stored with the solve: {"power_w", "limited_by",
    "note"}; {"note"} saying why where there is none (a re-plan from mid-course, a course no
    constant power rides)."""
    from pacinglab.solver.baselines import constant_power_within

    if request.from_distance_m > 0:
        return {
            "note": "no best constant power: the solve re-plans from "
            f"{request.from_distance_m / 1000:.2f} km, and a constant power rides from the start"
        }
    try:
        baseline, note = constant_power_within(
            request.problem,
            max_avg_power_w=request.max_avg_power_w,
            target_time_s=request.target_time_s,
        )
    except InputError as error:
        return {"note": f"no best constant power: {error}"}
    return {"power_w": baseline.power_w, "limited_by": baseline.limited_by, "note": note}


def record_result(*, db_session: Session, solve_id: int, result: ComputedSolve) -> Solve:
    """Store a finished solve: status done, progress 1, the solution document and the best
    constant power beside it (`compute`). Only over a running row: NotFound when it was
    cancelled or deleted meanwhile, and nothing is written."""
    constant_power = result.constant_power
    outcome = db_session.execute(
        update(Solve)
        .where(Solve.id == solve_id, Solve.status == "running")
        .values(
            status="done",
            progress=1.0,
            result=json_safe(result.document),
            constant_power=None if constant_power is None else json_safe(constant_power),
            error=None,
            finished_at=utc_now(),
        )
        .execution_options(synchronize_session=False)
    )
    if outcome.rowcount != 1:
        raise NotFound(f"no running solve {solve_id}: it was cancelled or deleted")
    row = db_session.get(Solve, solve_id)
    db_session.refresh(row)
    return row
