"""The signed-in user."""

from __future__ import annotations

from fastapi import APIRouter

from pacinglab.api.deps import CurrentUser
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.problems import error_responses
from pacinglab.users.schemas import UserRead

router = APIRouter(
    prefix="/users", tags=["users"], route_class=ETagRoute, responses=error_responses(401, 500)
)


@router.get("/me", response_model=UserRead, responses=NOT_MODIFIED, summary="Who am I")
def read_me(user: CurrentUser) -> UserRead:
    """The user these credentials belong to."""
    return UserRead.model_validate(user)
