"""The signed-in user: who they are, their password, and signing out everywhere."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response, status
from sqlalchemy.orm import Session

from pacinglab.api.deps import (
    CurrentUser,
    PasswordHashingDep,
    RuntimeDep,
    SessionDep,
    SettingsDep,
    SignedIn,
    in_transaction,
)
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.problems import error_responses
from pacinglab.api.routes.auth import start_browser_session
from pacinglab.api.sessions import SESSION_COOKIE, clear_session_cookies
from pacinglab.errors import FieldError
from pacinglab.users import service as users_service
from pacinglab.users.schemas import PasswordChange, SignedOut, UserRead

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
async def change_password(
    body: PasswordChange,
    request: Request,
    user: SignedIn,
    runtime: RuntimeDep,
    hashing: PasswordHashingDep,
) -> Response:
    """Replace your password, giving the current one (422 naming `current_password` when it
    is wrong; `new_password` when the new one has fewer than 10 characters, is one character
    repeated, is one of the most commonly used passwords, or is the current one). Every
    browser session of yours ends; the browser that asks stays signed in with a new session
    cookie. API tokens stay valid (revoke them with `POST /users/me/sign-out-everywhere`)."""
    if not await hashing.verify(user.password_hash, body.current_password):
        raise FieldError(users_service.WRONG_CURRENT_PASSWORD, loc=("current_password",))
    users_service.check_password_change(
        current_password=body.current_password, new_password=body.new_password
    )
    password_hash = await hashing.hash(body.new_password)

    def replace(*, db_session: Session) -> None:
        account = users_service.get(db_session=db_session, user_id=user.id)
        users_service.set_password_hash(
            db_session=db_session, user=account, password_hash=password_hash
        )

    await in_transaction(runtime, replace)
    response = Response(status_code=status.HTTP_204_NO_CONTENT)
    if _signed_in_by_cookie(request):
        await start_browser_session(runtime, runtime.settings, response, user_id=user.id)
    return response


@router.post(
    "/me/sign-out-everywhere",
    response_model=SignedOut,
    responses=error_responses(403),
    summary="Sign out everywhere",
)
def sign_out_everywhere(
    user: CurrentUser, db_session: SessionDep, settings: SettingsDep, response: Response
) -> SignedOut:
    """End every browser session of yours, this one included, and revoke all your API
    tokens. Your password stays what it is."""
    ended, revoked = users_service.sign_out_everywhere(db_session=db_session, user=user)
    clear_session_cookies(response, settings)
    return SignedOut(ended_sessions=ended, revoked_tokens=revoked)
