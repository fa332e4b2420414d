"""A winding course with positions and 1 Hz recordings of rides on it (or moved off it), for
the tests of comparing a recorded ride with a plan of its course."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from pacinglab.io.series import ActivitySeries
from pacinglab.physics.course import WGS84, Course, course_from_track
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import constant_power_plan, simulate

from support.subjects import TABLE_II
from support.writers import write_geojson

RIDER = Rider(total_mass_kg=70.0, cda_m2=0.28, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])
COURSE_M = 5_000.0
TRACK_STEP_M = 10.0
WANDER_M = 8.0
"""The ride's positions wander up to this far to the side of the road (m), slowly (every
700 m), as a GPS track of the road does: a smooth offset adds almost nothing to its length."""


def winding_track() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """5 km from 45° N 5° E, heading east and swinging ±30° every 3 km: (lat, lon, elevation)."""
    along_m = np.arange(0.0, COURSE_M + TRACK_STEP_M / 2, TRACK_STEP_M)
    heading_deg = 90.0 + 30.0 * np.sin(2.0 * np.pi * along_m[:-1] / 3000.0)
    latitude, longitude = [45.0], [5.0]
    for azimuth in heading_deg:
        lon, lat, _ = WGS84.fwd(longitude[-1], latitude[-1], azimuth, TRACK_STEP_M)
        latitude.append(lat)
        longitude.append(lon)
    elevation = 200.0 + 30.0 * np.sin(np.pi * along_m / COURSE_M)
    return np.array(latitude), np.array(longitude), elevation


LATITUDE, LONGITUDE, ELEVATION = winding_track()
COURSE = course_from_track(
    elevation_m=ELEVATION, latitude_deg=LATITUDE, longitude_deg=LONGITUDE, name="winding"
)


def recorded_ride(course: Course, *, north_m: float = 0.0) -> ActivitySeries:
    """A 250 W ride of `course` as a 1 Hz recorder sees it: positions on the road, wandering
    `WANDER_M` to its side, and moved `north_m` north."""
    result = simulate(course, RIDER, SUB_14, constant_power_plan(course, 250.0))
    time_s = np.unique(
        np.append(np.arange(0.0, np.floor(result.total_time_s) + 1.0), result.total_time_s)
    )
    along_m = np.interp(time_s, result.time_s, result.distance_m)
    latitude = np.interp(along_m, course.track_distance_m, course.track_latitude_deg)
    longitude = np.interp(along_m, course.track_distance_m, course.track_longitude_deg)
    heading = np.interp(along_m, course.distance_m[:-1], course.heading_deg)
    side_m = WANDER_M * np.sin(2.0 * np.pi * along_m / 700.0)
    longitude, latitude, _ = WGS84.fwd(longitude, latitude, heading + 90.0, side_m)
    if north_m:
        longitude, latitude, _ = WGS84.fwd(
            longitude, latitude, np.zeros_like(latitude), np.full(latitude.size, north_m)
        )
    return ActivitySeries(
        time_s=time_s,
        power_w=np.full(time_s.size, 250.0),
        source_format="gpx",
        latitude_deg=np.asarray(latitude),
        longitude_deg=np.asarray(longitude),
    )


def ride_distance_m(series: ActivitySeries) -> np.ndarray:
    """Distance ridden at each sample, along the ride's own positions (m)."""
    _, _, step_m = WGS84.inv(
        series.longitude_deg[:-1],
        series.latitude_deg[:-1],
        series.longitude_deg[1:],
        series.latitude_deg[1:],
    )
    return np.concatenate(([0.0], np.cumsum(step_m)))


def off_course_km(message: str) -> float:
    """The distance beyond which 5 % of the ride's positions lie, from the refusal (km)."""
    found = re.search(r"5 % of them more than ([\d,.]+) (k?m)", message)
    assert found, message
    value = float(found.group(1).replace(",", ""))
    return value if found.group(2) == "km" else value / 1000.0


def write_course(path: Path) -> Path:
    """The winding course as GeoJSON: [lon, lat, elevation] positions."""
    positions = np.column_stack((LONGITUDE, LATITUDE, ELEVATION))
    return write_geojson(path, [positions.tolist()])
