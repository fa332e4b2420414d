"""Sign-in and sign-out of the browser: the session cookie and its CSRF token.

Sign-in holds no database session and no request thread while the password is checked: it
reads the account's hash in one short transaction, checks the password in the hashing
executor (`pacinglab.api.hashing`), and starts the session in a second short transaction.
Attempts are throttled per account and per client address (`pacinglab.api.throttle`).
"""

from __future__ import annotations

from fastapi import APIRouter, Request, Response, status
from sqlalchemy.orm import Session

from pacinglab.api.deps import (
    CurrentUser,
    LoginThrottleDep,
    PasswordHashingDep,
    RuntimeDep,
    SessionDep,
    SettingsDep,
    in_transaction,
)
from pacinglab.api.etag import ETagRoute
from pacinglab.api.problems import ProblemError, error_responses
from pacinglab.api.sessions import (
    SESSION_LIFETIME_S,
    clear_session_cookies,
    new_csrf_token,
    new_session_id,
    session_id_hash,
    set_session_cookies,
)
from pacinglab.errors import AuthenticationFailed
from pacinglab.settings import Settings
from pacinglab.users import service as users_service
from pacinglab.users.models import User
from pacinglab.users.passwords import UNKNOWN_USER_HASH, needs_rehash
from pacinglab.users.schemas import LoginRequest, LoginResponse, UserRead

router = APIRouter(
    prefix="/auth", tags=["auth"], route_class=ETagRoute, responses=error_responses(500)
)


async def start_browser_session(
    runtime: RuntimeDep,
    settings: Settings,
    response: Response,
    *,
    user_id: int,
    password_hash: str | None = None,
) -> tuple[User, str]:
    """Start a browser session of the user and set its cookies on `response`; with
    `password_hash`, replace the user's (a rehash, or a password just set). The user, and the
    session's CSRF token."""
    session_id, csrf_token = new_session_id(), new_csrf_token()

    def start(*, db_session: Session) -> User:
        user = users_service.get(db_session=db_session, user_id=user_id)
        if password_hash is not None:
            user.password_hash = password_hash
        users_service.start_session(
            db_session=db_session,
            user_id=user_id,
            id_hash=session_id_hash(settings, session_id),
            csrf_token=csrf_token,
            lifetime_s=SESSION_LIFETIME_S,
        )
        return user

    user = await in_transaction(runtime, start)
    set_session_cookies(response, settings, session_id=session_id, csrf_token=csrf_token)
    return user, csrf_token


def client_address(request: Request) -> str:
    """The address the request came from, as the server settled it: the connecting peer's,
    or, where the peer is a proxy of PACINGLAB_TRUSTED_PROXIES, the one it forwarded
    (uvicorn's `forwarded_allow_ips`). Never read from X-Forwarded-For here: a client
    would choose its own."""
    return request.client.host if request.client else "unknown"


@router.post(
    "/login",
    response_model=LoginResponse,
    responses=error_responses(401, 422, 429),
    summary="Sign in",
)
async def login(
    body: LoginRequest,
    request: Request,
    response: Response,
    runtime: RuntimeDep,
    hashing: PasswordHashingDep,
    throttle: LoginThrottleDep,
) -> LoginResponse:
    """Check the email and password; set the session cookie `pacinglab_session` (HttpOnly)
    and the readable `pacinglab_csrf` cookie. Send the returned `csrf_token` as the header
    `X-CSRF-Token` on every write made with the cookie. After five attempts for one account
    (twenty from one address), each next one must wait twice as long as the last: 429 with
    `Retry-After` (seconds) when it comes too early."""
    address = client_address(request)
    wait_s = throttle.begin(email=body.email, address=address)
    if wait_s:
        raise ProblemError(
            429,
            f"too many sign-in attempts for this account or from this address; try again in "
            f"{wait_s} s",
            slug="too-many-attempts",
            headers={"Retry-After": str(wait_s)},
        )
    found = await in_transaction(runtime, users_service.password_hash_of, email=body.email)
    matches = await hashing.verify(UNKNOWN_USER_HASH if found is None else found[1], body.password)
    if found is None or not matches:
        raise AuthenticationFailed("wrong email or password")
    throttle.succeeded(email=body.email, address=address)
    user_id, password_hash = found
    rehashed = await hashing.hash(body.password) if needs_rehash(password_hash) else None
    user, csrf_token = await start_browser_session(
        runtime, runtime.settings, response, user_id=user_id, password_hash=rehashed
    )
    return LoginResponse(user=UserRead.model_validate(user), csrf_token=csrf_token)


@router.post(
    "/logout",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(401, 403),
    summary="Sign out",
)
def logout(
    request: Request, _user: CurrentUser, db_session: SessionDep, settings: SettingsDep
) -> Response:
    """End this browser's session on the server and drop its cookies: the session cookie no
    longer signs in, even if a copy of it was kept. (An API token stays valid: revoke it with
    DELETE /tokens/{id}.)"""
    session_id = request.state.browser_session_id
    if session_id is not None:
        users_service.end_session(db_session=db_session, session_id=session_id)
    response = Response(status_code=status.HTTP_204_NO_CONTENT)
    clear_session_cookies(response, settings)
    return response
