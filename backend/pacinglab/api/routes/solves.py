"""Solves: optimal pacing of an athlete on a course, queued here and computed by the job
queue; their plans and a comparison with a recorded ride."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Header, Query, Response, status

from pacinglab.api.deps import BlobStoreDep, CurrentUser, SessionDep, SettingsDep
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.links import located, set_location
from pacinglab.api.pagination import Page, PageDep, page_of
from pacinglab.api.params import SolveId, id_query
from pacinglab.api.problems import error_responses
from pacinglab.api.schemas import (
    PlanRead,
    PlanStep,
    RideComparisonRead,
    SegmentPlanRead,
    SolveBatchCreate,
    SolveBatchRead,
    SolveComparisonRead,
    SolveCreate,
)
from pacinglab.db.job_rows import CancellableJobStatus
from pacinglab.errors import FieldError
from pacinglab.plans.names import content_disposition
from pacinglab.plans.segments import MAX_PLAN_SEGMENTS
from pacinglab.solves import service as solves_service
from pacinglab.solves.comparison import compare_solves, compare_with_ride
from pacinglab.solves.exports import PLAN_COLUMNS, PLAN_FORMATS, plan_csv, plan_steps
from pacinglab.solves.plans import (
    PLAN_CHOICES,
    delete_edit,
    preview_edit,
    save_edit,
    segment_plan_file,
    step_plan_names,
)
from pacinglab.solves.reruns import changes_of, rerun
from pacinglab.solves.schemas import (
    PlanEditBody,
    PlanPreviewRead,
    PlanSavedRead,
    PlanStateRead,
    SolveChangesRead,
    SolveRead,
    SolveSummary,
    StrategiesRead,
)
from pacinglab.solves.strategies import strategies_of

router = APIRouter(
    prefix="/solves",
    tags=["solves"],
    route_class=ETagRoute,
    responses=error_responses(401, 500),
)

CSV_MEDIA_TYPE = "text/csv"
PLAN_HEADER = "PacingLab-Plan"
"""The header of a segment-format plan saying which plan it is: edited or default."""
FTP_HEADER = "PacingLab-FTP"
"""The header of a ZWO or MRC plan saying which FTP its fractions refer to: FTP = CP."""

PlanFormatName = Literal[tuple(entry["format"] for entry in PLAN_FORMATS)]  # type: ignore[valid-type]
"""The `?format=` names: those `plan_formats` lists (`pacinglab.solves.exports.PLAN_FORMATS`)."""
_FORMAT_LIST = "; ".join(
    f"`{entry['format']}` {entry['label']} ({entry['media_type']})" for entry in PLAN_FORMATS
)
PLAN_DESCRIPTION = f"""The plan of a done solve, as an attachment in one of the formats the
solve document's `plan_formats` lists: {_FORMAT_LIST}.

`csv` and `json` are the solution's own steps, one row per step: the step's start distance
(from the course start), the power held over the step, and the speed, elapsed
time and W' balance at the step's start, and the control's mode; the CSV's header is exactly
`{",".join(PLAN_COLUMNS)}` (itself a plan file for `pacinglab simulate --plan`).

Every other format is the solution merged into at most `segments` segments (default: the
fewest the road needs, none under 30 s, at most one per 1.6 km; 1 to {MAX_PLAN_SEGMENTS}),
ridden in the simulator on the solve's course, rider and day, each with a target, a range
and a cue, as `pacinglab plan` writes it. Once a coach has saved an edit of the plan
(`PUT /solves/{{id}}/plan`) those formats serve the edit (`plan=edited`, the default then;
`plan=default` the automatic plan; a `segments` count asks for the automatic plan), and the
`{PLAN_HEADER}` header says which plan a file is.
ZWO and MRC powers are fractions of FTP written with FTP = CP: the file's description says so,
and so does the `{FTP_HEADER}` header. GPX and the FIT course need a course with positions.

409 while the solve is not done; 422 for an unknown format, a `segments` out of range or given
with `csv`/`json`, or a course without positions for `gpx`/`fitcourse`."""


@router.post(
    "",
    response_model=SolveRead,
    status_code=status.HTTP_202_ACCEPTED,
    responses={
        **located(202, "the solve, its progress and result"),
        **error_responses(403, 404, 422, 429),
    },
    summary="Ask for a solve",
)
def create_solve(
    body: SolveCreate,
    user: CurrentUser,
    db_session: SessionDep,
    settings: SettingsDep,
    response: Response,
) -> SolveRead:
    """Queue the optimal pacing of one of your athletes on a course you can see (coaches
    only); poll `GET /solves/{id}` for `status` and `progress`. A request identical to a
    done solve you can see (same course version, athlete profile, options and solver
    version) is answered done at once with a copy of its result, whose
    `provenance.reused_from_solve_id` names it. 429 with `Retry-After` when you already have
    `PACINGLAB_MAX_QUEUED_PER_COACH` solves, what-if runs and lab tests queued."""
    row = solves_service.create(
        db_session=db_session,
        user=user,
        athlete_id=body.athlete_id,
        course_id=body.course_id,
        options=body.options.model_dump(),
        max_queued=settings.max_queued_per_coach,
        race_date=body.race_date,
    )
    set_location(response, f"/solves/{row.id}")
    return SolveRead.model_validate(row)


@router.post(
    "/batch",
    response_model=SolveBatchRead,
    status_code=status.HTTP_202_ACCEPTED,
    responses=error_responses(403, 404, 422, 429),
    summary="Ask for a batch of solves",
)
def create_batch(
    body: SolveBatchCreate, user: CurrentUser, db_session: SessionDep, settings: SettingsDep
) -> SolveBatchRead:
    """Queue one solve per (athlete, course) pair, all with one `batch_id` (list them with
    `GET /solves?batch_id=`) and the batch's `options`, a pair's own `options` merged over
    them (its keys win). Each pair is checked as the solve it asks for: a bad option of pair
    1's own is a 422 whose `errors[0].loc` is `["body", "pairs", 1, "options", key]`, one of
    the batch's that pair 1 cannot take is at `["body", "options", key]`, the detail naming the
    pair. If any pair is refused, none is queued; nor when its solves would take you past
    `PACINGLAB_MAX_QUEUED_PER_COACH` queued solves and lab tests (429 with `Retry-After`; each
    solve counts)."""
    rows = solves_service.create_batch(
        db_session=db_session,
        user=user,
        pairs=[(pair.athlete_id, pair.course_id) for pair in body.pairs],
        options=body.options.model_dump(),
        pair_options=[pair.options_given() for pair in body.pairs],
        max_queued=settings.max_queued_per_coach,
        race_date=body.race_date,
    )
    return SolveBatchRead(
        batch_id=rows[0].batch_id or "",
        solves=[SolveSummary.model_validate(row) for row in rows],
    )


@router.post(
    "/{solve_id}/rerun",
    response_model=SolveRead,
    status_code=status.HTTP_202_ACCEPTED,
    responses={
        **located(202, "the new solve, its progress and result"),
        **error_responses(403, 404, 409, 422, 429),
    },
    summary="Solve a done solve again",
)
def rerun_solve(
    solve_id: SolveId,
    user: CurrentUser,
    db_session: SessionDep,
    settings: SettingsDep,
    response: Response,
) -> SolveRead:
    """Queue a new solve of a done solve's recorded request with today's solver version and
    the athlete's current profile; the course version (the same course row, whose profile
    must still be the one solved) and the options stay the recorded ones. The new solve's
    `rerun_of_solve_id` names the original; it always runs, even when nothing changed (it is
    never answered with a copy of an identical done solve). Coaches only, as for a new solve.
    409 when the original is not done (it has no recorded request) or its course's profile
    changed; 422 when a recorded option no longer fits the current profile; 429 as for
    `POST /solves`. `GET /solves/{id}/changes` sets the two side by side."""
    row = rerun(
        db_session=db_session,
        user=user,
        solve_id=solve_id,
        max_queued=settings.max_queued_per_coach,
    )
    set_location(response, f"/solves/{row.id}")
    return SolveRead.model_validate(row)


@router.get(
    "/{solve_id}/changes",
    response_model=SolveChangesRead,
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="A rerun beside the solve it solved again",
)
def read_changes(solve_id: SolveId, user: CurrentUser, db_session: SessionDep) -> SolveChangesRead:
    """A rerun and its original side by side: the finish time of each, the difference
    (rerun − original, s; null until both are done), each one's solver version and whether it
    changed, and every athlete profile key whose value differs (old → new). 404 for a solve
    that is not a rerun."""
    document = changes_of(db_session=db_session, user=user, solve_id=solve_id)
    return SolveChangesRead.model_validate(document)


@router.get(
    "",
    response_model=Page[SolveSummary],
    responses={**NOT_MODIFIED, **error_responses(422)},
    summary="List solves",
)
def list_solves(
    user: CurrentUser,
    db_session: SessionDep,
    page: PageDep,
    athlete_id: Annotated[int | None, id_query("Only this athlete's solves.")] = None,
    course_id: Annotated[int | None, id_query("Only solves on this course.")] = None,
    batch_id: Annotated[str | None, Query(description="Only the solves of one batch.")] = None,
    status_: Annotated[
        CancellableJobStatus | None,
        Query(alias="status", description="Only solves in this state."),
    ] = None,
) -> Page[SolveSummary]:
    """The solves of the athletes you can see, newest first, without their solutions."""
    rows = solves_service.list_solves(
        db_session=db_session,
        user=user,
        athlete_id=athlete_id,
        course_id=course_id,
        batch_id=batch_id,
        status=status_,
        limit=page.limit,
        offset=page.offset,
    )
    return page_of(rows, SolveSummary.model_validate)


@router.get(
    "/{solve_id}",
    response_model=SolveRead,
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="Read a solve",
)
def read_solve(solve_id: SolveId, user: CurrentUser, db_session: SessionDep) -> SolveRead:
    """A solve: `status` (queued, running, done, failed), `progress` from 0 to 1, `error` when
    it failed, and once done `result`, the solution document (`pacinglab.solution` v1:
    total_time_s and the arrays distance_m, power_w, speed_mps, w_j, time_s, mode)."""
    return SolveRead.model_validate(
        solves_service.get(db_session=db_session, user=user, solve_id=solve_id)
    )


@router.get(
    "/{solve_id}/plan",
    response_model=PlanRead | SegmentPlanRead,
    responses={
        **NOT_MODIFIED,
        200: {
            "description": "The plan as an attachment, in the format asked for.",
            "content": {
                entry["media_type"]: {"schema": {"type": "string"}}
                for entry in PLAN_FORMATS
                if entry["media_type"] != "application/json"
            },
        },
        **error_responses(404, 409, 422),
    },
    summary="Download a solve's plan",
    description=PLAN_DESCRIPTION,
)
def read_plan(
    solve_id: SolveId,
    user: CurrentUser,
    db_session: SessionDep,
    format_: Annotated[
        PlanFormatName,
        Query(
            alias="format",
            description="One of the solve's plan_formats. gpx and fitcourse draw the route: for "
            "a course without positions they are refused (422).",
        ),
    ] = "csv",
    segments: Annotated[
        int | None,
        Query(
            ge=1,
            le=MAX_PLAN_SEGMENTS,
            description="At most this many segments. Not for csv and json, the steps: with "
            "either format (csv is the default) it is refused (422), as is a count the plan "
            "cannot be ridden in (it stalls: ask for more).",
        ),
    ] = None,
    plan: Annotated[
        Literal[PLAN_CHOICES] | None,  # type: ignore[valid-type]
        Query(
            description="edited: the coach's saved edit (404 when none is saved); default: the "
            "automatic plan. Left out: the edit once one is saved, else the automatic plan. "
            "Not for csv and json, the solution's own steps (422).",
        ),
    ] = None,
) -> Response:
    if format_ in ("csv", "json"):
        if plan is not None:
            raise FieldError(
                f"format={format_} gives the solution's own steps, which an edit of the plan "
                "does not change; ask for segments-csv or segments-json for the plan",
                loc=("plan",),
                part="query",
            )
        if segments is not None:
            raise FieldError(
                f"format={format_} gives the solution's own steps, which segments does not "
                "change; ask for segments-csv or segments-json for a segment table",
                loc=("segments",),
                part="query",
            )
        return _step_plan(solve_id, user, db_session, format_)
    download = segment_plan_file(
        db_session=db_session,
        user=user,
        solve_id=solve_id,
        fmt=format_,
        segments=segments,
        plan_choice=plan,
    )
    headers = {
        "Content-Disposition": content_disposition(download.file_name, download.original_name),
        PLAN_HEADER: download.plan,
    }
    if download.ftp_note is not None:
        headers[FTP_HEADER] = download.ftp_note
    return Response(download.body, media_type=download.format.media_type, headers=headers)


def _step_plan(solve_id: int, user: CurrentUser, db_session: SessionDep, fmt: str) -> Response:
    row = solves_service.get_done(
        db_session=db_session, user=user, solve_id=solve_id, then="download its plan"
    )
    steps = plan_steps(row.result)
    disposition = content_disposition(*step_plan_names(db_session=db_session, row=row, fmt=fmt))
    if fmt == "csv":
        return Response(
            plan_csv(steps),
            media_type=CSV_MEDIA_TYPE,
            headers={"Content-Disposition": disposition},
        )
    plan = PlanRead(
        solve_id=row.id,
        total_time_s=row.result["total_time_s"],
        steps=[PlanStep(**step) for step in steps],
    )
    return Response(
        plan.model_dump_json(),
        media_type="application/json",
        headers={"Content-Disposition": disposition},
    )


@router.post(
    "/{solve_id}/plan/preview",
    response_model=PlanPreviewRead,
    responses=error_responses(403, 404, 409, 422),
    summary="Ride an edited plan without saving it",
)
def preview_plan_edit(
    solve_id: SolveId, body: PlanEditBody, user: CurrentUser, db_session: SessionDep
) -> PlanPreviewRead:
    """Ride a coach's edit of the plan (its segments merged, split or given other targets, as
    the whole list of segments) on the solve's problem, its course, rider, day, corner caps and
    start, in the simulator: the finish against the full solution's and the lowest W' and
    where. Nothing is saved. 409 while the solve is not done; 422 for segments that do not
    tile the plan from its start to the finish, or an edit whose ride empties W' (naming the
    km) or stalls."""
    document = preview_edit(
        db_session=db_session, user=user, solve_id=solve_id, segments=_edited(body)
    )
    return PlanPreviewRead.model_validate(document)


def _edited(
    body: PlanEditBody,
) -> list[tuple[float, float, float, tuple[tuple[float, float], ...]]]:
    return [
        (s.start_m, s.end_m, s.power_w, tuple((a, b) for a, b in s.freewheel_m))
        for s in body.segments
    ]


IfMatch = Annotated[
    str | None,
    Header(
        alias="If-Match",
        description="The plan's plan_etag (GET /solves/{id}), or * for whatever is there: 428 "
        "without it, 412 when the plan has changed since.",
    ),
]


@router.put(
    "/{solve_id}/plan",
    response_model=PlanSavedRead,
    responses=error_responses(403, 404, 409, 412, 422, 428),
    summary="Save an edited plan",
)
def save_plan_edit(
    solve_id: SolveId,
    body: PlanEditBody,
    user: CurrentUser,
    db_session: SessionDep,
    response: Response,
    if_match: IfMatch = None,
) -> PlanSavedRead:
    """Save a coach's edit of the plan (the athlete's coach only), checked and ridden as the
    preview is: from then on the segment formats of `GET /solves/{id}/plan` serve it. Send
    `If-Match` with the plan's `plan_etag`: 428 without it, 412 when someone changed the plan
    since (read it again). The answer is the plan's new state and the edit's ride; its `ETag`
    header is the new `plan_etag`."""
    document = save_edit(
        db_session=db_session,
        user=user,
        solve_id=solve_id,
        segments=_edited(body),
        if_match=if_match,
    )
    response.headers["ETag"] = document["plan_etag"]
    return PlanSavedRead.model_validate(document)


@router.delete(
    "/{solve_id}/plan",
    response_model=PlanStateRead,
    responses=error_responses(403, 404, 412, 422, 428),
    summary="Go back to the automatic plan",
)
def delete_plan_edit(
    solve_id: SolveId,
    user: CurrentUser,
    db_session: SessionDep,
    response: Response,
    if_match: IfMatch = None,
) -> PlanStateRead:
    """Drop the coach's saved edit (the athlete's coach only): the segment formats serve the
    automatic plan again. `If-Match` as for PUT; a plan with no edit is answered as it is."""
    document = delete_edit(db_session=db_session, user=user, solve_id=solve_id, if_match=if_match)
    response.headers["ETag"] = document["plan_etag"]
    return PlanStateRead.model_validate(document)


@router.get(
    "/{solve_id}/compare",
    response_model=RideComparisonRead,
    responses={**NOT_MODIFIED, **error_responses(404, 409, 422)},
    summary="Compare a recorded ride with the plan",
)
def compare_ride(
    solve_id: SolveId,
    ride_test_id: Annotated[
        int,
        id_query(
            "A `ride` lab test of the solve's athlete that rides the solve's course; another "
            "test is refused (422)."
        ),
    ],
    user: CurrentUser,
    db_session: SessionDep,
    blob_store: BlobStoreDep,
    segments: Annotated[
        int | None,
        Query(
            ge=1,
            le=MAX_PLAN_SEGMENTS,
            description="Compare against the plan of at most this many segments (default: the "
            "plan's default count); a count the plan cannot be ridden in is refused (422).",
        ),
    ] = None,
) -> RideComparisonRead:
    """How a recorded ride (a `ride` lab test) fared against the optimal plan on the solve's
    course: total time lost, time lost per kilometre with the reason, both rides on a 100 m
    grid, and per segment of the solve's plan the target and ridden power, the planned and
    ridden time and the seconds lost. 409 while the solve is not done; 422 when the test is
    not a ride of this course."""
    document = compare_with_ride(
        db_session=db_session,
        blob_store=blob_store,
        user=user,
        solve_id=solve_id,
        ride_test_id=ride_test_id,
        segments=segments,
    )
    return RideComparisonRead.model_validate(document)


@router.get(
    "/{solve_id}/compare-solve",
    response_model=SolveComparisonRead,
    responses={**NOT_MODIFIED, **error_responses(404, 409, 422)},
    summary="Compare another solve of the same course with this one",
)
def compare_solve(
    solve_id: SolveId,
    other_id: Annotated[
        int,
        id_query(
            "Another done solve of the same course (its athlete, options or profile may "
            "differ); the solve itself or one of another course is refused (422)."
        ),
    ],
    user: CurrentUser,
    db_session: SessionDep,
) -> SolveComparisonRead:
    """Two solves of one course side by side, e.g. two athletes, or one athlete before and
    after a change of CP: each finish, the time the other plan loses (or gains) per kilometre
    with the reason, and both plans' time, power, speed and W' on a 100 m grid. 409 while
    either is not done."""
    document = compare_solves(
        db_session=db_session, user=user, solve_id=solve_id, other_id=other_id
    )
    return SolveComparisonRead.model_validate(document)


@router.get(
    "/{solve_id}/strategies",
    response_model=StrategiesRead,
    responses={**NOT_MODIFIED, **error_responses(404, 409, 422)},
    summary="The plan beside the best constant power and a self-paced ride",
)
def read_strategies(
    solve_id: SolveId,
    user: CurrentUser,
    db_session: SessionDep,
    blob_store: BlobStoreDep,
    ride_test_id: Annotated[
        int | None,
        id_query(
            "A `ride` lab test of the solve's athlete that rides the solve's course, to add; "
            "another test is refused (422)."
        ),
    ] = None,
) -> StrategiesRead:
    """The optimal plan, the best constant power on the same course and day, and with
    `ride_test_id` a self-paced ride, side by side: finish time, average and normalised power
    (W), W' left at the finish (J), and each one's power along the course; the optimal plan's
    per-km table. 409 while the solve is not done; 422 when the test is not a ride of this
    course by the solve's athlete."""
    document = strategies_of(
        db_session=db_session,
        blob_store=blob_store,
        user=user,
        solve_id=solve_id,
        ride_test_id=ride_test_id,
    )
    return StrategiesRead.model_validate(document)


@router.delete(
    "/{solve_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 404, 409, 422),
    summary="Cancel a solve, or delete it",
)
def cancel_solve(
    solve_id: SolveId,
    user: CurrentUser,
    db_session: SessionDep,
    remove: Annotated[
        bool, Query(description="Delete the solve and its solution, in any state.")
    ] = False,
    cancel_only: Annotated[
        bool,
        Query(description="Only cancel: 409 instead of deleting a solve that has finished."),
    ] = False,
) -> Response:
    """Cancel a queued or running solve, or delete a finished one (the athlete's coach only).

    A queued or running solve is cancelled: 204, its `status` is now `cancelled`, the row
    stays, and the job stops at its next stage without writing a result. A done, failed or
    cancelled solve is deleted with its solution, as before cancelling existed. With
    `cancel_only=true` a finished solve is never deleted: a done or failed one answers 409
    (nothing left to cancel: a Cancel button pressed as the solve finishes keeps its plan), a
    cancelled one 204 again. With `remove=true` the solve is deleted in any state."""
    solves_service.cancel_or_delete(
        db_session=db_session, user=user, solve_id=solve_id, remove=remove, cancel_only=cancel_only
    )
    return Response(status_code=status.HTTP_204_NO_CONTENT)
