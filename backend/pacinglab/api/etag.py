"""Entity tags on GET answers: a strong validator (the SHA-256 of the body), and 304 Not
Modified when the request's `If-None-Match` names it.

`ETagRoute` is the route class of every API router: after a GET route's answer is serialised,
it hashes the body, sets `ETag` and `Cache-Control: private, no-cache` (caches keep the answer
but ask again each time), and answers 304 with no body when the client already has it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import Request, Response
from fastapi.routing import APIRoute
from starlette.responses import StreamingResponse

CACHE_CONTROL = "private, no-cache"
NOT_MODIFIED: dict[int | str, dict[str, Any]] = {
    304: {"description": "Not Modified: `If-None-Match` names the current ETag; no body."}
}


def entity_tag(body: bytes) -> str:
    """The strong entity tag of a body: its SHA-256, quoted."""
    return f'"{hashlib.sha256(body).hexdigest()}"'


def none_match(if_none_match: str | None, tag: str) -> bool:
    """True when `If-None-Match` names `tag` (or is `*`); weak comparison, RFC 9110 §13.1.2."""
    if not if_none_match:
        return False
    candidates = [part.strip() for part in if_none_match.split(",")]
    return any(c == "*" or c.removeprefix("W/") == tag for c in candidates)


class ETagRoute(APIRoute):
    """A route whose successful GET answers carry an ETag (module docstring)."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def tagged(request: Request) -> Response:
            response = await handler(request)
            if (
                request.method != "GET"
                or response.status_code != 200
                or isinstance(response, StreamingResponse)
            ):
                return response
            tag = entity_tag(bytes(response.body))
            response.headers["ETag"] = tag
            response.headers["Cache-Control"] = CACHE_CONTROL
            if none_match(request.headers.get("if-none-match"), tag):
                return Response(
                    status_code=304, headers={"ETag": tag, "Cache-Control": CACHE_CONTROL}
                )
            return response

        return tagged
