"""A small HTTP/1.1 load generator: many keep-alive connections sending GETs, cheap per request.

httpx spends about a millisecond of client CPU per request, which on a 2-core machine takes
a core from the server it measures; this client writes one prepared request and reads the
answer's head and `Content-Length` body straight off an asyncio stream (tens of
microseconds), so the latencies it records are the server's. It speaks only what the
PacingLab server answers with: `Content-Length` bodies on a kept-alive connection.

Run it in its own process (`python benchmarks/loadgen.py URL --clients 50 --requests 5000
--header 'Authorization: Bearer …'`), so it has a core of its own; it prints one JSON line:
latencies in ms of the 200 answers, failures by kind, the seconds the run took.

Two loads: closed (the default: each client sends its next request as soon as the last is
answered, the server's saturation) and paced (`--rate-hz R --seconds S`: each client sends R
requests a second on a fixed schedule, open loop: a slow answer does not delay the next
request's start, and the latency counts from the scheduled start).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
import time
from collections import Counter
from collections.abc import Callable, Coroutine
from typing import Any
from urllib.parse import urlsplit


class Connection:
    """One kept-alive connection that sends a fixed GET and reads its answer."""

    def __init__(self, host: str, port: int, request: bytes) -> None:
        self.host, self.port, self.request = host, port, request
        self.reader: asyncio.StreamReader | None = None
        self.writer: asyncio.StreamWriter | None = None

    async def get(self) -> int:
        """Send the request, read the whole answer; its status code."""
        if self.writer is None:
            self.reader, self.writer = await asyncio.open_connection(self.host, self.port)
        assert self.reader is not None
        self.writer.write(self.request)
        head = (await self.reader.readuntil(b"\r\n\r\n")).lower()
        status = int(head[9:12])
        at = head.find(b"\r\ncontent-length:")
        length = 0 if at < 0 else int(head[at + 17 : head.index(b"\r\n", at + 2)])
        keep_alive = b"\r\nconnection: close\r\n" not in head
        if length:
            await self.reader.readexactly(length)
        if not keep_alive:
            self.close()
        return status

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
        self.reader = self.writer = None


def _request(url: str, headers: list[str]) -> tuple[str, int, bytes]:
    parts = urlsplit(url)
    path = parts.path or "/"
    if parts.query:
        path += f"?{parts.query}"
    lines = [f"GET {path} HTTP/1.1", f"Host: {parts.netloc}", *headers, "", ""]
    return parts.hostname or "127.0.0.1", parts.port or 80, "\r\n".join(lines).encode("latin-1")


async def run(
    url: str,
    headers: list[str],
    *,
    clients: int,
    requests: int,
    rate_hz: float | None,
    seconds: float,
    timeout_s: float,
) -> dict[str, object]:
    """The load (module docstring); latencies, failures and the run's seconds."""
    host, port, request = _request(url, headers)
    latencies_ms: list[float] = []
    failures: Counter[str] = Counter()
    remaining = requests

    async def one(connection: Connection, started: float) -> None:
        try:
            async with asyncio.timeout(timeout_s):  # no task of its own, unlike wait_for
                status = await connection.get()
        except (OSError, asyncio.IncompleteReadError, TimeoutError) as error:
            failures[type(error).__name__] += 1
            connection.close()
            return
        if status == 200:
            latencies_ms.append(1000.0 * (time.perf_counter() - started))
        else:
            failures[f"HTTP {status}"] += 1

    async def closed_client() -> None:
        nonlocal remaining
        connection = Connection(host, port, request)
        while remaining > 0:
            remaining -= 1
            await one(connection, time.perf_counter())
        connection.close()

    async def paced_client(offset_s: float, start: float) -> None:
        assert rate_hz is not None
        connection = Connection(host, port, request)
        period_s = 1.0 / rate_hz
        for k in range(int(seconds * rate_hz)):
            scheduled = start + offset_s + k * period_s
            delay = scheduled - time.perf_counter()
            if delay > 0:
                await asyncio.sleep(delay)
            await one(connection, scheduled)
        connection.close()

    started = time.perf_counter()
    if rate_hz is None:
        await asyncio.gather(*(closed_client() for _ in range(clients)))
    else:
        offsets = [i / (rate_hz * clients) for i in range(clients)]
        await asyncio.gather(*(paced_client(o, started) for o in offsets))
    return {
        "latencies_ms": latencies_ms,
        "failures": dict(failures),
        "seconds": time.perf_counter() - started,
    }


def _event_loop_runner() -> Callable[[Coroutine[Any, Any, dict[str, object]]], dict[str, object]]:
    """uvloop's `run` where it is installed (it is with the server: less client CPU per
    request), asyncio's otherwise."""
    try:
        import uvloop
    except ImportError:
        return asyncio.run
    return uvloop.run


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("url")
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--requests", type=int, default=2000, help="closed load: in all")
    parser.add_argument("--rate-hz", type=float, help="paced load: requests a second per client")
    parser.add_argument("--seconds", type=float, default=10.0, help="paced load: how long")
    parser.add_argument("--timeout-s", type=float, default=10.0, help="per request")
    parser.add_argument("--header", action="append", default=[], help="'Name: value'")
    args = parser.parse_args(argv)
    result = _event_loop_runner()(
        run(
            args.url,
            args.header,
            clients=args.clients,
            requests=args.requests,
            rate_hz=args.rate_hz,
            seconds=args.seconds,
            timeout_s=args.timeout_s,
        )
    )
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
