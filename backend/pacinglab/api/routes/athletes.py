"""Athletes: a coach's athletes, their profiles (athlete.json keys) and the history of them."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Response, status

from pacinglab.api.deps import CurrentUser, SessionDep
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.links import located, set_location
from pacinglab.api.pagination import Page, PageDep, page_of
from pacinglab.api.params import AthleteId
from pacinglab.api.problems import error_responses
from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.schemas import (
    AthleteCreate,
    AthleteProfileChanges,
    AthleteRead,
    ParameterChangeRead,
)

router = APIRouter(
    prefix="/athletes",
    tags=["athletes"],
    route_class=ETagRoute,
    responses=error_responses(401, 500),
)


@router.get(
    "",
    response_model=Page[AthleteRead],
    responses={**NOT_MODIFIED, **error_responses(422)},
    summary="List athletes",
)
def list_athletes(user: CurrentUser, db_session: SessionDep, page: PageDep) -> Page[AthleteRead]:
    """The athletes you can see, by name: a coach's own athletes, or an athlete user's own."""
    rows = athletes_service.list_athletes(
        db_session=db_session, user=user, limit=page.limit, offset=page.offset
    )
    return page_of(rows, AthleteRead.model_validate)


@router.post(
    "",
    response_model=AthleteRead,
    status_code=status.HTTP_201_CREATED,
    responses={**located(201, "the athlete"), **error_responses(403, 409, 422)},
    summary="Add an athlete",
)
def create_athlete(
    body: AthleteCreate, user: CurrentUser, db_session: SessionDep, response: Response
) -> AthleteRead:
    """A new athlete of yours (coaches only). `profile` holds the athlete.json keys (cp_w and
    awc_j at least); `athlete_email` links an athlete account, who then sees the athlete."""
    athlete = athletes_service.create(
        db_session=db_session,
        user=user,
        name=body.name,
        profile=body.profile,
        athlete_email=body.athlete_email,
    )
    set_location(response, f"/athletes/{athlete.id}")
    return AthleteRead.model_validate(athlete)


@router.get(
    "/{athlete_id}",
    response_model=AthleteRead,
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="Read an athlete",
)
def read_athlete(athlete_id: AthleteId, user: CurrentUser, db_session: SessionDep) -> AthleteRead:
    """An athlete and their profile."""
    return AthleteRead.model_validate(
        athletes_service.get(db_session=db_session, user=user, athlete_id=athlete_id)
    )


@router.patch(
    "/{athlete_id}",
    response_model=AthleteRead,
    responses=error_responses(403, 404, 422),
    summary="Change an athlete's profile",
)
def update_athlete(
    athlete_id: AthleteId, body: AthleteProfileChanges, user: CurrentUser, db_session: SessionDep
) -> AthleteRead:
    """Change profile keys by hand (the athlete's coach only); each changed number is added
    to the history. The whole profile is validated again, so a change that does not fit the
    rest (recovery_b_w at or above cp_w, say) is refused."""
    athlete = athletes_service.update_profile(
        db_session=db_session,
        user=user,
        athlete_id=athlete_id,
        changes=body.model_dump(exclude_unset=True),
    )
    return AthleteRead.model_validate(athlete)


@router.delete(
    "/{athlete_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 404, 422),
    summary="Delete an athlete",
)
def delete_athlete(athlete_id: AthleteId, user: CurrentUser, db_session: SessionDep) -> Response:
    """Delete an athlete with their lab tests, solves and history (the coach only)."""
    athletes_service.delete(db_session=db_session, user=user, athlete_id=athlete_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get(
    "/{athlete_id}/history",
    response_model=Page[ParameterChangeRead],
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="An athlete's parameter history",
)
def read_history(
    athlete_id: AthleteId,
    user: CurrentUser,
    db_session: SessionDep,
    page: PageDep,
    key: Annotated[str | None, Query(description="Only this profile key, e.g. cp_w.")] = None,
) -> Page[ParameterChangeRead]:
    """Every value each profile number has had, newest first: by hand or from a lab test."""
    rows = athletes_service.history(
        db_session=db_session,
        user=user,
        athlete_id=athlete_id,
        key=key,
        limit=page.limit,
        offset=page.offset,
    )
    return page_of(rows, ParameterChangeRead.model_validate)
