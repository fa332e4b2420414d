"""Course uploads: read and cleaned in the request (about 20 ms; seconds for a file near the
upload limit), stored with the original file. The web service reads a file (`read_upload`)
before its write transaction begins and stores it (`add`) in a short one.

A course belongs to the coach who uploaded it (athlete users upload none). A coach's athletes
(athlete users) may read their coach's courses, since their solves refer to them; only the
owner renames or deletes one, and a course is deleted only once no solve uses it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sqlalchemy import func, or_, select, update
from sqlalchemy.orm import Session

from pacinglab.athletes.models import Athlete
from pacinglab.blobs import BlobStore
from pacinglab.courses.models import Course
from pacinglab.db.base import RenderedJson, json_safe
from pacinglab.db.pagination import DEFAULT_PAGE_LIMIT, Page, paginate
from pacinglab.errors import Conflict, FieldError, Forbidden, NotFound
from pacinglab.physics.course import Course as RoadCourse
from pacinglab.physics.course import course_summary
from pacinglab.physics.elevation import DEFAULT_SMOOTHING_M, check_smoothing
from pacinglab.solves.models import Solve
from pacinglab.text import clean_name, count_text
from pacinglab.upload_checks import check_upload_size, clean_filename, refusing_the_file
from pacinglab.users.models import User

_ARRAY_FIELDS = (
    "distance_m",
    "elevation_m",
    "heading_deg",
    "crr",
    "latitude_deg",
    "longitude_deg",
    "track_distance_m",
    "track_latitude_deg",
    "track_longitude_deg",
    "raw_distance_m",
    "raw_elevation_m",
)


def profile_document(course: RoadCourse) -> dict[str, Any]:
    """Every field of a `Course`, JSON-ready (arrays as lists, absent ones None)."""
    document: dict[str, Any] = {
        name: None if getattr(course, name) is None else getattr(course, name).tolist()
        for name in _ARRAY_FIELDS
    }
    raw = course.raw_climbing_m
    document["name"] = clean_name(course.name)
    document["raw_climbing_m"] = float(raw) if np.isfinite(raw) else None
    document["repairs"] = list(course.repairs)
    return document


def road_course(row: Course) -> RoadCourse:
    """The `pacinglab.physics.course.Course` a stored course was made from, named as its owner
    named it (the row's name: plans, sheets and workouts carry it), not as its file did."""
    profile = row.profile
    arrays = {
        name: None if profile.get(name) is None else np.asarray(profile[name], dtype=float)
        for name in _ARRAY_FIELDS
    }
    raw = profile.get("raw_climbing_m")
    return RoadCourse(
        **arrays,
        name=row.name or profile.get("name") or "",
        raw_climbing_m=float("nan") if raw is None else float(raw),
        repairs=tuple(profile.get("repairs") or ()),
    )


def _visible(user: User) -> Any:
    if user.role == "coach":
        return Course.owner_id == user.id
    coaches = select(Athlete.coach_id).where(Athlete.user_id == user.id)
    return or_(Course.owner_id == user.id, Course.owner_id.in_(coaches))


def _course_row(
    *,
    user: User,
    filename: str,
    course: RoadCourse,
    name: str | None,
    smoothing_m: float,
) -> Course:
    """A new row of `course`, read from its file with `smoothing_m` (its `blob_sha256` is the
    caller's to set), named `name`, else as the file names the course, else after the file
    (each without invisible characters, `clean_name`). Its profile is rendered to JSON here
    (`RenderedJson`), so that writing the row takes no time to make it."""
    title = (clean_name(name) or clean_name(course.name) or filename)[:200].strip() or "course"
    return Course(
        owner_id=user.id,
        name=title,
        filename=filename,
        length_m=course.length_m,
        climbing_m=course.climbing_m,
        summary=json_safe(course_summary(course)),
        profile=RenderedJson(profile_document(course)),
        smoothing_m=smoothing_m,
    )


def read_upload(
    *,
    user: User,
    filename: str,
    data: bytes,
    name: str | None = None,
    max_upload_bytes: int | None = None,
    smoothing_m: float = DEFAULT_SMOOTHING_M,
) -> Course:
    """The new, unsaved row of a course file (GPX, TCX, FIT, GeoJSON, CSV) of `user`: read and
    cleaned (elevation smoothed over `smoothing_m`, 0: as given), its documents rendered. Uses
    no database, so that the web service does it before its write transaction begins; `add`
    stores it with its file.

    A file that is not a readable course raises a FieldError at the form's `file` (naming the
    file and what is wrong), a bad smoothing a FieldError at `smoothing_m`. Forbidden for an
    athlete user: coaches own courses.
    """
    if user.role != "coach":
        raise Forbidden("only a coach can upload courses; ask your coach to add this one")
    smoothing_m = check_smoothing(smoothing_m)
    filename = clean_filename(filename, "course")
    check_upload_size(len(data), max_upload_bytes, filename)
    from pacinglab.io.courses import read_course_bytes

    with refusing_the_file():
        course = read_course_bytes(data, filename, smoothing_m=smoothing_m)
    return _course_row(
        user=user, filename=filename, course=course, name=name, smoothing_m=smoothing_m
    )


def add(*, db_session: Session, blob_store: BlobStore, row: Course, data: bytes) -> Course:
    """Store a row made by `read_upload` with its original file `data`."""
    row.blob_sha256 = blob_store.stage(db_session, data)
    db_session.add(row)
    db_session.flush()
    return row


def create(
    *,
    db_session: Session,
    blob_store: BlobStore,
    user: User,
    filename: str,
    data: bytes,
    name: str | None = None,
    max_upload_bytes: int | None = None,
    smoothing_m: float = DEFAULT_SMOOTHING_M,
) -> Course:
    """Read, clean and store a course file of `user` (`read_upload`, then `add`).

    The file is read before anything is written: a bad file or smoothing leaves neither a row
    nor a file.
    """
    row = read_upload(
        user=user,
        filename=filename,
        data=data,
        name=name,
        max_upload_bytes=max_upload_bytes,
        smoothing_m=smoothing_m,
    )
    return add(db_session=db_session, blob_store=blob_store, row=row, data=data)


def create_version(
    *,
    db_session: Session,
    blob_store: BlobStore,
    user: User,
    course_id: int,
    smoothing_m: float,
) -> Course:
    """A new version of a course of `user`'s: its stored original file cleaned again with
    `smoothing_m`, a new row named like it with `version_of_id` = `course_id`. The course and
    the solves on it stay as they are (a solve keeps the profile it was solved on)."""
    smoothing_m = check_smoothing(smoothing_m)
    original = get_own(
        db_session=db_session, user=user, course_id=course_id, action="make a new version of it"
    )
    from pacinglab.io.courses import read_course_bytes

    data = blob_store.read(original.blob_sha256)
    course = read_course_bytes(data, original.filename, smoothing_m=smoothing_m)
    row = _course_row(
        user=user,
        filename=original.filename,
        course=course,
        name=original.name,
        smoothing_m=smoothing_m,
    )
    row.blob_sha256, row.version_of_id = original.blob_sha256, original.id
    db_session.add(row)
    db_session.flush()
    return row


def get(*, db_session: Session, user: User, course_id: int) -> Course:
    """A course `user` may see; NotFound otherwise."""
    row = db_session.scalars(select(Course).where(Course.id == course_id, _visible(user))).first()
    if row is None:
        raise NotFound(f"no course {course_id} among the courses you can see")
    return row


def get_own(*, db_session: Session, user: User, course_id: int, action: str) -> Course:
    """A course `user` owns: NotFound if they cannot see it, Forbidden if it is not theirs."""
    row = get(db_session=db_session, user=user, course_id=course_id)
    if row.owner_id != user.id:
        raise Forbidden(f"only the course's owner can {action}")
    return row


def list_courses(
    *, db_session: Session, user: User, limit: int = DEFAULT_PAGE_LIMIT, offset: int = 0
) -> Page[Course]:
    """The courses `user` may see, newest first."""
    query = select(Course).where(_visible(user)).order_by(Course.id.desc())
    return paginate(db_session, query, limit=limit, offset=offset)


def rename(*, db_session: Session, user: User, course_id: int, name: str) -> Course:
    """Give a course a new name."""
    row = get_own(db_session=db_session, user=user, course_id=course_id, action="rename it")
    name = clean_name(name)
    if not name or len(name) > 200:
        raise FieldError(
            "a course name has 1 to 200 characters, not counting spaces at its ends or "
            "invisible ones (control and format characters such as a right-to-left override)",
            loc=("name",),
        )
    row.name = name
    db_session.flush()
    return row


def delete(*, db_session: Session, user: User, course_id: int) -> None:
    """Delete a course of `user`'s; Conflict while solves use it (their results refer to it)."""
    row = get_own(db_session=db_session, user=user, course_id=course_id, action="delete it")
    using = select(func.count(Solve.id)).where(Solve.course_id == course_id)
    solves = db_session.scalar(using) or 0
    if solves:
        them = "that solve" if solves == 1 else "those solves"
        raise Conflict(
            f"{row.name} is used by {count_text(solves, 'solve')}, whose plans were made on "
            f"it, so it cannot be deleted yet; delete {them} first (each solve's page has a "
            "Delete button), then delete the course"
        )
    db_session.execute(
        update(Course)
        .where(Course.version_of_id == course_id)
        .values(version_of_id=None)
        .execution_options(synchronize_session=False)
    )
    db_session.delete(row)
    db_session.flush()
