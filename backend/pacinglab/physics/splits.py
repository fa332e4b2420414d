"""The rows of a per-kilometre table of a ride or a plan: every whole kilometre along the course
and the finish, with the ride's state there, linear in distance between its points."""

from __future__ import annotations

import numpy as np

KM_M = 1000.0
FINISH_TOLERANCE_M = 1e-3
"""A whole kilometre closer than this to the finish is the finish: no split of a millimetre."""


def km_marks_m(start_m: float, end_m: float) -> np.ndarray:
    """Every whole kilometre from the course start after `start_m` and before `end_m`, then
    `end_m` (m): a ride from 1499 m to 4496.9 m has its rows at 2, 3 and 4 km and 4496.9 m."""
    first_m = (np.floor(start_m / KM_M) + 1.0) * KM_M
    return np.append(np.arange(first_m, end_m - FINISH_TOLERANCE_M, KM_M), end_m)


def at_whole_km(
    distance_m: np.ndarray, **channels: np.ndarray
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The marks `km_marks_m` of a ride known at points `distance_m` (increasing, from the
    course start), and each channel (one value per point) at the marks, interpolated linearly
    in distance between the two points around each mark."""
    distance_m = np.asarray(distance_m, dtype=np.float64)
    marks_m = km_marks_m(float(distance_m[0]), float(distance_m[-1]))
    return marks_m, {
        name: np.interp(marks_m, distance_m, np.asarray(values, dtype=np.float64))
        for name, values in channels.items()
    }
