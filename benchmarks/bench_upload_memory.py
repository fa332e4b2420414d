"""Peak memory of the web service while it takes large CSV uploads, one and four at a time.

A real server (`pacinglab serve`, one uvicorn process with its thread job queue, as in
benchmarks/bench_api.py) runs on a fresh, seeded SQLite data folder for each scenario. A
ride CSV of about 19.5 MB (5 Hz for 18 h: time, power, heart rate, cadence, speed, distance,
position and altitude) is uploaded as a `ride` lab test of the demo athlete by 1 or 4 clients at
once; each upload's answer is noted, then every test is polled until its analysis is done or
failed. The server's resident memory is read from /proc: VmRSS when it is idle before the
uploads, VmHWM (the peak) at the end. Linux only.

Run: .venv/bin/python benchmarks/bench_upload_memory.py
"""

from __future__ import annotations

import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_api import seed, start_server, stop_server

TARGET_BYTES = 19_500_000
RATE_HZ = 5.0
BYTES_PER_ROW = 63.4  # of the rows below, on average
JOB_TIMEOUT_S = 600.0
REQUEST_TIMEOUT_S = 300.0


def ride_csv(target_bytes: int = TARGET_BYTES) -> bytes:
    """A ride of constant-ish power on a loop, as CSV of about `target_bytes`."""
    header = "time_s,power_w,heart_rate,cadence,speed_mps,distance_m,lat,lon,altitude_m\n"
    rows_wanted = int(target_bytes / BYTES_PER_ROW)
    time_s = np.arange(rows_wanted) / RATE_HZ
    rng = np.random.default_rng(7)
    power_w = 250.0 + 30.0 * rng.standard_normal(time_s.size)
    speed = 10.0 + np.sin(time_s / 300.0)
    distance_m = np.cumsum(speed) / RATE_HZ
    lat = 45.0 + 0.01 * np.sin(distance_m / 5000.0)
    lon = 5.0 + 0.01 * np.cos(distance_m / 5000.0)
    altitude = 200.0 + 50.0 * np.sin(distance_m / 5000.0)
    table = np.column_stack(
        (time_s, power_w, np.full(time_s.size, 145.0), np.full(time_s.size, 90.0),
         speed, distance_m, lat, lon, altitude)
    )  # fmt: skip
    lines = [header]
    fmt = "%.1f,%.1f,%.0f,%.0f,%.3f,%.1f,%.7f,%.7f,%.1f"
    lines.extend(fmt % tuple(row) + "\n" for row in table)
    return "".join(lines).encode("ascii")


def memory_kb(pid: int) -> dict[str, int]:
    """VmRSS and VmHWM of a process, kB."""
    found = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            found[key] = int(value.split()[0])
    return found


def scenario(clients: int, data: bytes) -> None:
    with tempfile.TemporaryDirectory() as folder:
        data_dir = Path(folder) / "data"
        token, athlete_id, _ = seed(data_dir)
        server, base_url = start_server(data_dir, Path(folder) / "server.log", access_log=False)
        try:
            headers = {"Authorization": f"Bearer {token}"}
            idle = memory_kb(server.pid)["VmRSS"]
            answers: list[tuple[int, str, float]] = []

            def upload(index: int) -> None:
                started = time.perf_counter()
                with httpx.Client(base_url=base_url, timeout=REQUEST_TIMEOUT_S) as client:
                    answer = client.post(
                        f"/api/v1/athletes/{athlete_id}/tests",
                        files={"file": (f"ride-{index}.csv", data, "text/csv")},
                        data={"kind": "ride"},
                        headers=headers,
                    )
                answers.append((answer.status_code, answer.text, time.perf_counter() - started))

            threads = [threading.Thread(target=upload, args=(i,)) for i in range(clients)]
            for thread in threads:
                thread.start()
            for thread in threads:
                thread.join()
            statuses = sorted(status for status, _, _ in answers)
            slowest = max(seconds for _, _, seconds in answers)
            jobs = []
            with httpx.Client(base_url=base_url, headers=headers, timeout=60) as client:
                for status, text, _ in answers:
                    if status != 202:
                        print(f"    refused upload {status}: {text[:200]}")
                        continue
                    path = f"/api/v1/tests/{httpx.Response(200, text=text).json()['id']}"
                    deadline = time.monotonic() + JOB_TIMEOUT_S
                    while True:
                        document = client.get(path).json()
                        if document["status"] in ("done", "failed") or time.monotonic() > deadline:
                            break
                        time.sleep(0.2)
                    jobs.append(document["status"])
                    if document["status"] == "failed":
                        print(f"    failed analysis: {document.get('error')}")
            peak = memory_kb(server.pid)["VmHWM"]
        finally:
            stop_server(server)
    print(
        f"{clients} concurrent upload(s) of {len(data) / 1e6:.1f} MB: answers {statuses} "
        f"(slowest {slowest:.1f} s), analyses {sorted(jobs)}; server RSS idle "
        f"{idle / 1024:.0f} MB, peak {peak / 1024:.0f} MB"
    )


def main() -> None:
    data = ride_csv()
    for clients in (1, 4):
        scenario(clients, data)


if __name__ == "__main__":
    main()
