"""Invitations: a coach's one-time link that makes an athlete's own account
(`pacinglab.athletes.invitations`)."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response, status
from sqlalchemy.orm import Session

from pacinglab.api.deps import (
    CurrentUser,
    PasswordHashingDep,
    RuntimeDep,
    SessionDep,
    in_transaction,
)
from pacinglab.api.etag import ETagRoute
from pacinglab.api.params import AthleteId
from pacinglab.api.problems import error_responses
from pacinglab.api.routes.auth import start_browser_session
from pacinglab.athletes import invitations
from pacinglab.users.passwords import check_new_password
from pacinglab.users.schemas import (
    InvitationAccept,
    InvitationCreate,
    InvitationCreated,
    LoginResponse,
    UserRead,
)

router = APIRouter(tags=["invitations"], route_class=ETagRoute, responses=error_responses(500))


@router.post(
    "/athletes/{athlete_id}/invitations",
    response_model=InvitationCreated,
    status_code=status.HTTP_201_CREATED,
    responses=error_responses(401, 403, 404, 409, 422),
    summary="Invite an athlete",
)
def create_invitation(
    athlete_id: AthleteId,
    body: InvitationCreate,
    request: Request,
    user: CurrentUser,
    db_session: SessionDep,
) -> InvitationCreated:
    """A one-time link for your athlete (coaches only), shown this once: hand it to them, no
    mail is sent. Opening it they choose a password, which makes their account (`email`, role
    athlete) and links it to this athlete, whom it then sees. It works once, for 7 days; a new
    invitation replaces an unused one. 409 when the athlete has an account already or the
    email is registered."""
    row, token = invitations.invite(
        db_session=db_session, user=user, athlete_id=athlete_id, email=body.email
    )
    base = str(request.base_url).rstrip("/")
    return InvitationCreated(
        url=f"{base}{invitations.INVITATION_PATH}/{token}",
        expires_at=row.expires_at,
        athlete_id=row.athlete_id,
        email=row.email,
    )


@router.post(
    "/invitations/accept",
    response_model=LoginResponse,
    responses=error_responses(404, 409, 422),
    summary="Accept an invitation",
)
async def accept_invitation(
    body: InvitationAccept,
    response: Response,
    runtime: RuntimeDep,
    hashing: PasswordHashingDep,
) -> LoginResponse:
    """Use an invitation link's token and choose a password (at least 10 characters, not one
    character repeated, not one of the most commonly used passwords; 422 naming `password`):
    your athlete account is made and signed in, as `POST /auth/login` does. 404 for an
    unknown token, 409 for one used or expired."""
    await in_transaction(runtime, invitations.pending, token=body.token)
    check_new_password(body.password, field="password", label="the password")
    password_hash = await hashing.hash(body.password)

    def accept(*, db_session: Session) -> int:
        user = invitations.accept(
            db_session=db_session, token=body.token, password_hash=password_hash
        )
        return user.id

    user_id = await in_transaction(runtime, accept)
    user, csrf_token = await start_browser_session(
        runtime, runtime.settings, response, user_id=user_id
    )
    return LoginResponse(user=UserRead.model_validate(user), csrf_token=csrf_token)
