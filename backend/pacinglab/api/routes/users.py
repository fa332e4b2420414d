"""The signed-in user: who they are, their password, and signing out everywhere."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response, status

from pacinglab.api.deps import CurrentUser, SessionDep, SettingsDep
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.problems import error_responses
from pacinglab.api.sessions import (
    SESSION_COOKIE,
    clear_session_cookies,
    issue_session,
    set_session_cookies,
)
from pacinglab.users import service as users_service
from pacinglab.users.schemas import PasswordChange, SignedOut, SignOutEverywhere, UserRead

router = APIRouter(
    prefix="/users", tags=["users"], route_class=ETagRoute, responses=error_responses(401, 500)
)


@router.get("/me", response_model=UserRead, responses=NOT_MODIFIED, summary="Who am I")
def read_me(user: CurrentUser) -> UserRead:
    """The user these credentials belong to."""
    return UserRead.model_validate(user)


def _signed_in_by_cookie(request: Request) -> bool:
    return "authorization" not in request.headers and SESSION_COOKIE in request.cookies


@router.post(
    "/me/password",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 422),
    summary="Change your password",
)
def change_password(
    body: PasswordChange,
    request: Request,
    user: CurrentUser,
    db_session: SessionDep,
    settings: SettingsDep,
) -> Response:
    """Replace your password, giving the current one (422 naming `current_password` when it
    is wrong, `new_password` when the new one has fewer than 10 characters). Every other
    browser session ends; the browser that asks stays signed in with a new session cookie.
    API tokens stay valid (revoke them with `POST /users/me/sign-out-everywhere`)."""
    users_service.change_password(
        db_session=db_session,
        user=user,
        current_password=body.current_password,
        new_password=body.new_password,
    )
    response = Response(status_code=status.HTTP_204_NO_CONTENT)
    if _signed_in_by_cookie(request):
        set_session_cookies(response, settings, issue_session(settings, user))
    return response


@router.post(
    "/me/sign-out-everywhere",
    response_model=SignedOut,
    responses=error_responses(403, 422),
    summary="Sign out everywhere",
)
def sign_out_everywhere(
    body: SignOutEverywhere,
    user: CurrentUser,
    db_session: SessionDep,
    settings: SettingsDep,
    response: Response,
) -> SignedOut:
    """End every browser session of yours, this one included, and revoke all your API
    tokens, confirming with your password (422 naming `current_password` when it is wrong)."""
    revoked = users_service.sign_out_everywhere(
        db_session=db_session, user=user, password=body.current_password
    )
    clear_session_cookies(response, settings)
    return SignedOut(revoked_tokens=revoked)
