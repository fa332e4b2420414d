"""Does a burst of wrong sign-ins hold up everyone else? A GET /users/me latency beside 40
concurrent wrong sign-ins, measured from clients over loopback.

A real server (`pacinglab serve --port 0 --no-access-log`) runs in a child process on a
temporary data folder with 41 accounts. A prober signs in as one of them with an API token and
sends GET /users/me every PROBE_INTERVAL_S, one request at a time; its latency is measured
idle, then during bursts of BURST concurrent wrong sign-ins (all started at once by a
barrier), each burst:

- "40 accounts, 40 addresses": each sign-in names another account and comes from its own
  loopback address (127.0.0.2 to 127.0.0.41; all of 127/8 reaches the server), so no
  throttle holds any of them back and every one costs an argon2id check: the load of the
  hashing itself; repeated BURST_REPEATS times;
- "1 account, 1 address": the same account forty times from 127.0.0.1, as a password guesser
  would; the sign-in throttle (`pacinglab.api.throttle`) answers most of them 429 at once.

Printed: the prober's p50, p95 and largest latency in each phase, the statuses the sign-ins
got and how long the burst took. The script runs the server from the tree it lies in (its
`backend/` first on PYTHONPATH), so a copy placed in an older tree measures that tree.

Run: .venv/bin/python benchmarks/bench_login.py
"""

from __future__ import annotations

import os
import secrets
import statistics
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

import httpx

BACKEND = Path(__file__).resolve().parents[1] / "backend"
sys.path.insert(0, str(BACKEND))

from pacinglab.db import make_engine, make_session_factory, transaction, upgrade_database
from pacinglab.settings import Settings
from pacinglab.users import service as users_service

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_api import start_server, stop_server

BURST = 40
BURST_REPEATS = 3
IDLE_PROBES = 100
PROBE_INTERVAL_S = 0.01
AFTER_BURST_S = 0.2
REQUEST_TIMEOUT_S = 60.0
SERVER_START_TIMEOUT_S = 60.0


def seed(data_dir: Path) -> tuple[list[str], str]:
    """BURST accounts to sign in to wrongly, and an API token of one more (the prober's)."""
    settings = Settings(data_dir=data_dir, env="development")
    upgrade_database(settings)
    engine = make_engine(settings.url)
    emails = [f"coach{n}@bench.pacinglab.org" for n in range(BURST)]
    try:
        with transaction(make_session_factory(engine)) as db_session:
            for email in emails:
                users_service.create(
                    db_session=db_session, email=email, password=secrets.token_urlsafe(16)
                )
            prober = users_service.create(
                db_session=db_session,
                email="prober@bench.pacinglab.org",
                password=secrets.token_urlsafe(16),
            )
            _, token = users_service.create_token(db_session=db_session, user=prober, name="bench")
    finally:
        engine.dispose()
    return emails, token


def probe_once(client: httpx.Client, url: str, token: str) -> float:
    """One GET /users/me; its latency in ms (it must answer 200)."""
    started = time.perf_counter()
    answer = client.get(f"{url}/api/v1/users/me", headers={"Authorization": f"Bearer {token}"})
    elapsed_ms = (time.perf_counter() - started) * 1000.0
    assert answer.status_code == 200, answer.text
    return elapsed_ms


def burst(url: str, token: str, emails: list[str], addresses: list[str]) -> dict[str, object]:
    """BURST wrong sign-ins at once (email and source address of each), with the prober
    running from before the first to AFTER_BURST_S after the last."""
    barrier = threading.Barrier(len(emails) + 1)
    statuses: list[int] = []
    lock = threading.Lock()

    def sign_in(email: str, address: str) -> None:
        transport = httpx.HTTPTransport(local_address=address)
        with httpx.Client(transport=transport, timeout=REQUEST_TIMEOUT_S) as client:
            client.get(f"{url}/healthz")  # connected before the start
            barrier.wait()
            answer = client.post(
                f"{url}/api/v1/auth/login", json={"email": email, "password": "wrong password"}
            )
        with lock:
            statuses.append(answer.status_code)

    threads = [
        threading.Thread(target=sign_in, args=pair) for pair in zip(emails, addresses, strict=True)
    ]
    for thread in threads:
        thread.start()
    latencies: list[float] = []
    with httpx.Client(timeout=REQUEST_TIMEOUT_S) as prober:
        probe_once(prober, url, token)
        barrier.wait()
        started = time.perf_counter()
        while any(thread.is_alive() for thread in threads):
            latencies.append(probe_once(prober, url, token))
            time.sleep(PROBE_INTERVAL_S)
        burst_s = time.perf_counter() - started
        until = time.perf_counter() + AFTER_BURST_S
        while time.perf_counter() < until:
            latencies.append(probe_once(prober, url, token))
            time.sleep(PROBE_INTERVAL_S)
    for thread in threads:
        thread.join()
    return {"latencies": latencies, "statuses": Counter(statuses), "burst_s": burst_s}


def summary(latencies: list[float]) -> str:
    ordered = sorted(latencies)
    p95 = ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]
    return (
        f"p50 {statistics.median(ordered):7.1f} ms  p95 {p95:7.1f} ms  "
        f"max {ordered[-1]:7.1f} ms  ({len(ordered)} probes)"
    )


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="pacinglab-bench-login-") as folder:
        data_dir = Path(folder) / "data"
        emails, token = seed(data_dir)
        server, url = start_server(data_dir, Path(folder) / "server.log", access_log=False)
        try:
            with httpx.Client(timeout=REQUEST_TIMEOUT_S) as prober:
                for _ in range(10):
                    probe_once(prober, url, token)
                idle = []
                for _ in range(IDLE_PROBES):
                    idle.append(probe_once(prober, url, token))
                    time.sleep(PROBE_INTERVAL_S)
            print(f"tree {BACKEND.parent}, {os.cpu_count()} cores")
            print(f"GET /users/me idle:                          {summary(idle)}")
            spread = [f"127.0.0.{n + 2}" for n in range(BURST)]
            for repeat in range(BURST_REPEATS):
                result = burst(url, token, emails, spread)
                statuses = dict(sorted(result["statuses"].items()))
                print(
                    f"during {BURST} wrong sign-ins, 40 accounts/addresses #{repeat + 1}: "
                    f"{summary(result['latencies'])}; statuses {statuses}, "
                    f"burst {result['burst_s']:.2f} s"
                )
                time.sleep(0.5)
            result = burst(url, token, [emails[0]] * BURST, ["127.0.0.1"] * BURST)
            statuses = dict(sorted(result["statuses"].items()))
            print(
                f"during {BURST} wrong sign-ins, 1 account/address:        "
                f"{summary(result['latencies'])}; statuses {statuses}, "
                f"burst {result['burst_s']:.2f} s"
            )
        finally:
            stop_server(server)


if __name__ == "__main__":
    main()
