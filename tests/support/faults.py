"""What the fault tests share: the table of their outcomes, the athlete and courses they send,
and large files for uploads at once."""

from __future__ import annotations

import numpy as np

FAULT_TABLE: list[tuple[str, int, int, int, int]] = []
"""(fault, submitted, completed, lost, duplicated): a row per fault test, printed as it grows."""
SUB_14 = {"cp_w": 242.0, "awc_j": 7841.0, "recovery_a": 0.0772, "recovery_b_w": 222.5}
"""The profile of Table II subject 14 the fault tests' athletes are created with."""
FILE_BYTES = 3_000_000
"""About the size of each large file (`ride_csv`, `course_csv`)."""


def rolling_course_csv(length_m: float) -> bytes:
    """A course of `length_m` with rolling hills of 15 m every 2 km (steps of 50 m)."""
    distance_m = np.arange(0.0, length_m + 1.0, 50.0)
    elevation_m = 100.0 + 15.0 * np.sin(2.0 * np.pi * distance_m / 2_000.0)
    rows = [f"{d:.1f},{e:.3f}" for d, e in zip(distance_m, elevation_m, strict=True)]
    return ("distance_m,elevation_m\n" + "\n".join(rows) + "\n").encode()


def ride_csv(seed: int, target_bytes: int = FILE_BYTES) -> bytes:
    """A 5 Hz ride of about `target_bytes` round a 30 km loop, its power drawn from `seed`
    (so that each file is its own blob)."""
    samples = target_bytes // 55  # bytes a row, about
    time_s = np.arange(samples) / 5.0
    power_w = np.clip(250.0 + 30.0 * np.random.default_rng(seed).standard_normal(samples), 0, None)
    distance_m = np.cumsum(10.0 + np.sin(time_s / 300.0)) / 5.0
    angle = 2.0 * np.pi * distance_m / 30_000.0
    lat, lon = 45.0 + 0.04 * np.sin(angle), 5.0 + 0.06 * np.cos(angle)
    altitude_m = 200.0 + 50.0 * np.sin(3.0 * angle)
    rows = "".join(
        f"{t:.1f},{p:.1f},145,90,{d:.1f},{a:.7f},{o:.7f},{e:.1f}\n"
        for t, p, d, a, o, e in zip(time_s, power_w, distance_m, lat, lon, altitude_m, strict=True)
    )
    return ("time_s,power_w,heart_rate,cadence,distance_m,lat,lon,altitude_m\n" + rows).encode()


def course_csv(seed: int, target_bytes: int = FILE_BYTES) -> bytes:
    """A course of `distance_m,lat,lon,ele` every 2 m, of about `target_bytes`, its hills as
    high as `seed` makes them (so that each file is its own blob)."""
    points = target_bytes // 41
    distance_m = np.arange(points) * 2.0
    angle = 2.0 * np.pi * distance_m / 30_000.0
    lat, lon = 45.0 + 0.04 * np.sin(angle), 5.0 + 0.06 * np.cos(angle)
    ele = 200.0 + (40.0 + seed) * np.sin(3.0 * angle)
    rows = "".join(
        f"{d:.2f},{a:.9f},{o:.9f},{e:.2f}\n"
        for d, a, o, e in zip(distance_m, lat, lon, ele, strict=True)
    )
    return ("distance_m,lat,lon,ele\n" + rows).encode()
