"""API tokens of the signed-in user, for scripts and the command line."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from pacinglab.api.deps import CurrentUser, SessionDep
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.params import TokenId
from pacinglab.api.problems import error_responses
from pacinglab.users import service as users_service
from pacinglab.users.schemas import ApiTokenCreated, ApiTokenRead, TokenCreate

router = APIRouter(
    prefix="/tokens",
    tags=["tokens"],
    route_class=ETagRoute,
    responses=error_responses(401, 500),
)


@router.post(
    "",
    response_model=ApiTokenCreated,
    status_code=status.HTTP_201_CREATED,
    responses=error_responses(403, 422),
    summary="Create an API token",
)
def create_token(body: TokenCreate, user: CurrentUser, db_session: SessionDep) -> ApiTokenCreated:
    """A new token, shown this once (only its hash is kept). Send it as
    `Authorization: Bearer <token>`; requests with it need no CSRF header. With
    `expires_in_days` (1–3650) it stops working that many days from now (`expires_at`)."""
    row, token = users_service.create_token(
        db_session=db_session, user=user, name=body.name, expires_in_days=body.expires_in_days
    )
    return ApiTokenCreated.model_validate(
        {**ApiTokenRead.model_validate(row).model_dump(), "token": token}
    )


@router.get("", response_model=list[ApiTokenRead], responses=NOT_MODIFIED, summary="List tokens")
def list_tokens(user: CurrentUser, db_session: SessionDep) -> list[ApiTokenRead]:
    """Your tokens, newest first, revoked ones included (never the tokens themselves)."""
    return [
        ApiTokenRead.model_validate(row)
        for row in users_service.list_tokens(db_session=db_session, user=user)
    ]


@router.delete(
    "/{token_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 404, 422),
    summary="Revoke a token",
)
def revoke_token(token_id: TokenId, user: CurrentUser, db_session: SessionDep) -> Response:
    """Revoke one of your tokens; it stops working at once."""
    users_service.revoke_token(db_session=db_session, user=user, token_id=token_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
