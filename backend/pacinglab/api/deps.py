"""The dependencies of the routes, as `Annotated` aliases.

- `RuntimeDep`: the process's engine, sessions, blob folder and job queue.
- `SessionDep`: a database session whose transaction commits when the route has returned and
  its answer is serialised (before it is sent), and rolls back when the route raises; jobs
  deferred with `defer_job` are enqueued only after that commit. Routes never commit.
- `CurrentUser`: the signed-in user, from `Authorization: Bearer <API token>` or from the
  session cookie; a cookie-authenticated write (POST, PATCH, PUT, DELETE) must carry
  `X-CSRF-Token` equal to the `pacinglab_csrf` cookie (403 otherwise). No credentials: 401.
  The browser session it came by, if any, is `request.state.browser_session_id`.
- `SignedIn`: the same, checked in a transaction of its own that has ended when the route
  starts, for the routes that wait for a password hash (`PasswordHashingDep`) and must hold
  no database session meanwhile; they write with `in_transaction`.
- `PasswordHashingDep`, `LoginThrottleDep`: the process's password-hashing executor and
  sign-in throttle.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from typing import Annotated, Any, TypeVar

import anyio
from fastapi import Depends, Request
from fastapi.security import APIKeyCookie, HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from pacinglab.api.hashing import PasswordHashing
from pacinglab.api.problems import BEARER_CHALLENGE, ProblemError
from pacinglab.api.sessions import (
    CSRF_COOKIE,
    CSRF_HEADER,
    SESSION_COOKIE,
    csrf_matches,
    session_id_hash,
)
from pacinglab.api.throttle import LoginThrottle
from pacinglab.blobs import BlobStore
from pacinglab.db.engine import end_transaction, transaction
from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings
from pacinglab.users import service as users_service
from pacinglab.users.models import User

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})

bearer_scheme = HTTPBearer(
    auto_error=False,
    bearerFormat="plt_…",
    description="An API token made with `POST /api/v1/tokens`; needs no CSRF header.",
)
session_scheme = APIKeyCookie(
    name=SESSION_COOKIE,
    auto_error=False,
    description=(
        "The session cookie set by `POST /api/v1/auth/login`. Writes with it need the header "
        f"`{CSRF_HEADER}` equal to the `{CSRF_COOKIE}` cookie."
    ),
)


async def get_runtime(request: Request) -> Runtime:
    """The runtime the application started in its lifespan."""
    runtime = getattr(request.app.state, "runtime", None)
    if runtime is None:
        raise RuntimeError("the application has not started: run it inside its lifespan")
    return runtime


RuntimeDep = Annotated[Runtime, Depends(get_runtime)]


async def get_settings(runtime: RuntimeDep) -> Settings:
    """The settings the application runs with."""
    return runtime.settings


async def get_blob_store(runtime: RuntimeDep) -> BlobStore:
    """The folder of uploaded files."""
    return runtime.blob_store


async def get_password_hashing(request: Request) -> PasswordHashing:
    """The executor that hashes and checks passwords (`pacinglab.api.hashing`)."""
    return request.app.state.password_hashing


async def get_login_throttle(request: Request) -> LoginThrottle:
    """The sign-in throttle (`pacinglab.api.throttle`)."""
    return request.app.state.login_throttle


SettingsDep = Annotated[Settings, Depends(get_settings)]
BlobStoreDep = Annotated[BlobStore, Depends(get_blob_store)]
PasswordHashingDep = Annotated[PasswordHashing, Depends(get_password_hashing)]
LoginThrottleDep = Annotated[LoginThrottle, Depends(get_login_throttle)]

T = TypeVar("T")


async def in_transaction(runtime: Runtime, work: Callable[..., T], /, **kwargs: Any) -> T:
    """`work(db_session=..., **kwargs)` in a transaction of its own, in a worker thread: it
    commits when `work` returns and rolls back when it raises."""

    def run() -> T:
        with transaction(runtime.session_factory) as db_session:
            return work(db_session=db_session, **kwargs)

    return await run_in_threadpool(run)


async def get_db_session(runtime: RuntimeDep) -> AsyncIterator[Session]:
    """A session in a transaction that ends with the route (see the module docstring).

    Made on the event loop (a new session touches no database until its first statement),
    ended in a worker thread (the commit or rollback does): one thread hop, not two."""
    db_session = runtime.session_factory()
    try:
        yield db_session
    except BaseException:
        with anyio.CancelScope(shield=True):
            await run_in_threadpool(end_transaction, db_session, commit=False)
        raise
    with anyio.CancelScope(shield=True):
        await run_in_threadpool(end_transaction, db_session, commit=True)


MAX_CONCURRENT_SESSIONS = 10
"""Requests inside a database session at once; the others wait, without holding a thread.

Below both the worker threads of sync routes (40) and the connections of an engine's pool
(15), so a request that holds a connection, or SQLite's write lock, always finds a thread to
commit and release it: with more sessions than threads, every thread could be waiting for a
lock whose holder needs a thread to commit."""

SessionDep = Annotated[
    Session,
    Depends(get_db_session, scope="function", max_concurrency=MAX_CONCURRENT_SESSIONS),
]


def _unauthenticated(detail: str) -> ProblemError:
    return ProblemError(401, detail, slug="unauthenticated", headers=BEARER_CHALLENGE)


@dataclass(frozen=True)
class Credentials:
    """What a request signed in with: an API token, or a session cookie."""

    bearer: str | None
    session_cookie: str | None
    method: str
    csrf_cookie: str | None
    csrf_header: str | None


async def _credentials(
    request: Request,
    bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_scheme)],
    session_cookie: Annotated[str | None, Depends(session_scheme)],
) -> Credentials:
    """The request's credentials, read on the event loop (no thread hop)."""
    return Credentials(
        bearer=None if bearer is None else bearer.credentials,
        session_cookie=session_cookie,
        method=request.method,
        csrf_cookie=request.cookies.get(CSRF_COOKIE),
        csrf_header=request.headers.get(CSRF_HEADER),
    )


CredentialsDep = Annotated[Credentials, Depends(_credentials)]


def authenticate(
    *, db_session: Session, settings: Settings, credentials: Credentials
) -> tuple[User, int | None]:
    """The user of these credentials and the id of the browser session they came by (None for
    an API token); 401 or 403 problems otherwise (module docstring)."""
    if credentials.bearer is not None:
        token = credentials.bearer
        return users_service.authenticate_token(db_session=db_session, token=token), None
    if credentials.session_cookie is None:
        raise _unauthenticated(
            "sign in with POST /api/v1/auth/login, or send `Authorization: Bearer <API token>`"
        )
    found = users_service.session_user(
        db_session=db_session, id_hash=session_id_hash(settings, credentials.session_cookie)
    )
    if found is None:
        raise _unauthenticated("the session has ended or expired; sign in again")
    user, browser_session = found
    if credentials.method not in SAFE_METHODS and not csrf_matches(
        browser_session.csrf_token, credentials.csrf_cookie, credentials.csrf_header
    ):
        raise ProblemError(
            403,
            f"a write with the session cookie needs the header {CSRF_HEADER} equal to the "
            f"{CSRF_COOKIE} cookie (the csrf_token the sign-in returned)",
            slug="csrf",
        )
    return user, browser_session.id


def get_current_user(
    request: Request, db_session: SessionDep, settings: SettingsDep, credentials: CredentialsDep
) -> User:
    """The user of the request's API token or session cookie (module docstring)."""
    user, request.state.browser_session_id = authenticate(
        db_session=db_session, settings=settings, credentials=credentials
    )
    return user


CurrentUser = Annotated[User, Depends(get_current_user)]


async def get_signed_in_user(
    request: Request, runtime: RuntimeDep, credentials: CredentialsDep
) -> User:
    """`get_current_user` in a transaction of its own, ended before the route runs."""
    user, request.state.browser_session_id = await in_transaction(
        runtime, authenticate, settings=runtime.settings, credentials=credentials
    )
    return user


SignedIn = Annotated[User, Depends(get_signed_in_user)]
