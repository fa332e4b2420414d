"""Sign-in and sign-out of the browser: the session cookie and its CSRF token."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from pacinglab.api.deps import CurrentUser, SessionDep, SettingsDep
from pacinglab.api.etag import ETagRoute
from pacinglab.api.problems import error_responses
from pacinglab.api.sessions import clear_session_cookies, issue_session, set_session_cookies
from pacinglab.users import service as users_service
from pacinglab.users.schemas import LoginRequest, LoginResponse, UserRead

router = APIRouter(
    prefix="/auth", tags=["auth"], route_class=ETagRoute, responses=error_responses(500)
)


@router.post(
    "/login",
    response_model=LoginResponse,
    responses=error_responses(401, 422),
    summary="Sign in",
)
def login(
    body: LoginRequest, response: Response, db_session: SessionDep, settings: SettingsDep
) -> LoginResponse:
    """Check the email and password; set the session cookie `pacinglab_session` (HttpOnly)
    and the readable `pacinglab_csrf` cookie. Send the returned `csrf_token` as the header
    `X-CSRF-Token` on every write made with the cookie."""
    user = users_service.authenticate(
        db_session=db_session, email=body.email, password=body.password
    )
    claims = issue_session(settings, user)
    set_session_cookies(response, settings, claims)
    return LoginResponse(user=UserRead.model_validate(user), csrf_token=claims.csrf_token)


@router.post(
    "/logout",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(401, 403),
    summary="Sign out",
)
def logout(_user: CurrentUser, settings: SettingsDep) -> Response:
    """Drop the session cookies. (An API token stays valid: revoke it with DELETE /tokens.)"""
    response = Response(status_code=status.HTTP_204_NO_CONTENT)
    clear_session_cookies(response, settings)
    return response
