"""Errors as RFC 9457 problem documents (`application/problem+json`).

Every 4xx and 5xx answer of the service is a problem document: `type` (a URI naming the kind
of problem, `about:blank` when the status says it all), `title` (the status in words, the same
for every problem of a type), `status`, `detail` (what went wrong this time, in words a person
can act on) and, for request validation, `errors` (one entry per bad field).

Service errors map to statuses here, in one place: `InputError` 422 (its `UploadTooLarge` 413),
`NotFound` 404, `Forbidden` 403, `Conflict` 409, `AuthenticationFailed` 401 (with
`WWW-Authenticate: Bearer`), `QueueFull` 429 (with `Retry-After`), `PreconditionFailed` 412
and `PreconditionRequired` 428 (a write's `If-Match`). A `FieldError` (an
`InputError` of one field of the request) also gets its `errors` entry, `loc` under the part
of the request the field is in: `["body", "options", "w0_j"]`, `["query", "segments"]`,
`["path", "name"]`.
A database too busy to answer in time (SQLite's "database is locked" after its busy timeout;
PostgreSQL's lock, statement-timeout, serialization and deadlock failures) is a 503 with
`Retry-After`: nothing was written, and the same request can be sent again. So is a lost
database connection (the server restarted or ended the session, SQLSTATE class 08 or 57P01–03):
the pool drops it, checks the next one before use (`pool_pre_ping`), and the next request runs.
A 405 lists in `Allow` every method the API documents on the path, not only those of one of its
routes, and HEAD wherever GET is (`pacinglab.api.head` answers it). A path whose id segment
is not a whole number (`GET /solves/batch`, `/athletes/abc`) names no resource: it is answered
as if no route had matched, 405 where another route has that path (`Allow: POST` for
/solves/batch), 404 otherwise, never a 422 about the id.
A JSON body that cannot be read (not JSON, not UTF-8, sent as another media type) keeps the
framework's status with words of our own (`pacinglab.api.body_errors`); one with a key the
route does not know is a 422 naming it and the nearest known key (`pacinglab.request_body`),
the detail giving that before any other issue.
Anything else is a 500 whose detail says nothing about the code; the traceback goes to the log.
The 500 is a whole answer on a connection that stays open: Starlette's handler of unhandled
errors raises the error again once it has answered, and uvicorn then drops the keep-alive
connection without `Connection: close`, so a client's next request on it failed.
`InternalErrorMiddleware`, outside everything else, ends the error there; it answers the 500
itself where nothing was sent yet (an error in a middleware outside Starlette's handler).
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from http import HTTPStatus
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field
from sqlalchemy.exc import DBAPIError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from pacinglab.api.body_errors import (
    invalid_json_detail,
    unreadable_body_detail,
    wrong_content_type_detail,
)
from pacinglab.api.head import requested_method
from pacinglab.errors import (
    AuthenticationFailed,
    Conflict,
    FieldError,
    Forbidden,
    InputError,
    NotFound,
    PreconditionFailed,
    PreconditionRequired,
    QueueFull,
    UploadTooLarge,
)
from pacinglab.request_body import UNKNOWN_KEY

logger = logging.getLogger(__name__)

PROBLEM_MEDIA_TYPE = "application/problem+json"
PROBLEM_TYPE_PREFIX = "urn:pacinglab:problem:"
BEARER_CHALLENGE = {"WWW-Authenticate": "Bearer"}
RETRY_AFTER_S = 2
"""What a 503 for a busy database asks the client to wait before sending the request again."""
_SQLITE_BUSY = ("database is locked", "database table is locked", "database is busy")
_HTTP_METHODS = frozenset({"GET", "PUT", "POST", "DELETE", "OPTIONS", "HEAD", "PATCH", "TRACE"})
_POSTGRES_BUSY = frozenset({"55P03", "57014", "40001", "40P01"})
"""lock_not_available, query_canceled (a statement or lock timeout), serialization_failure,
deadlock_detected."""
_POSTGRES_GONE = frozenset({"57P01", "57P02", "57P03"})
"""admin_shutdown (`pg_terminate_backend`), crash_shutdown, cannot_connect_now; and class 08,
connection exceptions."""


class ValidationIssue(BaseModel):
    """One field of a request that failed validation."""

    loc: list[str | int] = Field(description="Where the field is: body, query, path, and keys.")
    msg: str = Field(description="What is wrong with it.")
    type: str = Field(description="The kind of validation error (pydantic's error type).")


class Problem(BaseModel):
    """An RFC 9457 problem document."""

    type: str = Field(
        default="about:blank",
        description="A URI naming the kind of problem; `about:blank` when the status says it all.",
        examples=["urn:pacinglab:problem:not-found"],
    )
    title: str = Field(description="The status in words.", examples=["Not Found"])
    status: int = Field(description="The HTTP status code.", examples=[404])
    detail: str | None = Field(
        default=None,
        description="What went wrong with this request, and what to do about it.",
        examples=["no athlete 7 among the athletes you can see"],
    )
    errors: list[ValidationIssue] | None = Field(
        default=None, description="For request validation (422): one entry per bad field."
    )


class ProblemError(StarletteHTTPException):
    """Raise to answer with a problem document of `status`; `slug` names its type.

    An HTTP exception, so that it passes unchanged through the framework's body reading.
    """

    def __init__(
        self,
        status: int,
        detail: str,
        *,
        slug: str | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(status, detail, headers)
        self.slug = slug


def problem_response(
    status: int,
    detail: str | None,
    *,
    slug: str | None = None,
    headers: dict[str, str] | None = None,
    errors: list[dict[str, Any]] | None = None,
) -> JSONResponse:
    """A problem document response."""
    document = Problem(
        type=PROBLEM_TYPE_PREFIX + slug if slug else "about:blank",
        title=_title(status),
        status=status,
        detail=detail,
        errors=[ValidationIssue(**error) for error in errors] if errors is not None else None,
    )
    return JSONResponse(
        document.model_dump(exclude_none=True),
        status_code=status,
        headers=headers,
        media_type=PROBLEM_MEDIA_TYPE,
    )


def _title(status: int) -> str:
    try:
        return HTTPStatus(status).phrase
    except ValueError:
        return "Error"


_DESCRIPTIONS = {
    400: "Bad Request: the request could not be read.",
    401: "Unauthorized: no valid credentials (a session cookie or `Authorization: Bearer`).",
    403: "Forbidden: your role does not allow this, or a cookie write lacks `X-CSRF-Token`.",
    404: "Not Found: no such resource among those you can see.",
    405: "Method Not Allowed.",
    409: "Conflict: the resource is not in a state that allows this.",
    412: "Precondition Failed: `If-Match` names a version that is no longer the current one.",
    413: "Content Too Large: the upload is over the size limit.",
    422: "Unprocessable Content: the input is invalid; `detail` and `errors` say why.",
    428: "Precondition Required: send `If-Match` with the version the write replaces.",
    429: "Too Many Requests: wait the seconds `Retry-After` gives, then try again.",
    500: "Internal Server Error.",
    503: "Service Unavailable: the database is busy; send the request again after `Retry-After`.",
}


def error_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI `responses` entries of these error statuses, each a problem document."""
    return {
        status: {
            "description": _DESCRIPTIONS.get(status, _title(status)),
            "content": {PROBLEM_MEDIA_TYPE: {"schema": {"$ref": "#/components/schemas/Problem"}}},
        }
        for status in statuses
    }


def _issue(error: dict[str, Any]) -> dict[str, Any]:
    return {
        "loc": [part if isinstance(part, int) else str(part) for part in error.get("loc", ())],
        # a validator's refusal in our own words, without pydantic's "Value error, " before it
        "msg": str(error.get("msg", "")).removeprefix("Value error, "),
        "type": str(error.get("type", "")),
    }


def _validation_detail(issues: list[dict[str, Any]]) -> str:
    """The first issue in words, an unknown key before any other: a misspelt key also makes
    the key it stands for missing, and the unknown key's words name both."""
    if not issues:
        return "the request is invalid"
    first = next((issue for issue in issues if issue["type"] == UNKNOWN_KEY), issues[0])
    where = ".".join(str(part) for part in first["loc"]) or "request"
    more = f" (and {len(issues) - 1} more)" if len(issues) > 1 else ""
    return f"{where}: {first['msg']}{more}"


async def _http_exception(request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, StarletteHTTPException)
    detail = error.detail if isinstance(error.detail, str) else str(error.detail)
    headers = dict(error.headers) if error.headers else None
    unreadable = unreadable_body_detail(error)
    if unreadable is not None:
        detail = unreadable
    elif error.status_code == 404 and detail == "Not Found":
        detail = f"no route {request.url.path}; the API is under /api/v1 (see /docs)"
    elif error.status_code == 405:
        allowed = allowed_methods(request)
        if allowed:
            headers = {**(headers or {}), "Allow": ", ".join(allowed)}
        if detail == "Method Not Allowed":
            detail = f"{requested_method(request.scope)} is not allowed on {request.url.path}"
            if allowed:
                detail += f"; it allows {', '.join(allowed)}"
    return problem_response(error.status_code, detail, headers=headers)


@dataclass(frozen=True)
class _PathTemplate:
    """One path of the OpenAPI document: what it matches, and the methods it has."""

    pattern: re.Pattern[str]
    methods: frozenset[str]


def _path_templates(app: Any) -> list[_PathTemplate]:
    """The paths of the app's OpenAPI document as patterns, `{name}` matching a segment (digits
    only for an integer parameter). Made once per app."""
    templates = getattr(app.state, "path_templates", None)
    if templates is not None:
        return templates
    templates = []
    for template, item in app.openapi().get("paths", {}).items():
        operations = {m: o for m, o in item.items() if m.upper() in _HTTP_METHODS}
        integers = {
            param["name"]
            for operation in operations.values()
            for param in operation.get("parameters", [])
            if param.get("in") == "path" and param.get("schema", {}).get("type") == "integer"
        }
        pattern = "^"
        for part in re.split(r"(\{[^}]+\})", template):
            if part.startswith("{"):
                pattern += "[0-9]+" if part[1:-1] in integers else "[^/]+"
            else:
                pattern += re.escape(part)
        templates.append(
            _PathTemplate(re.compile(pattern + "$"), frozenset(m.upper() for m in operations))
        )
    app.state.path_templates = templates
    return templates


def allowed_methods(request: Request) -> list[str]:
    """Every method the API documents on the request's path, and HEAD where GET is, sorted
    (`/solves/batch` has POST only: "batch" is no solve id)."""
    path = request.scope["path"]
    methods: set[str] = set()
    for template in _path_templates(request.app):
        if template.pattern.match(path):
            methods |= template.methods
    if "GET" in methods:
        methods.add("HEAD")
    return sorted(methods)


def _no_such_path(request: Request, issues: list[dict[str, Any]]) -> JSONResponse | None:
    """The 404 or 405 for a path whose integer parameter is not a whole number ("batch" where
    a solve id goes): the path names no resource, so it is answered as if no route matched."""
    if not issues or not all(
        issue["loc"][:1] == ["path"] and issue["type"] == "int_parsing" for issue in issues
    ):
        return None
    path = request.scope["path"]
    allowed = allowed_methods(request)
    if allowed:
        return problem_response(
            405,
            f"{requested_method(request.scope)} is not allowed on {path}; "
            f"it allows {', '.join(allowed)}",
            headers={"Allow": ", ".join(allowed)},
        )
    return problem_response(
        404, f"no route {path}; an id in a path is a whole number from 1 (the paths are at /docs)"
    )


async def _validation_error(request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, RequestValidationError)
    raw = list(error.errors())
    issues = [_issue(e) for e in raw]
    not_a_path = _no_such_path(request, issues)
    if not_a_path is not None:
        return not_a_path
    detail = wrong_content_type_detail(request, raw)
    for issue, found in zip(issues, raw, strict=True):
        if found.get("type") == "json_invalid":
            detail = issue["msg"] = invalid_json_detail(found, error.body)
    if detail is not None and len(issues) == 1:
        issues[0]["msg"] = detail
    detail = detail or _validation_detail(issues)
    return problem_response(422, detail, slug="validation-error", errors=issues)


async def _problem(_request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, ProblemError)
    headers = dict(error.headers) if error.headers else None
    return problem_response(error.status_code, error.detail, slug=error.slug, headers=headers)


_SERVICE_ERRORS: tuple[tuple[type[Exception], int, str, dict[str, str] | None], ...] = (
    (UploadTooLarge, 413, "upload-too-large", None),
    (InputError, 422, "invalid-input", None),
    (NotFound, 404, "not-found", None),
    (Forbidden, 403, "forbidden", None),
    (Conflict, 409, "conflict", None),
    (PreconditionFailed, 412, "precondition-failed", None),
    (PreconditionRequired, 428, "precondition-required", None),
    (AuthenticationFailed, 401, "unauthenticated", BEARER_CHALLENGE),
)


def _service_error_handler(status: int, slug: str, headers: dict[str, str] | None):
    async def handle(_request: Request, error: Exception) -> JSONResponse:
        errors = None
        if isinstance(error, FieldError):
            loc = [error.part, *error.loc]
            errors = [{"loc": loc, "msg": str(error), "type": "value_error"}]
        return problem_response(status, str(error), slug=slug, headers=headers, errors=errors)

    return handle


async def _queue_full(_request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, QueueFull)
    return problem_response(
        429, str(error), slug="queue-full", headers={"Retry-After": str(error.retry_after_s)}
    )


def database_busy(error: DBAPIError) -> bool:
    """Whether a database error says the database was too busy (locked, timed out), not that
    the statement was wrong."""
    original = error.orig
    code = getattr(original, "sqlstate", None) or getattr(original, "pgcode", None)
    if code in _POSTGRES_BUSY:
        return True
    message = str(original).lower()
    return any(text in message for text in _SQLITE_BUSY)


def database_connection_lost(error: DBAPIError) -> bool:
    """Whether a database error says the connection was lost (closed, terminated, refused)."""
    original = error.orig
    code = getattr(original, "sqlstate", None) or getattr(original, "pgcode", None) or ""
    return bool(error.connection_invalidated) or code in _POSTGRES_GONE or code.startswith("08")


async def _database_error(request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, DBAPIError)
    if database_connection_lost(error):
        logger.warning(
            "database connection lost on %s %s: %s", request.method, request.url.path, error.orig
        )
        return problem_response(
            503,
            f"the connection to the database was lost; the request may not have been applied: "
            f"send it again in {RETRY_AFTER_S} s",
            slug="database-unavailable",
            headers={"Retry-After": str(RETRY_AFTER_S)},
        )
    if not database_busy(error):
        return await _unhandled(request, error)
    logger.warning("database busy on %s %s: %s", request.method, request.url.path, error.orig)
    return problem_response(
        503,
        f"the database is busy with other writes; nothing was changed: send the request again "
        f"in {RETRY_AFTER_S} s",
        slug="database-busy",
        headers={"Retry-After": str(RETRY_AFTER_S)},
    )


INTERNAL_ERROR_DETAIL = "the service hit an internal error; try again, and report it if it persists"


def internal_error_response() -> JSONResponse:
    """The 500 problem document of an unhandled error (it says nothing about the code)."""
    return problem_response(500, INTERNAL_ERROR_DETAIL, slug="internal-error")


async def _unhandled(request: Request, error: Exception) -> JSONResponse:
    logger.error("unhandled error on %s %s", request.method, request.url.path, exc_info=error)
    return internal_error_response()


class InternalErrorMiddleware:
    """End an unhandled error of an HTTP request here, so that uvicorn keeps the connection.

    Answered in full already (by `_unhandled`, which logged it): nothing more to do. Nothing
    sent yet: log the traceback and answer the 500 problem document, with `headers` (the
    security headers, when this wraps their middleware). Part of an answer sent: raised
    again, for uvicorn to close the connection, the only way to tell the client the answer
    is cut short.
    """

    def __init__(self, app: ASGIApp, *, headers: dict[str, str] | None = None) -> None:
        self.app = app
        self.headers = headers or {}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = finished = False

        async def tracked_send(message: Message) -> None:
            nonlocal started, finished
            if message["type"] == "http.response.start":
                started = True
            elif message["type"] == "http.response.body" and not message.get("more_body"):
                finished = True
            await send(message)

        try:
            await self.app(scope, receive, tracked_send)
        except Exception:
            if finished:
                return
            if started:
                raise
            logger.exception("unhandled error on %s %s", scope["method"], scope["path"])
            response = internal_error_response()
            response.headers.update(self.headers)
            await response(scope, receive, send)


def install_problem_handlers(app: FastAPI) -> None:
    """Answer every error of `app` with a problem document."""
    app.add_exception_handler(StarletteHTTPException, _http_exception)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(ProblemError, _problem)
    for error_class, status, slug, headers in _SERVICE_ERRORS:
        app.add_exception_handler(error_class, _service_error_handler(status, slug, headers))
    app.add_exception_handler(QueueFull, _queue_full)
    app.add_exception_handler(DBAPIError, _database_error)
    app.add_exception_handler(Exception, _unhandled)
