"""Calibrate an athlete and compare pacing plans through the PacingLab API (httpx).

Creates an athlete, uploads a 3-minute all-out test and waits for its fit, applies the fit to
the athlete, uploads a course, solves two (athlete, course) pairs in one batch, and saves both
pacing plans as CSV.

    export BASE_URL=http://127.0.0.1:8000
    export TOKEN=$(.venv/bin/pacinglab tokens create --email coach@demo.pacinglab.org)
    .venv/bin/python docs/examples/batch_solve.py [3MT_FILE [COURSE_FILE]]

Without files it makes its own: a 3MT of an athlete with CP 260 W, AWC 9,000 J and
alpha 0.04 1/s following Eq. (5), and a rolling 12 km course. The plans are written to the
current folder as plan-<solve id>.csv.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import httpx

BASE_URL = os.environ.get("BASE_URL", "http://127.0.0.1:8000").rstrip("/")
POLL_S = 0.5
TIMEOUT_S = 600.0


def three_minute_test_csv(cp_w: float = 260.0, awc_j: float = 9000.0, alpha: float = 0.04) -> bytes:
    """A 1 Hz recording: 10 min warm-up at half CP, 180 s all-out at P = CP + alpha·w (Eq. 5,
    each second's exact mean as the tank w drains by dw/dt = -alpha·w), 5 min cool-down."""
    rows = ["time_s,power_w"]
    w_j = awc_j
    spent = -math.expm1(-alpha)  # fraction of w spent in one second
    for second in range(600 + 180 + 300):
        if second < 600:
            power_w = 0.5 * cp_w
        elif second < 780:
            power_w = cp_w + spent * w_j
            w_j *= 1.0 - spent
        else:
            power_w = 0.4 * cp_w
        rows.append(f"{second},{power_w:.1f}")
    return ("\n".join(rows) + "\n").encode("ascii")


def rolling_course_csv(length_m: float = 12_000.0, step_m: float = 25.0) -> bytes:
    """A course as distance_m,elevation_m: two sine hills of 30 m and 8 m."""
    rows = ["distance_m,elevation_m"]
    for index in range(int(length_m / step_m) + 1):
        distance_m = index * step_m
        elevation_m = 100.0 + 30.0 * math.sin(2 * math.pi * distance_m / 4000.0)
        elevation_m += 8.0 * math.sin(2 * math.pi * distance_m / 900.0)
        rows.append(f"{distance_m:.0f},{elevation_m:.2f}")
    return ("\n".join(rows) + "\n").encode("ascii")


def wait_until_done(client: httpx.Client, path: str) -> dict[str, Any]:
    """Poll a job resource (lab test or solve) until it is done; exit with its error if not."""
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        document = client.get(path).raise_for_status().json()
        if document["status"] == "done":
            return document
        if document["status"] == "failed":
            sys.exit(f"{path} failed: {document['error']}")
        time.sleep(POLL_S)
    sys.exit(f"{path} is still {document['status']} after {TIMEOUT_S:.0f} s")


def check(response: httpx.Response) -> dict[str, Any]:
    """The JSON of a successful answer; exit with the problem document's detail otherwise."""
    if response.is_error:
        problem = response.json() if response.content else {}
        sys.exit(f"{response.request.method} {response.request.url}: {response.status_code} "
                 f"{problem.get('detail', response.reason_phrase)}")  # fmt: skip
    return response.json()


def main(argv: list[str]) -> None:
    token = os.environ.get("TOKEN")
    if not token:
        sys.exit("set TOKEN to an API token: `pacinglab tokens create --email YOU`")
    test_file = Path(argv[0]) if argv else None
    course_file = Path(argv[1]) if len(argv) > 1 else None
    headers = {"Authorization": f"Bearer {token}"}
    with httpx.Client(base_url=f"{BASE_URL}/api/v1", headers=headers, timeout=60) as client:
        me = check(client.get("/users/me"))
        print(f"signed in as {me['email']} ({me['role']})")

        # An athlete starts from a guess of CP and AWC; the 3MT below replaces them.
        rider = {"name": "Example rider", "profile": {"cp_w": 250, "awc_j": 10000, "mass_kg": 68}}
        athlete = check(client.post("/athletes", json=rider))
        print(f"athlete {athlete['id']}: {athlete['name']}")

        upload = test_file.read_bytes() if test_file else three_minute_test_csv()
        test = check(
            client.post(
                f"/athletes/{athlete['id']}/tests",
                files={"file": (test_file.name if test_file else "3mt.csv", upload)},
                data={"kind": "3mt"},
            )
        )
        fit = wait_until_done(client, f"/tests/{test['id']}")["result"]["fit"]
        print(f"3MT {test['id']}: CP {fit['cp_w']:.1f} W, AWC {fit['awc_j']:.0f} J, "
              f"alpha {fit['alpha_per_s']:.4f} 1/s")  # fmt: skip
        calibrated = check(client.post(f"/tests/{test['id']}/apply"))
        print(
            f"applied: athlete {calibrated['id']} now has CP {calibrated['profile']['cp_w']:.1f} W"
        )

        # A second athlete with known values: the paper's Table II subject 14.
        sub_14 = {"cp_w": 242, "awc_j": 7841, "alpha_per_s": 0.0441,
                  "recovery_a": 0.0772, "recovery_b_w": 222.5}  # fmt: skip
        other = check(client.post("/athletes", json={"name": "Sub 14", "profile": sub_14}))

        course_bytes = course_file.read_bytes() if course_file else rolling_course_csv()
        course_name = course_file.name if course_file else "rolling-12km.csv"
        course = check(client.post("/courses", files={"file": (course_name, course_bytes)}))
        print(f"course {course['id']}: {course['name']}, {course['length_m'] / 1000:.1f} km, "
              f"{course['climbing_m']:.0f} m climbing")  # fmt: skip

        batch = check(
            client.post(
                "/solves/batch",
                json={
                    "pairs": [
                        {"athlete_id": athlete["id"], "course_id": course["id"]},
                        {"athlete_id": other["id"], "course_id": course["id"]},
                    ],
                    "options": {"preset": "default"},
                },
            )
        )
        print(f"batch {batch['batch_id']}: solves {[s['id'] for s in batch['solves']]}")
        for solve in batch["solves"]:
            result = wait_until_done(client, f"/solves/{solve['id']}")["result"]
            plan = client.get(f"/solves/{solve['id']}/plan", params={"format": "csv"})
            path = Path(f"plan-{solve['id']}.csv")
            path.write_bytes(plan.raise_for_status().content)
            print(f"solve {solve['id']} (athlete {solve['athlete_id']}): finish "
                  f"{result['total_time_s']:.1f} s, solved in {result['solve_time_s']:.2f} s; "
                  f"plan in {path}")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
