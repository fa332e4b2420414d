"""A recorded ride against the optimal plan of a solve on the same course.

The plan is the solve's stored solution; the ride is a `ride` lab test of the solve's athlete,
read again from its stored file and mapped onto the solve's course by distance
(`RideTrace.from_recording`), its W' balance from the athlete's physiology as the solve had it.
`compare_rides` gives the time lost per kilometre and its reasons.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sqlalchemy.orm import Session

from pacinglab.athlete_profile import parse_athlete, physiology_of
from pacinglab.blobs import BlobStore
from pacinglab.courses import service as courses_service
from pacinglab.errors import FieldError, InputError
from pacinglab.labtests import service as labtests_service
from pacinglab.solves.models import Solve
from pacinglab.users.models import User

if TYPE_CHECKING:
    from pacinglab.analysis.traces import RideTrace

LABELS = ("optimal", "self-paced")


def compare_with_ride(
    *,
    db_session: Session,
    blob_store: BlobStore,
    user: User,
    solve_id: int,
    ride_test_id: int,
    segments: int | None = None,
) -> dict[str, Any]:
    """The comparison document (`RideComparison.to_dict()`) of a ride against a done solve,
    with `segments`: the ride against each segment of the solve's plan (the coach's saved
    edit where one is saved; the automatic plan's, of at most `segments` of them when a count
    is given), `pacinglab.analysis.plan_splits`, and `plan` saying which ("edited",
    "default").

    NotFound when `user` cannot see the solve or the test; Conflict when the solve is not done;
    InputError when the test is not a ride of the solve's athlete, its file has no power, or
    the ride does not cover the solve's course; FieldError at the query's `segments` for a
    count the plan cannot be ridden in.
    """
    from pacinglab.analysis.compare import compare_rides
    from pacinglab.analysis.plan_splits import plan_splits
    from pacinglab.analysis.traces import RideTrace
    from pacinglab.solves.plans import chosen_plan, done_solution

    solve, request, solution = done_solution(
        db_session=db_session, user=user, solve_id=solve_id, then="compare a ride"
    )
    course = request.course  # `recorded_ride` checks that `user` may see it
    recorded = recorded_ride(
        db_session=db_session,
        blob_store=blob_store,
        user=user,
        solve=solve,
        ride_test_id=ride_test_id,
    )
    comparison = compare_rides(
        RideTrace.from_solution(solution),
        recorded,
        labels=LABELS,
        course=course,
        mode="trainer" if on_trainer(solve) else "road",
    )
    document = comparison.to_dict()
    try:
        plan, document["plan"] = chosen_plan(solve, request, solution, segments=segments)
    except FieldError as error:
        if segments is not None:  # the count asked for cannot be ridden: say so at it
            raise
        document["plan"] = "default"
        document["segments"] = []
        document["notes"].append(f"{error}: the ride is not compared segment by segment")
        return document
    document["segments"] = [split.to_dict() for split in plan_splits(plan.segments, recorded)]
    return document


def compare_solves(
    *, db_session: Session, user: User, solve_id: int, other_id: int
) -> dict[str, Any]:
    """Two done solves of one course side by side: the comparison document of the other
    solve's plan against this one's (`compare_rides` of both solutions: the finish of each,
    the time lost per kilometre with its reason, both on a 100 m grid), with `solves`, the
    two solves as {"id", "athlete_id", "athlete_name", "total_time_s", "trainer"}; e.g. two
    athletes on one course, or one athlete before and after a change of CP.

    NotFound when `user` cannot see either; Conflict when one is not done; FieldError at the
    query's `other_id` for the solve itself, a solve of another course, or one whose plan does
    not cover this one's distances (a re-plan from mid-course).
    """
    from pacinglab.analysis.compare import compare_rides
    from pacinglab.analysis.traces import RideTrace
    from pacinglab.athletes import service as athletes_service
    from pacinglab.solves.plans import done_solution

    if other_id == solve_id:
        raise _not_this_solve(f"solve {other_id} is this solve: give another solve's id")
    solve, request, solution = done_solution(
        db_session=db_session, user=user, solve_id=solve_id, then="compare it with another"
    )
    other, _, other_solution = done_solution(
        db_session=db_session, user=user, solve_id=other_id, then="compare it with another"
    )
    if other.course_id != solve.course_id:
        raise _not_this_solve(
            f"solve {other_id} is of course {other.course_id}, not of solve {solve_id}'s "
            f"course {solve.course_id}: compare two solves of one course"
        )
    labels = (f"plan of solve {solve_id}", f"plan of solve {other_id}")
    both_on_trainer = on_trainer(solve) and on_trainer(other)
    try:
        comparison = compare_rides(
            RideTrace.from_solution(solution),
            RideTrace.from_solution(other_solution),
            labels=labels,
            course=request.course,
            mode="trainer" if both_on_trainer else "road",
        )
    except InputError as error:
        raise _not_this_solve(f"solve {other_id} cannot be compared: {error}") from None
    document = comparison.to_dict()
    if on_trainer(solve) != on_trainer(other):
        document["notes"].append(
            "one solve is for a trainer and the other for the road: their times differ by the "
            "drag the trainer does not model, as well as by the pacing"
        )
    document["solves"] = [
        {
            "id": row.id,
            "athlete_id": row.athlete_id,
            "athlete_name": athletes_service.get(
                db_session=db_session, user=user, athlete_id=row.athlete_id
            ).name,
            "total_time_s": float(ridden.total_time_s),
            "trainer": on_trainer(row),
        }
        for row, ridden in ((solve, solution), (other, other_solution))
    ]
    return document


def _not_this_solve(message: str) -> FieldError:
    """The refusal of the query's `other_id`."""
    return FieldError(message, loc=("other_id",), part="query")


def on_trainer(solve: Solve) -> bool:
    """Whether the solve was solved for a trainer (its `trainer` option): a ride compared with
    it is then a trainer ride, mapped onto the course by the trainer's distance."""
    return bool((solve.options or {}).get("trainer", False))


def recorded_ride(
    *, db_session: Session, blob_store: BlobStore, user: User, solve: Solve, ride_test_id: int
) -> RideTrace:
    """A `ride` lab test of the solve's athlete as a ride of the solve's course, its W'
    balance from the athlete's physiology as the solve had it.

    NotFound when `user` cannot see the test; FieldError at the query's `ride_test_id` when it
    is not a ride of the solve's athlete, its file has no power, or the ride does not cover
    the solve's course.
    """
    from pacinglab.analysis.traces import RideTrace
    from pacinglab.io import read_activity_bytes

    test = labtests_service.get(db_session=db_session, user=user, test_id=ride_test_id)
    if test.kind != "ride":
        raise _not_this_ride(
            f"lab test {ride_test_id} is a {test.kind} test; compare a test uploaded as a ride"
        )
    if test.athlete_id != solve.athlete_id:
        raise _not_this_ride(
            f"lab test {ride_test_id} is a ride of another athlete than solve {solve.id}'s"
        )
    course_row = courses_service.get(db_session=db_session, user=user, course_id=solve.course_id)
    course = courses_service.road_course(course_row)
    profile = parse_athlete(solve.athlete_profile, source=f"athlete profile of solve {solve.id}")
    series = read_activity_bytes(blob_store.read(test.blob_sha256), test.filename)
    try:
        return RideTrace.from_recording(
            series, course, physiology=physiology_of(profile), trainer=on_trainer(solve)
        )
    except InputError as error:
        raise _not_this_ride(
            f"lab test {ride_test_id} ({test.filename}) is not a ride of course "
            f"{course_row.name!r}: {error}"
        ) from None


def _not_this_ride(message: str) -> FieldError:
    """The refusal of the query's `ride_test_id`."""
    return FieldError(message, loc=("ride_test_id",), part="query")
