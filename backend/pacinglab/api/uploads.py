"""Upload size limits: a request body over the limit is refused with 413, early.

Two checks, both against `settings.max_upload_bytes`:

- `BodyLimitMiddleware` refuses a request whose `Content-Length` is over the limit plus
  `MULTIPART_OVERHEAD_BYTES` (room for the multipart headers and the form's other fields)
  before reading any of it, and stops reading a body sent without a length (chunked) once it
  passes that size;
- `read_upload` reads at most one byte more than the limit from the uploaded file and refuses
  the file if it got that byte.

`upload_encoding` states in the OpenAPI document which kinds of file a route's `file` field
takes (the multipart body's `encoding`); the file's content, not the part's media type, decides
how it is read.
"""

from __future__ import annotations

from typing import Any

from fastapi import UploadFile
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from pacinglab.api.problems import ProblemError, problem_response
from pacinglab.upload_checks import UPLOAD_FIELD, check_upload_size, too_large_message

MULTIPART_OVERHEAD_BYTES = 64 * 1024
UPLOAD_SLUG = "upload-too-large"

GPX, TCX, FIT = "application/gpx+xml", "application/vnd.garmin.tcx+xml", "application/vnd.ant.fit"
GEOJSON, CSV, ANY_BYTES = "application/geo+json", "text/csv", "application/octet-stream"
COURSE_MEDIA_TYPES = (GPX, TCX, FIT, GEOJSON, CSV, ANY_BYTES)
"""The course files `POST /courses` reads (any name or media type: their content decides)."""
RECORDING_MEDIA_TYPES = (FIT, TCX, GPX, CSV, ANY_BYTES)
"""The recordings `POST /athletes/{id}/tests` reads."""
REFUSED_FILES = (
    "Any other file (an image, an archive, an empty or damaged file) is refused (422 naming "
    "`file`) and nothing is stored."
)


def upload_encoding(media_types: tuple[str, ...]) -> dict[str, Any]:
    """The route's `openapi_extra`: the multipart body's `file` takes `media_types`."""
    encoding = {UPLOAD_FIELD: {"contentType": ", ".join(media_types)}}
    return {"requestBody": {"content": {"multipart/form-data": {"encoding": encoding}}}}


def too_large(limit_bytes: int, what: str = "the upload") -> ProblemError:
    """The 413 problem for an upload over `limit_bytes`."""
    return ProblemError(413, too_large_message(limit_bytes, what), slug=UPLOAD_SLUG)


class BodyLimitMiddleware:
    """Refuse request bodies over `max_upload_bytes + MULTIPART_OVERHEAD_BYTES` with a 413."""

    def __init__(self, app: ASGIApp, *, max_upload_bytes: int) -> None:
        self.app = app
        self.max_upload_bytes = max_upload_bytes
        self.max_body_bytes = max_upload_bytes + MULTIPART_OVERHEAD_BYTES

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        length = _content_length(scope)
        if length is not None and length > self.max_body_bytes:
            error = too_large(self.max_upload_bytes, f"the request body ({length} bytes)")
            response = problem_response(error.status_code, error.detail, slug=error.slug)
            await response(scope, receive, send)
            return
        received = 0

        async def limited_receive() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_body_bytes:
                    raise too_large(self.max_upload_bytes, "the request body")
            return message

        await self.app(scope, limited_receive, send)


def _content_length(scope: Scope) -> int | None:
    for name, value in scope.get("headers", ()):
        if name == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None
    return None


def read_upload(file: UploadFile, max_upload_bytes: int) -> bytes:
    """The uploaded file's bytes; UploadTooLarge (413) when it has more than `max_upload_bytes`."""
    file.file.seek(0)
    data = file.file.read(max_upload_bytes + 1)
    check_upload_size(len(data), max_upload_bytes, file.filename or "the file")
    return data
