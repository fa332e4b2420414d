"""Courses drawn from straights and arcs about 0° N 0° E, the hairpin descent among them, for
the tests of speed limits on descents and of solving one problem."""

from __future__ import annotations

import math

import numpy as np

from pacinglab.physics.course import Course
from pacinglab.physics.descents import EARTH_RADIUS_M

from support.writers import write_geojson

METRES_PER_DEGREE = math.pi / 180.0 * EARTH_RADIUS_M
ACCURACY = 0.002
"""The `default` preset's stated accuracy: 0.2 % of the finish time."""


def course_of_path(
    x_m: np.ndarray, y_m: np.ndarray, elevation_m: np.ndarray, spacing_m: float
) -> Course:
    """A course along points of the local plane (east, north metres) about 0° N 0° E."""
    return Course(
        distance_m=np.arange(x_m.size) * spacing_m,
        elevation_m=elevation_m,
        latitude_deg=y_m / METRES_PER_DEGREE,
        longitude_deg=x_m / METRES_PER_DEGREE,
    )


def path(pieces: list[tuple[float, float]], spacing_m: float = 5.0):
    """Points every `spacing_m` along straights and arcs: (length m, curvature 1/m) each."""
    x, y, heading = [0.0], [0.0], 0.0
    for length_m, curvature in pieces:
        for _ in range(round(length_m / spacing_m)):
            heading += curvature * spacing_m
            x.append(x[-1] + spacing_m * math.sin(heading))
            y.append(y[-1] + spacing_m * math.cos(heading))
    return np.array(x), np.array(y)


def hairpin_descent() -> Course:
    """3 km down at 6 %: 1.5 km straight, a 180° hairpin of radius 15 m, 1.5 km straight."""
    x, y = path([(1500.0, 0.0), (math.pi * 15.0, 1.0 / 15.0), (1500.0, 0.0)])
    distance = np.arange(x.size) * 5.0
    return course_of_path(x, y, -0.06 * distance, 5.0)


def write_hairpin(file_path):
    """The hairpin descent as a GeoJSON course ([lon, lat, elevation] positions)."""
    course = hairpin_descent()
    positions = np.column_stack((course.longitude_deg, course.latitude_deg, course.elevation_m))
    return write_geojson(file_path, [positions.tolist()])
