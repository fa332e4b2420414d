"""A recorded ride on a course: each sample's distance along it, the recorder's pauses, and how
far the ride's positions lie from the course's line (`course_offset`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pyproj import Proj
from scipy.spatial import cKDTree

from pacinglab.errors import InputError
from pacinglab.io.series import ActivitySeries
from pacinglab.physics.course import Course, geodesic_steps

OFFSET_QUANTILE = 0.95
"""The share of a ride's positions whose distance from the course line `CourseOffset` reports
(`within_m`): a few wild GPS fixes (a tunnel, a cold start) do not move it."""

LINE_SPACING_M = 5.0
"""The course line is measured at points this far apart along it (m): a position's distance
from the line is then within half of it, 2.5 m, of its distance from the nearest point."""


@dataclass(frozen=True)
class CourseOffset:
    """How far a ride's positions lie from the course's line (m).

    `within_m`: `OFFSET_QUANTILE` (95 %) of the positions lie at most this far from it;
    `max_m`: the farthest one; `positions`: how many positions were measured.
    """

    within_m: float
    max_m: float
    positions: int


def course_offset(series: ActivitySeries, course: Course) -> CourseOffset | None:
    """How far the ride's positions lie from the course's line, or None when the ride or the
    course has no positions (a position: a sample with latitude and longitude).

    The line is the course's track as imported (its evenly spaced points without one). Both
    are projected onto the plane of an azimuthal equidistant projection of the WGS84 ellipsoid
    centred on the course (pyproj); within 100 km of its centre it stretches distances by less
    than 1 part in 20,000, and a ride far away comes out far away. The line is cut into points
    `LINE_SPACING_M` apart and each position measured to the nearest (a k-d tree).
    """
    line_latitude = course.track_latitude_deg
    line_longitude = course.track_longitude_deg
    if line_latitude is None or line_longitude is None:
        line_latitude, line_longitude = course.latitude_deg, course.longitude_deg
    if (
        line_latitude is None
        or line_longitude is None
        or series.latitude_deg is None
        or series.longitude_deg is None
    ):
        return None
    latitude = np.asarray(series.latitude_deg, dtype=np.float64)
    longitude = np.asarray(series.longitude_deg, dtype=np.float64)
    placed = np.isfinite(latitude) & np.isfinite(longitude)
    if not placed.any():
        return None
    line_latitude = np.asarray(line_latitude, dtype=np.float64)
    line_longitude = np.asarray(line_longitude, dtype=np.float64)
    projection = Proj(
        proj="aeqd",
        lat_0=float(np.mean([line_latitude.min(), line_latitude.max()])),
        lon_0=float(np.mean([line_longitude.min(), line_longitude.max()])),
        ellps="WGS84",
    )
    line_x, line_y = projection(line_longitude, line_latitude)
    ride_x, ride_y = projection(longitude[placed], latitude[placed])
    tree = cKDTree(_points_along(np.asarray(line_x), np.asarray(line_y), LINE_SPACING_M))
    distance_m, _ = tree.query(np.column_stack((ride_x, ride_y)))
    return CourseOffset(
        within_m=float(np.quantile(distance_m, OFFSET_QUANTILE)),
        max_m=float(np.max(distance_m)),
        positions=int(distance_m.size),
    )


def _points_along(x: np.ndarray, y: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline's vertices and points between them at most `spacing` apart, as (n, 2)."""
    dx, dy = np.diff(x), np.diff(y)
    pieces = np.maximum(np.ceil(np.hypot(dx, dy) / spacing), 1.0).astype(np.int64)
    segment = np.repeat(np.arange(pieces.size), pieces)
    first = np.repeat(np.cumsum(pieces) - pieces, pieces)
    fraction = (np.arange(segment.size) - first) / pieces[segment]
    points = np.column_stack(
        (x[segment] + fraction * dx[segment], y[segment] + fraction * dy[segment])
    )
    return np.vstack((points, [[x[-1], y[-1]]]))


def distance_along(series: ActivitySeries, length_m: float) -> np.ndarray:
    """Each sample's distance along the course, scaled to the course's length.

    From the positions when the ride has them (the course is drawn from them), else from the
    device's distance channel. Missing values are carried forward; the result never decreases.
    """
    if series.latitude_deg is not None and series.longitude_deg is not None:
        latitude = carried_forward(series.latitude_deg)
        longitude = carried_forward(series.longitude_deg)
        _, step_m = geodesic_steps(latitude, longitude)
        along = np.concatenate(([0.0], np.cumsum(np.nan_to_num(step_m))))
    elif series.distance_m is not None:
        along = carried_forward(series.distance_m)
        along = np.maximum.accumulate(np.nan_to_num(along - along[np.isfinite(along)][0]))
    else:
        raise InputError("the ride has neither positions nor distance, so it cannot be replayed")
    if along[-1] <= 0:
        raise InputError("the ride does not move: its distance never grows")
    return along * (length_m / along[-1])


def carried_forward(values: np.ndarray) -> np.ndarray:
    """NaNs replaced by the last value before them (the first value fills a leading gap)."""
    values = np.asarray(values, dtype=float)
    known = np.isfinite(values)
    if not known.any():
        return values
    index = np.where(known, np.arange(values.size), 0)
    np.maximum.accumulate(index, out=index)
    filled = values[index]
    filled[: int(np.argmax(known))] = values[known][0]
    return filled
