"""The dependencies of the routes, as `Annotated` aliases.

- `RuntimeDep`: the process's engine, sessions, blob folder and job queue.
- `SessionDep`: a database session whose transaction commits when the route has returned and
  its answer is serialised (before it is sent), and rolls back when the route raises; jobs
  deferred with `defer_job` are enqueued only after that commit. Routes never commit.
- `CurrentUser`: the signed-in user, from `Authorization: Bearer <API token>` or from the
  session cookie; a cookie-authenticated write (POST, PATCH, PUT, DELETE) must carry
  `X-CSRF-Token` equal to the `pacinglab_csrf` cookie (403 otherwise). No credentials: 401.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Annotated

import anyio
from fastapi import Depends, Request
from fastapi.security import APIKeyCookie, HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from pacinglab.api.problems import BEARER_CHALLENGE, ProblemError
from pacinglab.api.sessions import (
    CSRF_COOKIE,
    CSRF_HEADER,
    SESSION_COOKIE,
    SessionClaims,
    csrf_matches,
    decode_session,
    password_fingerprint,
)
from pacinglab.blobs import BlobStore
from pacinglab.db.engine import end_transaction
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


SettingsDep = Annotated[Settings, Depends(get_settings)]
BlobStoreDep = Annotated[BlobStore, Depends(get_blob_store)]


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


def _session_user(db_session: Session, claims: SessionClaims) -> User | None:
    user = db_session.get(User, claims.user_id)
    if user is None or password_fingerprint(user) != claims.password_fingerprint:
        return None
    return user


def get_current_user(
    request: Request,
    db_session: SessionDep,
    settings: SettingsDep,
    bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_scheme)],
    session_cookie: Annotated[str | None, Depends(session_scheme)],
) -> User:
    """The user of the request's API token or session cookie (module docstring)."""
    if bearer is not None:
        return users_service.authenticate_token(db_session=db_session, token=bearer.credentials)
    if session_cookie is None:
        raise _unauthenticated(
            "sign in with POST /api/v1/auth/login, or send `Authorization: Bearer <API token>`"
        )
    claims = decode_session(settings, session_cookie)
    user = None if claims is None else _session_user(db_session, claims)
    if claims is None or user is None:
        raise _unauthenticated("the session has expired or is not valid; sign in again")
    if request.method not in SAFE_METHODS and not csrf_matches(
        claims, request.cookies.get(CSRF_COOKIE), request.headers.get(CSRF_HEADER)
    ):
        raise ProblemError(
            403,
            f"a write with the session cookie needs the header {CSRF_HEADER} equal to the "
            f"{CSRF_COOKIE} cookie (the csrf_token the sign-in returned)",
            slug="csrf",
        )
    return user


CurrentUser = Annotated[User, Depends(get_current_user)]
