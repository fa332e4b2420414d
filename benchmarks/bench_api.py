"""Web service overhead on the embedded SQLite database, measured from a client over loopback.

A real server (`pacinglab serve --port 0`, one uvicorn process with its thread job queue) runs
in a child process on a temporary, seeded data folder. Measured:

(a) a synthetic 3-minute all-out test (Table II Sub 14, Eq. 5) uploaded and analysed: POST
    /athletes/{id}/tests, then GET /tests/{id} until done (target: at most 1 s);
(b) a `default` solve of the demo 20 km course: POST /solves, then GET /solves/{id} until done;
    the service's overhead is the wall time minus the solver's own `solve_time_s` (target: at
    most 0.3 s);
(c) GET /athletes/{id} from 50 concurrent clients, p50 and p99 latency (target: p99 at most
    25 ms), beside GET /healthz (no database) as the baseline. Two loads: closed (each client
    sends its next request as soon as the last is answered: the server's saturation, where
    latency is clients / throughput) and paced (each client sends PACED_RATE_HZ requests a
    second, like a dashboard polling: the latency a user sees while the server has capacity
    to spare). Both with repeated answers kept (`pacinglab.api.read_cache`, the default) and
    on a second server with `PACINGLAB_READ_CACHE=false`, where every answer is computed: what
    a read costs right after a commit (while a solve writes its progress, say).

Polling runs every 5 ms, so (a) and (b) read up to 5 ms late. The load generator
(benchmarks/loadgen.py) runs in a process of its own: 50 keep-alive connections, about 0.2 ms
of client CPU per request (httpx spends five times that, and on 2 cores it took a core from
the server it measured). Failed requests (an error status, or no answer in 10 s) are counted
and left out of the percentiles; every phase has a time limit, so a server that stops
answering ends the run in minutes.

Run: .venv/bin/python benchmarks/bench_api.py
"""

from __future__ import annotations

import json
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np

BACKEND = Path(__file__).resolve().parents[1] / "backend"
sys.path.insert(0, str(BACKEND))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from pacinglab.blobs import BlobStore
from pacinglab.db import make_engine, make_session_factory, transaction, upgrade_database
from pacinglab.seed import SUBJECT_14_PROFILE, seed_demo
from pacinglab.settings import Settings
from pacinglab.users import service as users_service

from support.synthetic import ERGOMETER_NOISE_W, synthetic_three_minute_test

UPLOAD_TARGET_S = 1.0
SOLVE_OVERHEAD_TARGET_S = 0.3
P99_TARGET_MS = 25.0

UPLOADS = 5
SOLVES = 3
CLIENTS = 50
REQUESTS = 5_000
CLOSED_REPEATS = 3
WARMUP_REQUESTS = 500
POLL_S = 0.005
JOB_TIMEOUT_S = 120.0
REQUEST_TIMEOUT_S = 10.0
LOAD_TIMEOUT_S = 120.0
PACED_RATE_HZ = 4.0
PACED_SECONDS = 10.0
SERVER_START_TIMEOUT_S = 60.0
LOADGEN = Path(__file__).resolve().parent / "loadgen.py"


def seed(data_dir: Path) -> tuple[str, int, int]:
    """Migrate and seed the data folder; an API token of the demo coach, athlete and course."""
    settings = Settings(data_dir=data_dir, env="development")
    upgrade_database(settings)
    engine = make_engine(settings.url)
    try:
        with transaction(make_session_factory(engine)) as db_session:
            demo = seed_demo(
                db_session=db_session, blob_store=BlobStore(settings.blob_dir), echo=lambda _: None
            )
            coach = users_service.get(db_session=db_session, user_id=demo.coach_id)
            _, token = users_service.create_token(db_session=db_session, user=coach, name="bench")
    finally:
        engine.dispose()
    return token, demo.athlete_id, demo.course_id


def start_server(
    data_dir: Path, log: Path, *, read_cache: bool = True, access_log: bool = True
) -> tuple[subprocess.Popen[bytes], str]:
    """`pacinglab serve` of this tree on a free loopback port; the process and its base URL once
    it answers."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PACINGLAB_")}
    env["PYTHONPATH"] = os.pathsep.join([str(BACKEND), env.get("PYTHONPATH", "")]).rstrip(":")
    env["PACINGLAB_DATA_DIR"] = str(data_dir)
    env["PACINGLAB_READ_CACHE"] = "true" if read_cache else "false"
    command = [sys.executable, "-m", "pacinglab.cli", "serve", "--host", "127.0.0.1"]
    command += ["--port", "0", *([] if access_log else ["--no-access-log"])]
    with log.open("w") as stream:
        server = subprocess.Popen(
            command,
            stdout=stream,
            stderr=subprocess.STDOUT,
            env=env,
        )
    deadline = time.monotonic() + SERVER_START_TIMEOUT_S
    while time.monotonic() < deadline:
        if server.poll() is not None:
            raise SystemExit(f"the server stopped at start:\n{log.read_text()}")
        match = re.search(r"serving (http://\S+)", log.read_text())
        if match:
            try:
                if httpx.get(f"{match.group(1)}/healthz", timeout=5).status_code == 200:
                    return server, match.group(1)
            except httpx.TransportError:
                pass
        time.sleep(0.05)
    stop_server(server)
    raise SystemExit(f"the server did not answer in {SERVER_START_TIMEOUT_S:.0f} s")


def stop_server(server: subprocess.Popen[bytes]) -> None:
    """Ctrl-C, then a kill if it has not stopped within 30 s."""
    if server.poll() is None:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


def three_minute_test_csv(seed: int) -> bytes:
    """A 1 Hz 3MT recording of Sub 14 with ergometer noise, as time_s,power_w CSV."""
    profile = SUBJECT_14_PROFILE
    time_s, power_w = synthetic_three_minute_test(
        profile["cp_w"], profile["awc_j"], profile["alpha_per_s"], seed=seed,
        noise_w=ERGOMETER_NOISE_W,
    )  # fmt: skip
    rows = (f"{t:.0f},{p:.1f}" for t, p in zip(time_s, power_w, strict=True))
    return ("time_s,power_w\n" + "\n".join(rows) + "\n").encode("ascii")


def wait_done(client: httpx.Client, path: str) -> dict[str, Any]:
    """Poll a job's resource until it is done (or failed: then stop with its error)."""
    deadline = time.monotonic() + JOB_TIMEOUT_S
    while time.monotonic() < deadline:
        document = client.get(path).raise_for_status().json()
        if document["status"] == "done":
            return document
        if document["status"] == "failed":
            raise SystemExit(f"{path} failed: {document.get('error')}")
        time.sleep(POLL_S)
    raise SystemExit(f"{path} was not done in {JOB_TIMEOUT_S:.0f} s")


def bench_upload(client: httpx.Client) -> None:
    athlete = client.post(
        "/athletes", json={"name": "Bench 3MT", "profile": SUBJECT_14_PROFILE}
    ).raise_for_status()
    athlete_id = athlete.json()["id"]
    seconds, cp_w = [], []
    for seed in range(UPLOADS + 1):
        data = three_minute_test_csv(seed)
        started = time.perf_counter()
        created = client.post(
            f"/athletes/{athlete_id}/tests",
            files={"file": (f"3mt-{seed}.csv", data, "text/csv")},
            data={"kind": "3mt"},
        )
        assert created.status_code == 202, created.text
        done = wait_done(client, f"/tests/{created.json()['id']}")
        seconds.append(time.perf_counter() - started)
        cp_w.append(done["result"]["fit"]["cp_w"])
    first, warm = seconds[0], seconds[1:]
    print(f"(a) 3MT upload to a readable fit (CSV of {len(data) / 1000:.0f} kB, SQLite)")
    print(f"    first after start {first:.3f} s                  target <= {UPLOAD_TARGET_S} s")
    print(
        f"    next {len(warm)}: median {statistics.median(warm):.3f} s, max {max(warm):.3f} s"
        f"       target <= {UPLOAD_TARGET_S} s"
    )
    print(f"    fitted CP {min(cp_w):.1f}–{max(cp_w):.1f} W (truth {SUBJECT_14_PROFILE['cp_w']} W)")


def bench_solve(client: httpx.Client, athlete_id: int, course_id: int) -> None:
    request = {"athlete_id": athlete_id, "course_id": course_id, "options": {"preset": "default"}}
    rows = []
    for _ in range(SOLVES + 1):
        started = time.perf_counter()
        created = client.post("/solves", json=request)
        assert created.status_code == 202, created.text
        done = wait_done(client, f"/solves/{created.json()['id']}")
        wall_s = time.perf_counter() - started
        rows.append((wall_s, done["result"]["solve_time_s"], done["result"]["total_time_s"]))
    print("(b) solve request to result, demo 20 km course, `default` preset")
    for index, (wall_s, solve_s, finish_s) in enumerate(rows):
        label = "first after start" if index == 0 else f"solve {index}"
        print(
            f"    {label:<17} wall {wall_s:.3f} s, solver {solve_s:.3f} s, overhead "
            f"{wall_s - solve_s:.3f} s   target <= {SOLVE_OVERHEAD_TARGET_S} s  "
            f"(finish {finish_s:.1f} s)"
        )
    overheads = [wall_s - solve_s for wall_s, solve_s, _ in rows[1:]]
    print(
        f"    overhead median {statistics.median(overheads):.3f} s, max {max(overheads):.3f} s "
        f"over {len(overheads)} warm solves   target <= {SOLVE_OVERHEAD_TARGET_S} s"
    )


def run_load(base_url: str, token: str, path: str, *options: str) -> dict[str, Any]:
    """benchmarks/loadgen.py against `path` in a process of its own; its JSON answer."""
    command = [
        sys.executable, str(LOADGEN), f"{base_url}{path}", "--clients", str(CLIENTS),
        "--timeout-s", str(REQUEST_TIMEOUT_S), "--header", f"Authorization: Bearer {token}",
        *options,
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=LOAD_TIMEOUT_S)
    if done.returncode != 0:
        raise SystemExit(f"the load generator failed:\n{done.stderr}")
    return json.loads(done.stdout)


def _report(label: str, loads: list[dict[str, Any]], note: str) -> float:
    """Print the p50, p99 and rate of repeated loads (the median run by p99, and the range of
    p99 when repeated); that median p99 (NaN when nothing succeeded)."""
    runs = []
    for load in loads:
        if load["latencies_ms"]:
            p50, p99 = np.percentile(load["latencies_ms"], [50, 99])
            runs.append((p99, p50, len(load["latencies_ms"]) / load["seconds"]))
        for kind, count in sorted(load["failures"].items()):
            print(f"    {label:<46} failed: {count} {kind} (not in the percentiles)")
    if not runs:
        print(f"    {label:<46} no request succeeded   {note}")
        return float("nan")
    runs.sort()
    p99, p50, rate = runs[len(runs) // 2]
    spread = f" ({runs[0][0]:.1f}–{runs[-1][0]:.1f} in {len(runs)} runs)" if len(runs) > 1 else ""
    print(f"    {label:<46} p50 {p50:6.1f} ms  p99 {p99:6.1f} ms{spread}  ({rate:5.0f}/s)   {note}")
    return float(p99)


SERVERS = (
    ("default", {}, CLOSED_REPEATS),
    ("--no-access-log", {"access_log": False}, CLOSED_REPEATS),
    ("PACINGLAB_READ_CACHE=false", {"read_cache": False}, 1),
)


def bench_load(
    base_url: str, token: str, athlete_id: int, server: str, repeats: int
) -> dict[str, float]:
    """Closed (`repeats` runs) and paced loads of GET /athletes/{id}, and of /healthz on the
    default server; their p99 by label."""
    target = f"target p99 <= {P99_TARGET_MS:.0f} ms"
    routes = [(f"/athletes/{{id}}, {server}", f"/api/v1/athletes/{athlete_id}", target)]
    if server == "default":
        routes.insert(0, ("/healthz (baseline, no database)", "/healthz", ""))
    p99: dict[str, float] = {}
    for label, path, note in routes:
        run_load(base_url, token, path, "--requests", str(WARMUP_REQUESTS))
        closed = [run_load(base_url, token, path, "--requests", str(REQUESTS)) for _ in range(repeats)]  # fmt: skip # noqa: E501
        p99[f"closed {label}"] = _report(f"closed {label}", closed, note)
        paced = run_load(
            base_url, token, path, "--rate-hz", str(PACED_RATE_HZ), "--seconds", str(PACED_SECONDS)
        )
        p99[f"paced {label}"] = _report(f"paced {label}", [paced], note)
    return p99


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="pacinglab-bench-") as folder:
        data_dir = Path(folder) / "data"
        log = Path(folder) / "server.log"
        token, athlete_id, course_id = seed(data_dir)
        server, base_url = start_server(data_dir, log)
        try:
            print(f"server {base_url} (one uvicorn process), SQLite in a temporary folder")
            with httpx.Client(
                base_url=f"{base_url}/api/v1",
                headers={"Authorization": f"Bearer {token}"},
                timeout=60,
            ) as client:
                bench_upload(client)
                bench_solve(client, athlete_id, course_id)
        finally:
            stop_server(server)
        print(
            f"(c) GET latency, {CLIENTS} concurrent clients: closed {REQUESTS} requests "
            f"(median of {CLOSED_REPEATS} runs); paced {PACED_RATE_HZ:g}/s each for "
            f"{PACED_SECONDS:g} s ({CLIENTS * PACED_RATE_HZ:.0f}/s offered)"
        )
        p99: dict[str, float] = {}
        for name, options, repeats in SERVERS:
            server, base_url = start_server(data_dir, log, **options)
            try:
                p99 |= bench_load(base_url, token, athlete_id, name, repeats)
            finally:
                stop_server(server)
    for load in ("closed", "paced"):
        kept = p99[f"{load} /athletes/{{id}}, default"]
        off = p99[f"{load} /athletes/{{id}}, PACINGLAB_READ_CACHE=false"]
        print(f"    {load}: p99 with the read cache off / default: {off / kept:.1f}x")


if __name__ == "__main__":
    main()
