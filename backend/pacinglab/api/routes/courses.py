"""Courses: uploaded road profiles, read and cleaned on arrival."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Form, Response, UploadFile, status
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from pacinglab.api.deps import (
    BlobStoreDep,
    CurrentUser,
    RuntimeDep,
    SessionDep,
    SignedIn,
    in_transaction,
)
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.links import located, set_location
from pacinglab.api.pagination import Page, PageDep, page_of
from pacinglab.api.params import CourseId
from pacinglab.api.problems import error_responses
from pacinglab.api.uploads import COURSE_MEDIA_TYPES, REFUSED_FILES, read_upload, upload_encoding
from pacinglab.courses import service as courses_service
from pacinglab.courses.models import Course
from pacinglab.courses.schemas import (
    COURSE_BOUNDS,
    SMOOTHING_BOUNDS,
    CourseChanges,
    CourseDetailRead,
    CourseRead,
    CourseVersionCreate,
)
from pacinglab.physics.elevation import DEFAULT_SMOOTHING_M

router = APIRouter(
    prefix="/courses",
    tags=["courses"],
    route_class=ETagRoute,
    responses=error_responses(401, 500),
)


@router.post(
    "",
    response_model=CourseRead,
    status_code=status.HTTP_201_CREATED,
    responses={**located(201, "the course"), **error_responses(403, 413, 422)},
    summary="Upload a course",
    openapi_extra=upload_encoding(COURSE_MEDIA_TYPES),
)
async def upload_course(
    file: Annotated[
        UploadFile,
        File(
            description="The course: GPX, TCX, FIT, GeoJSON or CSV (distance_m,elevation_m), "
            f"read by its content. {COURSE_BOUNDS} {REFUSED_FILES}"
        ),
    ],
    user: SignedIn,
    response: Response,
    runtime: RuntimeDep,
    name: Annotated[
        str | None,
        Form(
            max_length=200,
            description="Defaults to the file's; control and format characters (such as a "
            "right-to-left override) are left out, and a name of nothing else takes the file's.",
        ),
    ] = None,
    smoothing_m: Annotated[
        float,
        Form(
            description="Gaussian σ of the elevation smoothing: 0, or 1–500 m (under 1 m is "
            "finer than the smoothing grid, and refused); 0 takes the file's profile as given.",
            json_schema_extra=SMOOTHING_BOUNDS,
        ),
    ] = DEFAULT_SMOOTHING_M,
) -> CourseRead:
    """Read, clean and store a course; the answer carries its summary (length, climbing,
    grades). A file that is not a readable course, or a smoothing outside 0–500 m or above 0
    and under 1 m, is refused (422) and nothing is stored."""
    # Read and cleaned holding no database session (seconds for a large file); only the row
    # is written in a transaction, which on SQLite holds the write lock for milliseconds.
    settings = runtime.settings
    data = await run_in_threadpool(read_upload, file, settings.max_upload_bytes)
    row = await run_in_threadpool(
        courses_service.read_upload,
        user=user,
        filename=file.filename or "course",
        data=data,
        name=name,
        max_upload_bytes=settings.max_upload_bytes,
        smoothing_m=smoothing_m,
    )

    def store(*, db_session: Session) -> CourseRead:
        added = courses_service.add(
            db_session=db_session, blob_store=runtime.blob_store, row=row, data=data
        )
        return CourseRead.model_validate(added)

    course = await in_transaction(runtime, store)
    set_location(response, f"/courses/{course.id}")
    return course


@router.post(
    "/{course_id}/versions",
    response_model=CourseRead,
    status_code=status.HTTP_201_CREATED,
    responses={**located(201, "the new version"), **error_responses(403, 404, 422)},
    summary="Make a new version of a course with another smoothing",
)
def create_course_version(
    course_id: CourseId,
    body: CourseVersionCreate,
    user: CurrentUser,
    response: Response,
    db_session: SessionDep,
    blob_store: BlobStoreDep,
) -> CourseRead:
    """Clean the course's stored original file again with `smoothing_m` (0: the file's
    profile as given) into a new course, your own, with `version_of_id` naming this one. This
    course and its solves stay as they are: a solve keeps the profile it was solved on."""
    row = courses_service.create_version(
        db_session=db_session,
        blob_store=blob_store,
        user=user,
        course_id=course_id,
        smoothing_m=body.smoothing_m,
    )
    set_location(response, f"/courses/{row.id}")
    return CourseRead.model_validate(row)


@router.get(
    "",
    response_model=Page[CourseRead],
    responses={**NOT_MODIFIED, **error_responses(422)},
    summary="List courses",
)
def list_courses(user: CurrentUser, db_session: SessionDep, page: PageDep) -> Page[CourseRead]:
    """The courses you can see, newest first: your own, and for an athlete user their
    coach's."""
    rows = courses_service.list_courses(
        db_session=db_session, user=user, limit=page.limit, offset=page.offset
    )
    return page_of(rows, CourseRead.model_validate)


@router.get(
    "/{course_id}",
    response_model=CourseDetailRead,
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="Read a course and its profile",
)
def read_course(course_id: CourseId, user: CurrentUser, db_session: SessionDep) -> CourseDetailRead:
    """A course with its cleaned profile (distance and elevation of each point) and summary."""
    row = courses_service.get(db_session=db_session, user=user, course_id=course_id)
    return course_detail(row)


@router.patch(
    "/{course_id}",
    response_model=CourseRead,
    responses=error_responses(403, 404, 422),
    summary="Rename a course",
)
def rename_course(
    course_id: CourseId, body: CourseChanges, user: CurrentUser, db_session: SessionDep
) -> CourseRead:
    """Give a course of yours a new name; its profile and solves stay as they are."""
    row = courses_service.rename(
        db_session=db_session, user=user, course_id=course_id, name=body.name
    )
    return CourseRead.model_validate(row)


@router.delete(
    "/{course_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 404, 409, 422),
    summary="Delete a course",
)
def delete_course(course_id: CourseId, user: CurrentUser, db_session: SessionDep) -> Response:
    """Delete a course of yours. 409 while solves use it: delete those first
    (`GET /solves?course_id=` lists them, `DELETE /solves/{id}?remove=true` deletes one)."""
    courses_service.delete(db_session=db_session, user=user, course_id=course_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


def course_detail(row: Course) -> CourseDetailRead:
    """The detail document of a stored course, of whatever version stored it: a key its
    profile or summary lacks is answered as empty (a profile) or null (a summary number)."""
    profile, summary = row.profile or {}, row.summary or {}
    return CourseDetailRead.model_validate(
        {
            **CourseRead.model_validate(row).model_dump(),
            "distance_m": profile.get("distance_m") or [],
            "elevation_m": profile.get("elevation_m") or [],
            "latitude_deg": profile.get("latitude_deg"),
            "longitude_deg": profile.get("longitude_deg"),
            "raw_climbing_m": summary.get("raw_climbing_m"),
            "max_grade": summary.get("max_grade"),
            "min_grade": summary.get("min_grade"),
            "steepest_climb_100m": summary.get("steepest_climb_100m"),
            "steepest_descent_100m": summary.get("steepest_descent_100m"),
            "points": summary.get("points"),
            "repairs": summary.get("repairs") or [],
            "raw_distance_m": profile.get("raw_distance_m"),
            "raw_elevation_m": profile.get("raw_elevation_m"),
        }
    )
