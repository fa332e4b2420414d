"""Lab tests: uploads of 3-minute all-out tests, interval tests and rides, fitted in the
background, and applying a fit to the athlete's profile."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Form, Query, Response, UploadFile, status

from pacinglab.api.deps import BlobStoreDep, CurrentUser, SessionDep, SettingsDep
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.links import located, set_location
from pacinglab.api.pagination import Page, PageDep, page_of
from pacinglab.api.problems import error_responses
from pacinglab.api.schemas import LabTestDetail
from pacinglab.api.uploads import read_upload
from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.schemas import AthleteRead
from pacinglab.errors import InputError
from pacinglab.labtests import service as labtests_service
from pacinglab.labtests.formats import check_activity_file
from pacinglab.labtests.models import LabTest
from pacinglab.labtests.schemas import JobStatus, LabTestKind, LabTestRead

router = APIRouter(tags=["lab tests"], route_class=ETagRoute, responses=error_responses(401, 500))

THREE_MINUTE_TEST_QUALITY = ("r_squared", "residual_w", "cp_se_w", "awc_se_j", "alpha_se_per_s")


def lab_test_detail(test: LabTest) -> LabTestDetail:
    """A lab test with its fitted values and their quality, once done."""
    detail = LabTestDetail.model_validate(test)
    if test.status != "done" or test.result is None:
        return detail
    try:
        fit = labtests_service.fitted_parameters(test)
    except InputError:
        fit = None
    if test.kind == "3mt":
        quality = {k: test.result["fit"].get(k) for k in THREE_MINUTE_TEST_QUALITY}
    elif test.kind == "interval":
        quality = {"r_squared": (test.result.get("recovery_fit") or {}).get("r_squared")}
    else:
        quality = None
    return detail.model_copy(update={"fit": fit, "quality": quality})


@router.post(
    "/athletes/{athlete_id}/tests",
    response_model=LabTestDetail,
    status_code=status.HTTP_202_ACCEPTED,
    responses={**located(202, "the test and its fit"), **error_responses(403, 404, 413, 422)},
    summary="Upload a lab test",
)
def upload_test(
    athlete_id: int,
    response: Response,
    file: Annotated[UploadFile, File(description="The recording: FIT, TCX, GPX or CSV.")],
    kind: Annotated[LabTestKind, Form(description="3mt, interval or ride.")],
    user: CurrentUser,
    db_session: SessionDep,
    blob_store: BlobStoreDep,
    settings: SettingsDep,
) -> LabTestDetail:
    """Store a recording of the athlete (their coach only) and queue its analysis: poll
    `GET /tests/{id}` until `status` is done or failed. The file is read at once, so a file
    that is not a readable recording with power is refused here (422) and nothing is stored;
    the fit runs in the background and a fit that fails leaves its reason in `error`."""
    athletes_service.get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="upload lab tests"
    )
    filename = file.filename or "upload"
    data = read_upload(file, settings.max_upload_bytes)
    check_activity_file(data, filename)
    test = labtests_service.create(
        db_session=db_session,
        blob_store=blob_store,
        user=user,
        athlete_id=athlete_id,
        kind=kind,
        filename=filename,
        data=data,
        max_upload_bytes=settings.max_upload_bytes,
    )
    set_location(response, f"/tests/{test.id}")
    return lab_test_detail(test)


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
    athlete_id: Annotated[int | None, Query(description="Only this athlete's tests.")] = None,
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
def read_test(test_id: int, user: CurrentUser, db_session: SessionDep) -> LabTestDetail:
    """A lab test: `status` (queued, running, done, failed); once done, `fit` (the values
    applying it writes), `quality`, `warnings` and the whole analysis in `result`; a failed
    one says why in `error`."""
    return lab_test_detail(labtests_service.get(db_session=db_session, user=user, test_id=test_id))


@router.post(
    "/tests/{test_id}/apply",
    response_model=AthleteRead,
    responses=error_responses(403, 404, 409, 422),
    summary="Apply a fit to the athlete",
)
def apply_test(test_id: int, user: CurrentUser, db_session: SessionDep) -> AthleteRead:
    """Write a done test's fitted parameters into its athlete's profile and history (the
    coach only): a 3MT sets cp_w, awc_j and alpha_per_s; interval tests recovery_a and
    recovery_b_w. 409 while the test is not done (a file that is not a 3MT or an interval
    test fails, with the reason in `error`); 422 for a ride (nothing to apply) or a stored fit
    that does not describe its test."""
    athlete = labtests_service.apply_test(db_session=db_session, test_id=test_id, user=user)
    return AthleteRead.model_validate(athlete)
