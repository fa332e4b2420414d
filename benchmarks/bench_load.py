"""Load on a real deployment: `pacinglab serve` on PostgreSQL, its jobs on Redis, `pacinglab
worker` processes (loopback only; a PostgreSQL schema and a Redis queue of the run's own,
dropped at the end).

(a) mixed load: 50 and then 200 concurrent clients (asyncio + httpx, one coach's API token),
    each sending its next request as soon as the last is answered for `--seconds`: reads
    (GET /athletes/{id}, /courses/{id}, /solves?…), uploads (a small course CSV of its own
    bytes) and batch solves (a 2 km course, `default` preset with 200 m steps). Printed:
    requests/s, p50/p99 latency and errors, per kind; two workers of one Numba thread run the
    solves meanwhile.
(b) solve throughput: 12 solves of the same size (a 20 km course, `default` preset) but each
    of its own athlete (CP 242 W + 0.5 W × i, so no request is answered by reusing an
    identical one), from the rows' creation to the last one stored (the server's timestamps;
    the client asks once a second, so as not to take CPU from the workers), with one worker of
    one Numba thread, two workers of one thread each (`NUMBA_NUM_THREADS=1`; target ≥ 1.7× the
    one worker on 2 cores) and one worker of two threads.

    PYTHONPATH=backend python benchmarks/bench_load.py [--seconds 20] [--clients 50 200]

Needs PostgreSQL (`PACINGLAB_TEST_POSTGRES_URL`, default
postgresql+psycopg://postgres@127.0.0.1:5432/test) and Redis (`PACINGLAB_TEST_REDIS_URL`,
default redis://127.0.0.1:6379/15, whose database the run flushes at its end). The client
shares the machine with the server and workers: on 2 cores the figures are those of the whole
deployment on one box, not of the server alone.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from collections import defaultdict
from datetime import datetime
from pathlib import Path

import httpx
import numpy as np
from sqlalchemy import create_engine, text
from sqlalchemy.orm import Session

from pacinglab.db.engine import make_engine
from pacinglab.db.revision import upgrade_to_head
from pacinglab.settings import Settings
from pacinglab.users import service as users_service

POSTGRES_URL = os.environ.get(
    "PACINGLAB_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test"
)
REDIS_URL = os.environ.get("PACINGLAB_TEST_REDIS_URL", "redis://127.0.0.1:6379/15")
BACKEND = Path(__file__).resolve().parents[1] / "backend"
SUB_14 = {"cp_w": 242.0, "awc_j": 7841.0, "recovery_a": 0.0772, "recovery_b_w": 222.5}
THROUGHPUT_SOLVES = 12
POLL_S = 1.0
"""How often the throughput phase asks whether its batch is done: seldom, so that the client
takes no CPU from the workers it measures (the time comes from the rows' own timestamps)."""
THROUGHPUT_COURSE_M = 20_000.0
SPEED_UP_TARGET = 1.7
LOAD_OPTIONS = {"preset": "default", "step_m": 200.0}
THROUGHPUT_OPTIONS = {"preset": "default"}
START_TIMEOUT_S = 60.0
DRAIN_TIMEOUT_S = 180.0
REQUEST_TIMEOUT_S = 30.0


def course_csv(length_m: float, wobble_m: float = 0.0) -> bytes:
    """Rolling hills of 15 m every 2 km, 50 m steps; `wobble_m` makes the bytes differ."""
    distance_m = np.arange(0.0, length_m + 1.0, 50.0)
    elevation_m = 100.0 + 15.0 * np.sin(2.0 * np.pi * distance_m / 2_000.0) + wobble_m
    rows = [f"{d:.1f},{e:.3f}" for d, e in zip(distance_m, elevation_m, strict=True)]
    return ("distance_m,elevation_m\n" + "\n".join(rows) + "\n").encode()


class Deployment:
    """The server and the workers of the run, on their own schema and queue."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.schema = f"bench_{uuid.uuid4().hex[:12]}"
        separator = "&" if "?" in POSTGRES_URL else "?"
        self.url = f"{POSTGRES_URL}{separator}options=-csearch_path%3D{self.schema}"
        self.environment = {k: v for k, v in os.environ.items() if not k.startswith("PACINGLAB_")}
        self.environment |= {
            "PYTHONPATH": str(BACKEND),
            "PACINGLAB_DATABASE_URL": self.url,
            "PACINGLAB_DATA_DIR": str(folder / "data"),
            "PACINGLAB_BROKER_URL": REDIS_URL,
            "PACINGLAB_JOB_QUEUE": f"pacinglab-{self.schema}",
            "PACINGLAB_MAX_QUEUED_PER_COACH": "100000",
        }
        self.server: subprocess.Popen[bytes] | None = None
        self.workers: list[subprocess.Popen[bytes]] = []
        self.logs = 0

    def create(self) -> None:
        admin = create_engine(POSTGRES_URL)
        with admin.begin() as connection:
            connection.execute(text(f'CREATE SCHEMA "{self.schema}"'))
        admin.dispose()
        upgrade_to_head(Settings(database_url=self.url, data_dir=self.folder / "data"))

    def token(self) -> str:
        engine = make_engine(self.url)
        with Session(engine) as db_session:
            coach = users_service.create(
                db_session=db_session,
                email="bench@x.org",
                password="correct horse battery staple",
                role="coach",
            )
            _, token = users_service.create_token(db_session=db_session, user=coach, name="b")
            db_session.commit()
        engine.dispose()
        return token

    def _start(self, command: list[str], extra: dict[str, str]) -> tuple[subprocess.Popen, Path]:
        log = self.folder / f"process-{self.logs}.log"
        self.logs += 1
        with log.open("wb") as stream:
            process = subprocess.Popen(
                [sys.executable, "-m", "pacinglab.cli", *command],
                env=self.environment | extra,
                stdout=stream,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        return process, log

    def start_server(self) -> str:
        command = ["serve", "--host", "127.0.0.1", "--port", "0", "--no-access-log"]
        self.server, log = self._start(command, {})
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.server.poll() is not None:
                raise SystemExit(f"the server stopped at start:\n{log.read_text()}")
            match = re.search(r"serving (http://\S+)", log.read_text(errors="replace"))
            if match:
                try:
                    if httpx.get(f"{match.group(1)}/healthz", timeout=5).status_code == 200:
                        return f"{match.group(1)}/api/v1"
                except httpx.TransportError:
                    pass
            time.sleep(0.1)
        raise SystemExit(f"the server did not answer in {START_TIMEOUT_S:.0f} s")

    def start_workers(self, count: int, numba_threads: int) -> None:
        for _ in range(count):
            process, _ = self._start(
                ["worker", "--concurrency", "1"], {"NUMBA_NUM_THREADS": str(numba_threads)}
            )
            self.workers.append(process)

    def stop_workers(self) -> None:
        for process in self.workers:
            if process.poll() is None:
                process.terminate()
        for process in self.workers:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
        self.workers = []

    def close(self) -> None:
        self.stop_workers()
        if self.server is not None and self.server.poll() is None:
            self.server.send_signal(signal.SIGINT)
            try:
                self.server.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(self.server.pid, signal.SIGKILL)
                self.server.wait()
        import redis

        redis.Redis.from_url(REDIS_URL).flushdb()
        admin = create_engine(POSTGRES_URL)
        with admin.begin() as connection:
            connection.execute(text(f'DROP SCHEMA IF EXISTS "{self.schema}" CASCADE'))
        admin.dispose()


def wait_all_done(client: httpx.Client, solve_ids: list[int], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    pending = set(solve_ids)
    while pending:
        if time.monotonic() > deadline:
            raise SystemExit(f"{len(pending)} solves not done in {timeout_s:.0f} s")
        for solve_id in sorted(pending):
            status = client.get(f"/solves/{solve_id}").raise_for_status().json()["status"]
            if status == "failed":
                raise SystemExit(f"solve {solve_id} failed")
            if status == "done":
                pending.discard(solve_id)
        time.sleep(0.1)


def queued_or_running(client: httpx.Client) -> int:
    total = 0
    for status in ("queued", "running"):
        answer = client.get("/solves", params={"status": status, "limit": 1})
        total += answer.raise_for_status().json()["total"]
    return total


async def mixed_load(
    base_url: str, token: str, clients: int, seconds: float, ids: dict[str, list[int]]
) -> dict[str, dict[str, list]]:
    """Each client sends reads (80 %), uploads (15 %) and batch solves (5 %) back to back."""
    results: dict[str, dict[str, list]] = defaultdict(lambda: {"ms": [], "errors": []})
    deadline = time.monotonic() + seconds
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    headers = {"Authorization": f"Bearer {token}"}
    async with httpx.AsyncClient(
        base_url=base_url, headers=headers, limits=limits, timeout=REQUEST_TIMEOUT_S
    ) as client:

        async def one_client(number: int) -> None:
            rng = random.Random(number)
            sent = 0
            while time.monotonic() < deadline:
                draw = rng.random()
                sent += 1
                if draw < 0.80:
                    kind = "read"
                    path = rng.choice(
                        [
                            f"/athletes/{rng.choice(ids['athletes'])}",
                            f"/courses/{rng.choice(ids['courses'])}",
                            "/solves?limit=20",
                        ]
                    )
                    request = client.get(path)
                elif draw < 0.95:
                    kind = "upload"
                    data = course_csv(2_000.0, wobble_m=number + sent / 1000.0)
                    request = client.post(
                        "/courses", files={"file": (f"c{number}-{sent}.csv", data, "text/csv")}
                    )
                else:
                    kind = "batch solve"
                    pairs = [{"athlete_id": a, "course_id": ids["small"][0]} for a in ids["athletes"][:2]]  # fmt: skip # noqa: E501
                    request = client.post(
                        "/solves/batch", json={"pairs": pairs, "options": LOAD_OPTIONS}
                    )
                started = time.perf_counter()
                try:
                    answer = await request
                    if answer.status_code >= 400:
                        results[kind]["errors"].append(str(answer.status_code))
                    else:
                        results[kind]["ms"].append(1000.0 * (time.perf_counter() - started))
                except httpx.HTTPError as error:
                    results[kind]["errors"].append(type(error).__name__)

        await asyncio.gather(*(one_client(n) for n in range(clients)))
    return results


def report_load(clients: int, seconds: float, results: dict[str, dict[str, list]]) -> None:
    print(f"(a) {clients} clients for {seconds:.0f} s")
    print("    kind          requests/s   p50 ms   p99 ms   errors")
    for kind in ("read", "upload", "batch solve"):
        ms, errors = results[kind]["ms"], results[kind]["errors"]
        if not ms:
            print(f"    {kind:<13} {0:>10.1f}        -        -   {len(errors)}")
            continue
        p50 = statistics.median(ms)
        p99 = float(np.percentile(ms, 99))
        counted = ", ".join(f"{e}×{errors.count(e)}" for e in sorted(set(errors))) or "0"
        print(f"    {kind:<13} {len(ms) / seconds:>10.1f} {p50:>8.0f} {p99:>8.0f}   {counted}")
    total = sum(len(r["ms"]) for r in results.values())
    print(f"    all           {total / seconds:>10.1f}")


def solve_throughput(
    deployment: Deployment, client: httpx.Client, course_id: int, workers: int, threads: int
) -> float:
    """Solves per second of THROUGHPUT_SOLVES distinct solves on `workers` workers."""
    deployment.start_workers(workers, threads)
    try:
        warmup = []  # each worker loads its kernels (Numba's cache) before the clock starts
        for index in range(workers):
            athlete = client.post(
                "/athletes",
                json={"name": "warm", "profile": SUB_14 | {"cp_w": 260.0 + index + 0.1 * threads}},
            ).raise_for_status()
            solve = client.post(
                "/solves",
                json={
                    "athlete_id": athlete.json()["id"],
                    "course_id": course_id,
                    "options": THROUGHPUT_OPTIONS,
                },
            ).raise_for_status()
            warmup.append(solve.json()["id"])
        wait_all_done(client, warmup, DRAIN_TIMEOUT_S)
        athlete_ids = []
        for index in range(THROUGHPUT_SOLVES):
            cp_w = SUB_14["cp_w"] + 0.5 * index + 0.01 * (10 * workers + threads)
            athlete = client.post(
                "/athletes", json={"name": f"t{index}", "profile": SUB_14 | {"cp_w": cp_w}}
            ).raise_for_status()
            athlete_ids.append(athlete.json()["id"])
        batch = client.post(
            "/solves/batch",
            json={
                "pairs": [{"athlete_id": a, "course_id": course_id} for a in athlete_ids],
                "options": THROUGHPUT_OPTIONS,
            },
        ).raise_for_status()
        batch_id = batch.json()["batch_id"]
        deadline = time.monotonic() + DRAIN_TIMEOUT_S
        while time.monotonic() < deadline:  # one request a poll, not one per solve
            time.sleep(POLL_S)
            answer = client.get("/solves", params={"batch_id": batch_id, "limit": 100})
            items = answer.raise_for_status().json()["items"]
            states = [solve["status"] for solve in items]
            if "failed" in states:
                raise SystemExit(f"a solve of batch {batch_id} failed")
            if states.count("done") == THROUGHPUT_SOLVES:
                break
        else:
            raise SystemExit(f"batch {batch_id} not done in {DRAIN_TIMEOUT_S:.0f} s")
        # the server's own clock: from the batch's rows written to its last solve stored
        created = min(datetime.fromisoformat(solve["created_at"]) for solve in items)
        finished = max(datetime.fromisoformat(solve["finished_at"]) for solve in items)
        return THROUGHPUT_SOLVES / (finished - created).total_seconds()
    finally:
        deployment.stop_workers()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="each load phase")
    parser.add_argument("--clients", type=int, nargs="+", default=[50, 200])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        deployment = Deployment(Path(folder))
        deployment.create()
        try:
            token = deployment.token()
            base_url = deployment.start_server()
            print(f"server {base_url}: PostgreSQL schema {deployment.schema}, Redis {REDIS_URL}")
            headers = {"Authorization": f"Bearer {token}"}
            with httpx.Client(base_url=base_url, headers=headers, timeout=60) as client:
                ids: dict[str, list[int]] = {"athletes": [], "courses": []}
                for index in range(5):
                    profile = SUB_14 | {"cp_w": 230.0 + 5 * index}
                    athlete = client.post(
                        "/athletes", json={"name": f"a{index}", "profile": profile}
                    )
                    ids["athletes"].append(athlete.raise_for_status().json()["id"])
                for length_m, key in ((2_000.0, "small"), (THROUGHPUT_COURSE_M, "throughput")):
                    course = client.post(
                        "/courses",
                        files={"file": (f"{key}.csv", course_csv(length_m), "text/csv")},
                    ).raise_for_status()
                    ids[key] = [course.json()["id"]]
                    ids["courses"].append(course.json()["id"])
                deployment.start_workers(2, 1)
                for clients in args.clients:
                    results = asyncio.run(mixed_load(base_url, token, clients, args.seconds, ids))
                    report_load(clients, args.seconds, results)
                    deadline = time.monotonic() + DRAIN_TIMEOUT_S
                    while queued_or_running(client) and time.monotonic() < deadline:
                        time.sleep(1.0)
                deployment.stop_workers()
                print(f"(b) {THROUGHPUT_SOLVES} distinct solves, 20 km course, default preset")
                rates = {}
                for workers, threads in ((1, 1), (2, 1), (1, 2)):
                    rate = solve_throughput(
                        deployment, client, ids["throughput"][0], workers, threads
                    )
                    rates[workers, threads] = rate
                    print(
                        f"    {workers} worker(s) × NUMBA_NUM_THREADS={threads}: "
                        f"{rate:.2f} solves/s"
                    )
                speed_up = rates[2, 1] / rates[1, 1]
                print(
                    f"    2 workers / 1 worker (1 thread each): {speed_up:.2f}×   "
                    f"target >= {SPEED_UP_TARGET}× on 2 cores"
                )
                print(f"    2 workers / 1 worker of 2 threads: {rates[2, 1] / rates[1, 2]:.2f}×")
        finally:
            deployment.close()


if __name__ == "__main__":
    main()
