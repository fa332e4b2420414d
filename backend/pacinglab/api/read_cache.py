"""Answers to repeated GETs from memory, for as long as the database has not changed.

A dashboard polls the same few resources (an athlete, a solve's progress) while nothing
changes; each answer costs authentication, two or three queries and serialisation (about
4 ms of one core here), the same answer from memory about 0.1 ms. `ReadCacheMiddleware` keeps
the successful answers of GETs under `/api/v1/` and answers the same request again from memory
while all of these hold:

- the database has not changed: the runtime's `change_watch` (`pacinglab.db.changes`) reads
  the same commit counter as before the answer was computed. Any commit, by this process or
  another (a job's progress, a PATCH, a revoked token, a changed password), empties the cache,
  so an answer is never staler than the last commit. Without a watch (PostgreSQL) nothing is
  kept;
- the request is the same: method, path, query, `Host`, `Authorization` and `Cookie` headers
  (the credentials are part of the key: one user's answer is never another's);
- the answer is younger than `max_age_s`: what changes with time alone (a session cookie's
  expiry, the once-a-minute record of a token's use) is at most that late;
- the answer could be kept: status 200, one body of at most `max_body_bytes`, no `Set-Cookie`,
  and no commit while it was computed.

A request whose `If-None-Match` names the kept answer's `ETag` gets 304, as from the route.
A request that arrives while the same request is being answered waits for that answer and
takes it if it could be kept (then nothing was committed since the wait began) rather than
compute it again: when an answer expires or a commit empties the cache, 50 clients polling
one resource cost one computation, not 50 (which stalled every other request for ~200 ms).
`ReadCache` holds the answers (the least recently used dropped beyond `max_entries` answers or
`max_total_bytes` of bodies: 16 MB) and counts hits, misses and stores.
"""

from __future__ import annotations

import asyncio
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from pacinglab.api.etag import none_match

API_PATH_PREFIX = "/api/v1/"
KEY_HEADERS = (b"host", b"authorization", b"cookie")


@dataclass(frozen=True)
class CachedAnswer:
    """One kept answer: the database version it was read at, when, and what was sent."""

    version: int
    stored_at: float
    status: int
    headers: list[tuple[bytes, bytes]]
    body: bytes
    etag: str | None


class ReadCache:
    """Kept answers by request key, with their database version (module docstring)."""

    def __init__(
        self,
        *,
        max_entries: int = 1024,
        max_body_bytes: int = 256_000,
        max_total_bytes: int = 16_000_000,
        max_age_s: float = 5.0,
    ) -> None:
        self.max_entries = max_entries
        self.max_body_bytes = max_body_bytes
        self.max_total_bytes = max_total_bytes
        self.max_age_s = max_age_s
        self._answers: OrderedDict[tuple[Any, ...], CachedAnswer] = OrderedDict()
        self._bytes = 0
        self._version: int | None = None
        self.hits = self.misses = self.stores = 0

    @property
    def bytes(self) -> int:
        """The kept bodies' bytes."""
        return self._bytes

    def __len__(self) -> int:
        return len(self._answers)

    def lookup(self, key: tuple[Any, ...], version: int) -> CachedAnswer | None:
        """The kept answer for `key` at database `version`, if any (and count it)."""
        if version != self._version:
            self.clear()
            self._version = version
        answer = self._answers.get(key)
        if answer is not None and time.monotonic() - answer.stored_at > self.max_age_s:
            self._drop(key)
            answer = None
        if answer is None:
            self.misses += 1
            return None
        self._answers.move_to_end(key)
        self.hits += 1
        return answer

    def store(self, key: tuple[Any, ...], answer: CachedAnswer, version_after: int) -> None:
        """Keep `answer` unless the database changed while it was computed."""
        if answer.version != version_after or version_after != self._version:
            return
        if key in self._answers:
            self._drop(key)
        self._answers[key] = answer
        self._bytes += len(answer.body)
        while len(self._answers) > self.max_entries or self._bytes > self.max_total_bytes:
            self._drop(next(iter(self._answers)))
        self.stores += 1

    def clear(self) -> None:
        self._answers.clear()
        self._bytes = 0

    def _drop(self, key: tuple[Any, ...]) -> None:
        self._bytes -= len(self._answers.pop(key).body)


class ReadCacheMiddleware:
    """Serve kept GET answers from a `ReadCache` (module docstring)."""

    def __init__(self, app: ASGIApp, *, cache: ReadCache) -> None:
        self.app = app
        self.cache = cache
        self._computing: dict[tuple[Any, ...], asyncio.Future[None]] = {}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (
            scope["type"] != "http"
            or scope["method"] != "GET"
            or not scope["path"].startswith(API_PATH_PREFIX)
        ):
            await self.app(scope, receive, send)
            return
        runtime = getattr(scope["app"].state, "runtime", None)
        watch = None if runtime is None else runtime.change_watch
        if watch is None:
            await self.app(scope, receive, send)
            return
        key, if_none_match = _request_key(scope)
        answer = self.cache.lookup(key, watch.version())
        if answer is None and key in self._computing:
            # the same request is being answered: wait for it rather than compute it again
            await asyncio.shield(self._computing[key])
            answer = self.cache.lookup(key, watch.version())
        if answer is not None:
            await _send_answer(send, answer, if_none_match)
            return
        done = self._computing.setdefault(key, asyncio.get_running_loop().create_future())
        try:
            await self._compute(scope, receive, send, key, watch)
        finally:
            if self._computing.get(key) is done:
                del self._computing[key]
            if not done.done():
                done.set_result(None)

    async def _compute(
        self, scope: Scope, receive: Receive, send: Send, key: tuple[Any, ...], watch: Any
    ) -> None:
        """Answer through the app, and keep the answer if it can be kept."""
        version = watch.version()
        started = time.monotonic()
        head: Message | None = None
        chunks: list[bytes] = []
        size = 0
        keep = True

        async def recording_send(message: Message) -> None:
            nonlocal head, keep, size
            if message["type"] == "http.response.start":
                head = message
                keep = message["status"] == 200 and not any(
                    name == b"set-cookie" for name, _ in message.get("headers", ())
                )
            elif message["type"] == "http.response.body" and keep:
                chunks.append(message.get("body", b""))
                size += len(chunks[-1])
                if size > self.cache.max_body_bytes:
                    keep = False
                    chunks.clear()
            await send(message)

        await self.app(scope, receive, recording_send)
        if not keep or head is None:
            return
        headers = [(bytes(name), bytes(value)) for name, value in head.get("headers", ())]
        etag = next((value.decode("latin-1") for name, value in headers if name == b"etag"), None)
        answer = CachedAnswer(version, started, head["status"], headers, b"".join(chunks), etag)
        self.cache.store(key, answer, watch.version())


def _request_key(scope: Scope) -> tuple[tuple[Any, ...], str | None]:
    wanted: dict[bytes, bytes] = {}
    if_none_match = None
    for name, value in scope["headers"]:
        if name in KEY_HEADERS:
            wanted[name] = wanted.get(name, b"") + b"\x00" + value
        elif name == b"if-none-match":
            if_none_match = value.decode("latin-1")
    key = (
        scope["path"],
        scope.get("query_string", b""),
        *(wanted.get(name, b"") for name in KEY_HEADERS),
    )
    return key, if_none_match


async def _send_answer(send: Send, answer: CachedAnswer, if_none_match: str | None) -> None:
    if answer.etag is not None and none_match(if_none_match, answer.etag):
        headers = [(n, v) for n, v in answer.headers if n in (b"etag", b"cache-control")]
        await send({"type": "http.response.start", "status": 304, "headers": headers})
        await send({"type": "http.response.body", "body": b""})
        return
    await send({"type": "http.response.start", "status": answer.status, "headers": answer.headers})
    await send({"type": "http.response.body", "body": answer.body})
