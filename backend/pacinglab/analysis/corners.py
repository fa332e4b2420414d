"""The corners of a recorded ride: the turn radius the course's positions give, the speed the
rider took them at, and the corner speed limit sqrt(a_lat·R) of `pacinglab.physics.descents`.

The check of the corner limits against real riding: on a ride's own course (drawn from its own
GPS positions, noise and all), the sharpest corners are the local minima of the turn radius
below `MAX_CORNER_RADIUS_M`, at least `CORNER_SEPARATION_M` apart; at each the rider's speed is
the lowest recorded within `APEX_WINDOW_M` of the apex (riders are slowest at the apex), and
v²/R is the lateral acceleration the rider rode it at. Corners where the rider all but stopped
(below `STOPPED_MPS`: a junction, traffic) say nothing about grip and are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacinglab.analysis.recording import carried_forward, distance_along
from pacinglab.io.series import ActivitySeries
from pacinglab.physics.course import Course
from pacinglab.physics.descents import DEFAULT_LATERAL_ACCEL_MPS2, speed_limits

MAX_CORNER_RADIUS_M = 60.0
CORNER_SEPARATION_M = 100.0
APEX_WINDOW_M = 15.0
STOPPED_MPS = 2.0


@dataclass(frozen=True)
class RecordedCorner:
    """One corner of a ride: where, its radius, the rider's speed and the predicted limit."""

    at_m: float
    radius_m: float
    recorded_mps: float
    predicted_mps: float

    @property
    def lateral_accel_mps2(self) -> float:
        """v²/R at the recorded speed: the grip the rider used."""
        return self.recorded_mps**2 / self.radius_m


def sharpest_corners(
    series: ActivitySeries,
    course: Course,
    *,
    count: int = 10,
    lateral_accel_mps2: float = DEFAULT_LATERAL_ACCEL_MPS2,
) -> list[RecordedCorner]:
    """The `count` sharpest corners of the ride `series` on its course (module docstring),
    sharpest first; [] when the course has no positions or the ride no speed."""
    limits = speed_limits(course, lateral_accel_mps2)
    if limits is None or limits.radius_m is None:
        return []
    along_m = distance_along(series, course.length_m)
    if series.speed_mps is not None:
        speed = carried_forward(series.speed_mps)
    else:
        step_s = np.diff(series.time_s)
        with np.errstate(divide="ignore", invalid="ignore"):
            speed = np.concatenate(([0.0], np.where(step_s > 0, np.diff(along_m) / step_s, 0.0)))
    radius = limits.radius_m
    inner = radius[1:-1]
    minima = np.flatnonzero((inner <= radius[:-2]) & (inner <= radius[2:])) + 1
    minima = minima[radius[minima] < MAX_CORNER_RADIUS_M]
    corners: list[RecordedCorner] = []
    for i in minima[np.argsort(radius[minima], kind="stable")]:
        at_m = float(course.distance_m[i])
        if any(abs(at_m - c.at_m) < CORNER_SEPARATION_M for c in corners):
            continue
        near = np.abs(along_m - at_m) <= APEX_WINDOW_M
        if not near.any():
            continue
        recorded = float(np.nanmin(speed[near]))
        if not recorded >= STOPPED_MPS:
            continue
        corners.append(
            RecordedCorner(at_m, float(radius[i]), recorded, float(limits.corner_mps[i]))
        )
        if len(corners) == count:
            break
    return corners
