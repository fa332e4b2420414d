"""The speed limits on descents against real rides and the Monaco–Nice time trial.

    PYTHONPATH=backend python benchmarks/check_descents.py [--rides-only]

Prints, for each outdoor ride of ../shared/data/rides with positions, its ten sharpest corners
(`pacinglab.analysis.corners`): the turn radius from its own GPS track, the speed the rider took
each at and the limit sqrt(a·R) at the default grip; then the replays of the Ardennes ride with
and without the limits against its moving time; then the Monaco–Nice plan (Table II subject 14
at 62 kg) with and without them. The tables of docs/validation.md are its output.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from pacinglab.analysis.corners import sharpest_corners
from pacinglab.analysis.replay import replay_ride
from pacinglab.athlete_profile import parse_athlete, physiology_of, rider_of
from pacinglab.io import read_activity
from pacinglab.io.courses import read_course
from pacinglab.physics.descents import DEFAULT_LATERAL_ACCEL_MPS2, speed_limits
from pacinglab.solver.request import SolveRequest
from pacinglab.text import clock_text

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
OUTDOOR_RIDES = (
    "sweatpy-ardennes-4078723797.fit",
    "Edge810-Vector-2013-08-16-15-35-10.fit",
    "2019-02-17-062644-ELEMNT-297E-195-0.fit",
    "Weather_XDATA_2016_02_06_13_01_22.fit",
    "Karoo-Botley_BW_Swanmore_Wickham-2025-05-09-1238.fit",
    "20130717_143733.fit",
    "UrbanBiker2019-04-18_16-12.gpx",
)
"""The rides recorded on real roads (the Zwift ride's corners are drawn, not ridden)."""

SUBJECT_14 = {"cp_w": 242.0, "awc_j": 7841.0, "recovery_a": 0.0772, "recovery_b_w": 222.5,
              "alpha_per_s": 0.0441, "mass_kg": 62.0}  # fmt: skip


def corners_table() -> None:
    print(f"sharpest corners at the default grip a = {DEFAULT_LATERAL_ACCEL_MPS2:g} m/s²")
    print(f"{'ride':<40} {'R m':>5} {'rec km/h':>8} {'pred km/h':>9} {'v²/R':>5}")
    used_all = []
    for name in OUTDOOR_RIDES:
        path = DATA / "rides" / name
        corners = sharpest_corners(read_activity(str(path)), read_course(str(path)))
        used = np.array([c.lateral_accel_mps2 for c in corners])
        used_all.extend(used)
        slower = sum(c.recorded_mps <= c.predicted_mps for c in corners)
        for corner in corners[:3]:
            print(
                f"{name[:40]:<40} {corner.radius_m:5.1f} {3.6 * corner.recorded_mps:8.1f} "
                f"{3.6 * corner.predicted_mps:9.1f} {corner.lateral_accel_mps2:5.2f}"
            )
        print(
            f"{'':<40} {len(corners)} corners: median v²/R {np.median(used):.2f} m/s², "
            f"max {used.max():.2f}; {slower} of {len(corners)} at or below the limit"
        )
    used_all = np.array(used_all)
    print(
        f"all {used_all.size} corners: median v²/R {np.median(used_all):.2f} m/s², 90th "
        f"percentile {np.percentile(used_all, 90):.2f}, "
        f"{(used_all <= DEFAULT_LATERAL_ACCEL_MPS2).mean():.0%} at or below the default"
    )


def ardennes_replay() -> None:
    path = DATA / "rides" / "sweatpy-ardennes-4078723797.fit"
    series, course = read_activity(str(path)), read_course(str(path))
    profile = parse_athlete(SUBJECT_14)
    rider, physiology = rider_of(profile), physiology_of(profile)
    print("\nreplay of the Ardennes ride (its power on its own course; 62 kg, default CdA, Crr)")
    for label, limits in (
        ("without limits", None),
        (f"corners at {DEFAULT_LATERAL_ACCEL_MPS2:g} m/s²", speed_limits(course)),
    ):
        report = replay_ride(series, course, rider, physiology, speed_limits=limits)
        print(
            f"  {label:<24} predicted {clock_text(report.predicted_time_s)}, actual moving "
            f"{clock_text(report.actual_moving_time_s)}"
        )


def monaco_nice() -> None:
    path = DATA / "courses" / "tdf2024_stage21_ITT_Monaco_Nice.geojson"
    course = read_course(str(path))
    profile = parse_athlete(SUBJECT_14)
    print("\nMonaco–Nice, Table II subject 14 at 62 kg, default preset")
    started = time.perf_counter()
    solution = SolveRequest.from_options(course, profile, {}).solve()
    record = solution.speed_limits
    elapsed = time.perf_counter() - started
    for label, time_s in (
        ("with the limits", record["time_s"]),
        ("without", record["time_without_s"]),
    ):
        print(f"  {label:<16} {clock_text(time_s)} ({time_s:.1f} s)")
    stretches = len(record["binding"])
    print(f"  the caps bind on {stretches} stretches; both solves took {elapsed:.1f} s")
    off = SolveRequest.from_options(course, profile, {"lateral_accel_mps2": None}).solve()
    for label, plan in (("without", off), ("with", solution)):
        fastest = int(np.argmax(plan.speed_mps))
        print(
            f"  fastest edge {label:<8} {3.6 * plan.speed_mps[fastest]:5.1f} km/h at "
            f"{plan.distance_m[fastest] / 1000:.1f} km, power there "
            f"{plan.power_w[min(fastest, plan.power_w.size - 1)]:.0f} W"
        )


if __name__ == "__main__":
    if not DATA.is_dir():
        sys.exit(f"{DATA} is absent")
    corners_table()
    ardennes_replay()
    if "--rides-only" not in sys.argv:
        monaco_nice()
