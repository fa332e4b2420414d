"""Lab tests: uploads of 3-minute all-out tests, interval tests and rides, fitted in the
background, and applying a fit to the athlete's profile."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Form, Query, Response, UploadFile, status
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from pacinglab.api.deps import (
    CurrentUser,
    RuntimeDep,
    SessionDep,
    SettingsDep,
    SignedIn,
    in_transaction,
)
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.links import located, set_location
from pacinglab.api.pagination import Page, PageDep, page_of
from pacinglab.api.params import AthleteId, LabTestId, id_query
from pacinglab.api.problems import error_responses
from pacinglab.api.uploads import (
    RECORDING_MEDIA_TYPES,
    REFUSED_FILES,
    read_upload,
    upload_encoding,
)
from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.schemas import AthleteRead
from pacinglab.labtests import service as labtests_service
from pacinglab.labtests.schemas import (
    JobStatus,
    LabTestChanges,
    LabTestDetail,
    LabTestKind,
    LabTestRead,
)

router = APIRouter(tags=["lab tests"], route_class=ETagRoute, responses=error_responses(401, 500))


@router.post(
    "/athletes/{athlete_id}/tests",
    response_model=LabTestDetail,
    status_code=status.HTTP_202_ACCEPTED,
    responses={
        **located(202, "the test and its fit"),
        **error_responses(403, 404, 413, 422, 429),
    },
    summary="Upload a lab test",
    openapi_extra=upload_encoding(RECORDING_MEDIA_TYPES),
)
async def upload_test(
    athlete_id: AthleteId,
    response: Response,
    file: Annotated[
        UploadFile,
        File(
            description="The recording with power: FIT, TCX, GPX or CSV, read by its content. "
            f"{REFUSED_FILES}"
        ),
    ],
    kind: Annotated[LabTestKind, Form(description="3mt, interval or ride.")],
    user: SignedIn,
    runtime: RuntimeDep,
) -> LabTestDetail:
    """Store a recording of the athlete (their coach only) and queue its analysis: poll
    `GET /tests/{id}` until `status` is done or failed. The file is read at once, so a file
    that is not a readable recording with power is refused here (422) and nothing is stored;
    the fit runs in the background and a fit that fails leaves its reason in `error`. 429
    with `Retry-After` when you already have `PACINGLAB_MAX_QUEUED_PER_COACH` solves and lab
    tests queued."""
    # The file is read holding no database session (seconds for a large one); only the rows
    # are written in a transaction, which on SQLite holds the write lock for milliseconds.
    settings = runtime.settings
    await in_transaction(
        runtime,
        athletes_service.get_for_change,
        user=user,
        athlete_id=athlete_id,
        action="upload lab tests",
    )
    data = await run_in_threadpool(read_upload, file, settings.max_upload_bytes)
    filename = await run_in_threadpool(
        labtests_service.read_upload,
        filename=file.filename,
        data=data,
        max_upload_bytes=settings.max_upload_bytes,
    )

    def store(*, db_session: Session) -> LabTestDetail:
        test = labtests_service.create(
            db_session=db_session,
            blob_store=runtime.blob_store,
            user=user,
            athlete_id=athlete_id,
            kind=kind,
            filename=filename,
            data=data,
            max_upload_bytes=settings.max_upload_bytes,
            max_queued=settings.max_queued_per_coach,
        )
        return labtests_service.detail(test)

    detail = await in_transaction(runtime, store)
    set_location(response, f"/tests/{detail.id}")
    return detail


@router.get(
    "/tests",
    response_model=Page[LabTestRead],
    responses={**NOT_MODIFIED, **error_responses(422)},
    summary="List lab tests",
)
def list_tests(
    user: CurrentUser,
    db_session: SessionDep,
    page: PageDep,
    athlete_id: Annotated[int | None, id_query("Only this athlete's tests.")] = None,
    kind: Annotated[LabTestKind | None, Query(description="Only tests of this kind.")] = None,
    status_: Annotated[
        JobStatus | None, Query(alias="status", description="Only tests in this state.")
    ] = None,
) -> Page[LabTestRead]:
    """The lab tests of the athletes you can see, newest first."""
    rows = labtests_service.list_tests(
        db_session=db_session,
        user=user,
        athlete_id=athlete_id,
        kind=kind,
        status=status_,
        limit=page.limit,
        offset=page.offset,
    )
    return page_of(rows, LabTestRead.model_validate)


@router.get(
    "/tests/{test_id}",
    response_model=LabTestDetail,
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="Read a lab test",
)
def read_test(test_id: LabTestId, user: CurrentUser, db_session: SessionDep) -> LabTestDetail:
    """A lab test: `status` (queued, running, done, failed); once done, `fit` (the values
    applying it writes), `quality`, `warnings` and the whole analysis in `result`; a failed
    one says why in `error`."""
    return labtests_service.detail(
        labtests_service.get(db_session=db_session, user=user, test_id=test_id)
    )


@router.post(
    "/tests/{test_id}/apply",
    response_model=AthleteRead,
    responses=error_responses(403, 404, 409, 422),
    summary="Apply a fit to the athlete",
)
def apply_test(test_id: LabTestId, user: CurrentUser, db_session: SessionDep) -> AthleteRead:
    """Write a done test's fitted parameters into its athlete's profile and history (the
    coach only): a 3MT sets cp_w, awc_j and alpha_per_s; interval tests recovery_a and
    recovery_b_w. 409 while the test is not done (a file that is not a 3MT or an interval
    test fails, with the reason in `error`); 422 for a ride (nothing to apply) or a stored fit
    that does not describe its test."""
    athlete = labtests_service.apply_test(db_session=db_session, test_id=test_id, user=user)
    return AthleteRead.model_validate(athlete)


@router.post(
    "/tests/{test_id}/retry",
    response_model=LabTestDetail,
    status_code=status.HTTP_202_ACCEPTED,
    responses=error_responses(403, 404, 409, 422, 429),
    summary="Run a failed lab test again",
)
def retry_test(
    test_id: LabTestId, user: CurrentUser, db_session: SessionDep, settings: SettingsDep
) -> LabTestDetail:
    """Queue a failed test's analysis again (the coach only), say after correcting the
    athlete's CP for an interval test; poll `GET /tests/{id}` as after the upload. It is a new
    job: it starts from no attempts, and counts against your queue: 429 `queue-full` with
    `Retry-After` when you already have `PACINGLAB_MAX_QUEUED_PER_COACH` solves, what-if runs
    and lab tests queued. 409 unless the test failed."""
    test = labtests_service.retry(
        db_session=db_session,
        user=user,
        test_id=test_id,
        max_queued=settings.max_queued_per_coach,
    )
    return labtests_service.detail(test)


@router.patch(
    "/tests/{test_id}",
    response_model=LabTestDetail,
    responses=error_responses(403, 404, 409, 422, 429),
    summary="File a lab test as another kind",
)
def change_test(
    test_id: LabTestId,
    body: LabTestChanges,
    user: CurrentUser,
    db_session: SessionDep,
    settings: SettingsDep,
) -> LabTestDetail:
    """File a test under another kind and analyse it again as that kind (the coach only): a
    ride uploaded as a 3MT by mistake becomes a ride, with its summary and W' balance; poll
    `GET /tests/{id}` as after the upload. The answer is the test, `queued` again (a new job,
    counted against your queue as a retry is: 429 `queue-full`), or as it is when it already
    is that kind. 409 while its analysis runs, and for a test whose values the profile
    took."""
    test = labtests_service.refile(
        db_session=db_session,
        user=user,
        test_id=test_id,
        kind=body.kind,
        max_queued=settings.max_queued_per_coach,
    )
    return labtests_service.detail(test)


@router.delete(
    "/tests/{test_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 404, 422),
    summary="Delete a lab test",
)
def delete_test(test_id: LabTestId, user: CurrentUser, db_session: SessionDep) -> Response:
    """Delete a lab test and its analysis (the coach only). Values it wrote to the profile
    stay, and so does their history entry."""
    labtests_service.delete(db_session=db_session, user=user, test_id=test_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
