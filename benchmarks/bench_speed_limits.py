"""What the corner speed limits cost a solve, in one process: the solve without them, the
solve with them as it was before (the limited problem and the unlimited one, two whole solves)
and as it is now (`SolveRequest.solve`: one solve where the plan without them keeps every cap,
else a second solve warm-started from it), with the ratios to the solve without them, on

(a) a generated 20 km course with positions and gentle bends (the caps never bind), and
(b) the Monaco–Nice time trial of ../shared/data (the caps bind; skipped when absent).

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_speed_limits.py
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from pacinglab.athlete_profile import parse_athlete
from pacinglab.io.courses import read_course
from pacinglab.physics.course import WGS84, Course, course_from_track
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.solve import solve_problem
from pacinglab.text import clock_text

from timing import best_of

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
MONACO_NICE = DATA / "courses" / "tdf2024_stage21_ITT_Monaco_Nice.geojson"
ATHLETE = {"cp_w": 242.0, "awc_j": 7841.0, "recovery_a": 0.0772, "recovery_b_w": 222.5,
           "alpha_per_s": 0.0441, "mass_kg": 62.0}  # fmt: skip
REPEATS = 2


def gentle_bends(length_m: float = 20000.0, radius_m: float = 60.0) -> Course:
    """`length_m` from 45° N 5° E: 200 m bends of `radius_m` either way every 400 m, over a
    rolling ±15 m profile (4 km long): caps of about 15.5 m/s above every speed ridden."""
    step_m = 5.0
    along = np.arange(0.0, length_m + step_m / 2, step_m)
    quarter = (along[:-1] // 200.0) % 4
    turn = np.where(quarter == 1, 1.0, np.where(quarter == 3, -1.0, 0.0)) / radius_m
    heading = 90.0 + np.degrees(np.cumsum(turn * step_m))
    latitude, longitude = [45.0], [5.0]
    for azimuth in heading:
        lon, lat, _ = WGS84.fwd(longitude[-1], latitude[-1], azimuth, step_m)
        latitude.append(lat)
        longitude.append(lon)
    elevation = 300.0 + 15.0 * np.cos(2.0 * np.pi * along / 4000.0)
    return course_from_track(elevation_m=elevation, latitude_deg=np.array(latitude),
                             longitude_deg=np.array(longitude), name="gentle bends")  # fmt: skip


def measure(label: str, course: Course) -> None:
    request = SolveRequest.from_options(course, parse_athlete(ATHLETE), {}).validate()
    settings = request.solve_settings()
    free = dataclasses.replace(request.problem, speed_limits=None)

    def without():
        return solve_problem(free, **settings)[0]

    def limited():
        return solve_problem(request.problem, **settings)[0]

    def before():  # the limited problem, then the same request without the limits
        return limited(), without()

    without_s = best_of(REPEATS, without)
    before_s = best_of(REPEATS, before)
    after_s = best_of(REPEATS, request.solve)
    solution = request.solve()
    record = solution.speed_limits
    corners_s = record["time_s"] - record["time_without_s"]
    print(f"{label}: finish {clock_text(record['time_s'])} with the corner limits, "
          f"{clock_text(record['time_without_s'])} without ({corners_s:+.1f} s; "
          f"{len(record['binding'])} stretches at a cap)")  # fmt: skip
    print(f"  without limits   {without_s:6.2f} s  1.00")
    print(f"  limits, before   {before_s:6.2f} s  {before_s / without_s:.2f}  (two whole solves)")
    print(f"  limits, now      {after_s:6.2f} s  {after_s / without_s:.2f}")


def main() -> None:
    SolveRequest.from_options(gentle_bends(2000.0), parse_athlete(ATHLETE), {}).solve()  # compile
    print(f"best of {REPEATS} in one process, default preset; ratio to the solve without limits")
    measure("(a) 20 km of gentle bends", gentle_bends())
    if MONACO_NICE.is_file():
        measure("(b) Monaco–Nice", read_course(MONACO_NICE))
    else:
        print(f"(b) Monaco–Nice skipped: {MONACO_NICE} is absent")


if __name__ == "__main__":
    main()
