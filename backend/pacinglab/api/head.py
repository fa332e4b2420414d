"""HEAD on every GET route: the same status and headers as GET, no body (RFC 9110 §9.3.2).

The API's routes are registered for GET alone (the OpenAPI document lists GET operations; HEAD
is implied by HTTP for every one of them). `HeadAsGetMiddleware` answers a HEAD request whose
path has no route of its own for HEAD (the dashboard's pages, the vendored scripts and
/static already have one) but a route for GET by running that GET and sending its status and
headers, `Content-Length` and `ETag` included, without the body. A HEAD on a path without GET
is left to the router: a 405 whose `Allow` names the path's methods
(`pacinglab.api.problems.allowed_methods`, which adds HEAD wherever GET is).

The GET runs as a GET everywhere inside (authentication, the read cache, the ETag's 304);
`requested_method` gives the method the client sent, for the words of a 405's detail.
"""

from __future__ import annotations

from starlette.routing import Match, Router
from starlette.types import ASGIApp, Message, Receive, Scope, Send

HEAD_AS_GET = "pacinglab.head_as_get"
"""The scope key set on a HEAD request answered by its path's GET route."""


def requested_method(scope: Scope) -> str:
    """The method the client sent: HEAD for a HEAD answered by a GET route."""
    return "HEAD" if scope.get(HEAD_AS_GET) else scope["method"]


class HeadAsGetMiddleware:
    """Answer HEAD on a path that has a GET route but no HEAD route with that GET, bodiless."""

    def __init__(self, app: ASGIApp, *, router: Router) -> None:
        self.app = app
        self.router = router

    def _needs_get(self, scope: Scope) -> bool:
        as_get = {**scope, "method": "GET"}
        found_get = False
        for route in self.router.routes:
            match, _ = route.matches(scope)
            if match is Match.FULL:
                return False  # a route of its own for HEAD (or any method: a mount)
            found_get = found_get or route.matches(as_get)[0] is Match.FULL
        return found_get

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] != "HEAD" or not self._needs_get(scope):
            await self.app(scope, receive, send)
            return

        async def send_without_body(message: Message) -> None:
            if message["type"] != "http.response.body":
                await send(message)
            elif not message.get("more_body", False):
                await send({"type": "http.response.body", "body": b"", "more_body": False})

        await self.app({**scope, "method": "GET", HEAD_AS_GET: True}, receive, send_without_body)
