"""A course: distance along the road, cleaned elevation, grade, heading and surface, and its
construction from imported track points (`course_from_track`) and summary (`course_summary`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pyproj import Geod

from pacinglab.errors import InputError
from pacinglab.physics.elevation import (
    DEFAULT_SMOOTHING_M,
    DEFAULT_SPACING_M,
    MAX_GRADE,
    clean_elevation,
    climbing_m,
)
from pacinglab.text import count_text


@dataclass(frozen=True)
class Course:
    """A road profile of n sections between n + 1 points.

    `distance_m` starts at 0 and strictly increases; `elevation_m` is the cleaned elevation at
    each point. Between two points the grade is constant, grade = Δelevation / Δdistance, and the
    road angle θ = arctan(grade) (the paper's Eq. 9 and 21). `heading_deg` (n values, 0 = north,
    clockwise, direction of travel) is there when the course has positions, for wind; `crr`
    (n values) overrides the athlete's rolling resistance per section where the surface differs.
    `raw_climbing_m` is the climbing of the elevation as imported, before cleaning, and
    `repairs` says in words what the import changed (duplicate points, backward jumps, ...).
    `track_*` keep the repaired track as imported (positions at their distances along the
    course), so that an exported course follows the road rather than chords between the evenly
    spaced points, which cut corners and shorten a twisting road by up to 1 %.
    `raw_distance_m` and `raw_elevation_m` are the repaired points before cleaning (their
    distance along the course and their elevation as imported), to draw beside the cleaned
    profile; None for a course not read from a file.
    """

    distance_m: np.ndarray
    elevation_m: np.ndarray
    heading_deg: np.ndarray | None = None
    crr: np.ndarray | None = None
    latitude_deg: np.ndarray | None = None
    longitude_deg: np.ndarray | None = None
    name: str = ""
    raw_climbing_m: float = float("nan")
    repairs: tuple[str, ...] = field(default_factory=tuple)
    track_distance_m: np.ndarray | None = None
    track_latitude_deg: np.ndarray | None = None
    track_longitude_deg: np.ndarray | None = None
    raw_distance_m: np.ndarray | None = None
    raw_elevation_m: np.ndarray | None = None

    @property
    def grade(self) -> np.ndarray:
        """Grade of each section, Δelevation / Δdistance (n values, fraction)."""
        return np.diff(self.elevation_m) / np.diff(self.distance_m)

    @property
    def length_m(self) -> float:
        return float(self.distance_m[-1] - self.distance_m[0])

    @property
    def climbing_m(self) -> float:
        """Total ascent of the cleaned elevation: the sum of its positive steps."""
        steps = np.diff(self.elevation_m)
        return float(steps[steps > 0].sum())

    @property
    def max_grade(self) -> float:
        return float(self.grade.max())

    @property
    def min_grade(self) -> float:
        return float(self.grade.min())

    @property
    def points(self) -> int:
        return int(self.distance_m.size)


MIN_COURSE_LENGTH_M = 100.0
MAX_COURSE_LENGTH_M = 1_000_000.0
"""The longest course: 1,000 km, three times the longest road stage raced (Bordeaux–Paris
was about 600 km; the Grand Tours' longest days are under 300 km). The cleaning works on a
1 m grid (`pacinglab.physics.elevation.FINE_STEP_M`), so a course's length is memory: before
this bound, a 44-byte file of two points 10⁶ km apart asked for 10⁹ grid points."""
MAX_COURSE_POINTS = 500_000
"""The most points a course file may have: a 1,000 km route at a point every 2 m (route files
put one every 5–20 m; a 20 MB CSV of distance and elevation holds about 1.3 million)."""
MAX_POINT_GAP_M = 10_000.0
"""The longest step between two points of a course: a route has a point at least at every
turn, so a 10 km gap is part of the route missing, or distances in the wrong unit."""
MIN_STEP_M = 0.01  # a step shorter than 1 cm between two points is a repeated position
REVERSAL_DEG = 120.0  # a step turning more than this from the one before it goes backwards
AHEAD_DEG = 90.0  # a step turning less than this from the one before it goes forwards
MAX_MISSING_ELEVATION_FRACTION = 0.1
WGS84 = Geod(ellps="WGS84")


def geodesic_steps(
    latitude_deg: np.ndarray, longitude_deg: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Forward azimuth (degrees, 0 = north, clockwise, in [0, 360)) and length (m) of each step
    between consecutive points, on the WGS84 ellipsoid (Karney's geodesic algorithm in pyproj)."""
    azimuth_deg, _, length_m = WGS84.inv(
        longitude_deg[:-1], latitude_deg[:-1], longitude_deg[1:], latitude_deg[1:]
    )
    return np.mod(np.asarray(azimuth_deg, dtype=float), 360.0), np.asarray(length_m, dtype=float)


def backward_points(latitude_deg: np.ndarray, longitude_deg: np.ndarray) -> np.ndarray:
    """Mask of points that jump back along the track and after which the track goes on ahead.

    Point j (2 <= j <= n − 2) goes back when the step j−1 → j turns more than REVERSAL_DEG
    (120°) from the step j−2 → j−1 while the step j−1 → j+1, which skips it, turns less than
    AHEAD_DEG (90°): the track went forward, j lies behind, and j+1 is ahead again (a GPS glitch,
    or a position rounded to 1e-5° stepping back by one unit). A hairpin or a sharp corner is not
    one: there the step j−1 → j+1 turns by more than 90° as well. Of consecutive flagged points
    only the first is marked; call again after removing them.
    """
    count = latitude_deg.size
    mask = np.zeros(count, dtype=bool)
    if count < 4:
        return mask
    azimuth_deg, _ = geodesic_steps(latitude_deg, longitude_deg)
    skip_deg, _, _ = WGS84.inv(
        longitude_deg[1:-2], latitude_deg[1:-2], longitude_deg[3:], latitude_deg[3:]
    )
    before_deg = azimuth_deg[:-2]  # step j−2 → j−1, for j = 2 .. n − 2
    into_deg = azimuth_deg[1:-1]  # step j−1 → j
    turn_into = np.abs(np.mod(into_deg - before_deg + 180.0, 360.0) - 180.0)
    turn_skip = np.abs(np.mod(np.asarray(skip_deg) - before_deg + 180.0, 360.0) - 180.0)
    flagged = (turn_into > REVERSAL_DEG) & (turn_skip < AHEAD_DEG)
    flagged[1:] &= ~flagged[:-1]
    mask[2:-1] = flagged
    return mask


def course_from_track(
    *,
    elevation_m: np.ndarray | None,
    latitude_deg: np.ndarray | None = None,
    longitude_deg: np.ndarray | None = None,
    distance_m: np.ndarray | None = None,
    name: str = "",
    source: str = "the course",
    repairs: tuple[str, ...] = (),
    spacing_m: float = DEFAULT_SPACING_M,
    smoothing_m: float = DEFAULT_SMOOTHING_M,
    distance_is_exact: bool = False,
) -> Course:
    """Build a cleaned `Course` from imported points: positions or distances, and elevations.

    Distance comes from the positions where there are any, as the sum of geodesic steps on the
    WGS84 ellipsoid; a device's distance channel is used only without positions. Positions are
    preferred because they measure every format the same way (routes and GeoJSON have no
    distance channel at all), because a device channel may come from a wheel sensor with a wrong
    circumference, and because the positions are what the heading and the exported track are
    drawn from: a distance from elsewhere would not match them.

    Repairs, each added to `repairs` with its count: points without a position are dropped;
    duplicate points (same position and elevation as the point before) and zero-length steps
    (same position, shorter than MIN_STEP_M) are removed, the first point kept; points that jump
    back along the track are removed (`backward_points`); without positions, points whose
    distance does not increase are removed. Missing elevations are interpolated along the
    distance when they are at most MAX_MISSING_ELEVATION_FRACTION of the points. The elevation is
    then cleaned (`pacinglab.physics.elevation.clean_elevation`); `raw_climbing_m` is the
    climbing of the repaired points before cleaning. Heading and positions are given at the
    course's points, positions interpolated along the track.

    With `distance_is_exact` (a course file that states its own distances next to positions,
    such as an exported course CSV) the given distances are kept and the positions serve the
    heading and the track only.

    Raises InputError, naming `source`, for fewer than 2 points, no elevation, too many missing
    elevations, or a course shorter than MIN_COURSE_LENGTH_M; and, naming the bound, for more
    than MAX_COURSE_POINTS points, a course longer than MAX_COURSE_LENGTH_M or a step between
    points longer than MAX_POINT_GAP_M (`check_course_bounds`), before any grid is made.
    """
    notes = list(repairs)
    if elevation_m is None or not np.isfinite(np.asarray(elevation_m, dtype=float)).any():
        raise InputError(
            f"{source} has no elevation, so the course has no grades; "
            "export it with elevation (altitude) at its points"
        )
    elevation_m = np.asarray(elevation_m, dtype=float)
    check_course_points(elevation_m.size, source)
    has_positions = latitude_deg is not None and longitude_deg is not None
    if has_positions:
        latitude_deg = np.asarray(latitude_deg, dtype=float)
        longitude_deg = np.asarray(longitude_deg, dtype=float)
        placed = np.isfinite(latitude_deg) & np.isfinite(longitude_deg)
        has_positions = bool(placed.any())
        if has_positions and not placed.all():
            notes.append(f"dropped {count_text(int((~placed).sum()), 'point')} without a position")
            latitude_deg, longitude_deg = latitude_deg[placed], longitude_deg[placed]
            elevation_m = elevation_m[placed]
            if distance_m is not None:
                distance_m = np.asarray(distance_m, dtype=float)[placed]
    if not has_positions and distance_m is None:
        raise InputError(
            f"{source} has neither positions nor distances; export the course with its track "
            "(latitude and longitude) or with a distance column"
        )
    _require_points(elevation_m.size, source)

    if has_positions:
        same_position = (latitude_deg[1:] == latitude_deg[:-1]) & (
            longitude_deg[1:] == longitude_deg[:-1]
        )
        same_elevation = (elevation_m[1:] == elevation_m[:-1]) | (
            np.isnan(elevation_m[1:]) & np.isnan(elevation_m[:-1])
        )
        duplicate = same_position & same_elevation
        _, step_m = geodesic_steps(latitude_deg, longitude_deg)
        zero_length = (step_m < MIN_STEP_M) & ~duplicate
        keep = np.concatenate(([True], ~(duplicate | zero_length)))
        if duplicate.any():
            notes.append(f"removed {count_text(int(duplicate.sum()), 'duplicate point')}")
        if zero_length.any():
            notes.append(
                f"removed {count_text(int(zero_length.sum()), 'zero-length step')} "
                "(a repeated position with another elevation)"
            )
        kept = np.flatnonzero(keep)
        backward = 0
        while True:
            back = backward_points(latitude_deg[kept], longitude_deg[kept])
            if not back.any():
                break
            backward += int(back.sum())
            kept = kept[~back]
        latitude_deg, longitude_deg, elevation_m = (
            latitude_deg[kept],
            longitude_deg[kept],
            elevation_m[kept],
        )
        if backward:
            notes.append(
                f"removed {count_text(backward, 'point')} that jumped back along the track"
            )
        _require_points(elevation_m.size, source)
        if distance_is_exact and distance_m is not None:
            track_m = np.asarray(distance_m, dtype=float)[kept]
            track_m = track_m - track_m[0]
        else:
            _, step_m = geodesic_steps(latitude_deg, longitude_deg)
            track_m = np.concatenate(([0.0], np.cumsum(step_m)))
    else:
        track_m = np.asarray(distance_m, dtype=float)
        known = np.isfinite(track_m)
        if not known.all():
            notes.append(f"dropped {count_text(int((~known).sum()), 'point')} without a distance")
            track_m, elevation_m = track_m[known], elevation_m[known]
        _require_points(track_m.size, source)
        latest_before = np.concatenate(([-np.inf], np.maximum.accumulate(track_m)[:-1]))
        keep = track_m > latest_before
        if not keep.all():
            notes.append(
                f"removed {count_text(int((~keep).sum()), 'point')} whose distance did not increase"
            )
            track_m, elevation_m = track_m[keep], elevation_m[keep]
        _require_points(track_m.size, source)
        track_m = track_m - track_m[0]

    length_m = float(track_m[-1])
    check_course_bounds(track_m, source)
    if length_m < MIN_COURSE_LENGTH_M:
        raise InputError(
            f"{source} is {length_m:.0f} m long; a course must be at least "
            f"{MIN_COURSE_LENGTH_M:.0f} m: export the whole route"
        )

    missing = ~np.isfinite(elevation_m)
    if missing.any():
        fraction = missing.mean()
        if fraction > MAX_MISSING_ELEVATION_FRACTION:
            raise InputError(
                f"{source} has no elevation at {missing.sum()} of its {missing.size} points "
                f"({fraction:.0%}, more than {MAX_MISSING_ELEVATION_FRACTION:.0%}); export it "
                "again with elevation, or add elevation in a route planner"
            )
        elevation_m = elevation_m.copy()
        elevation_m[missing] = np.interp(track_m[missing], track_m[~missing], elevation_m[~missing])
        notes.append(
            f"interpolated the elevation of {count_text(int(missing.sum()), 'point')} "
            f"of {missing.size} that had none"
        )

    profile = clean_elevation(track_m, elevation_m, spacing_m=spacing_m, smoothing_m=smoothing_m)
    if profile.clipped_sections:
        notes.append(
            f"clipped {count_text(profile.clipped_sections, 'section')} steeper than "
            f"{MAX_GRADE:.0%} to ±{MAX_GRADE:.0%}"
        )

    heading_deg = point_latitude_deg = point_longitude_deg = None
    if has_positions:
        unwrapped_deg = np.unwrap(longitude_deg, period=360.0)
        point_latitude_deg = np.interp(profile.distance_m, track_m, latitude_deg)
        point_longitude_deg = np.interp(profile.distance_m, track_m, unwrapped_deg)
        point_longitude_deg = np.mod(point_longitude_deg + 180.0, 360.0) - 180.0
        heading_deg, _ = geodesic_steps(point_latitude_deg, point_longitude_deg)

    return Course(
        distance_m=profile.distance_m,
        elevation_m=profile.elevation_m,
        heading_deg=heading_deg,
        latitude_deg=point_latitude_deg,
        longitude_deg=point_longitude_deg,
        name=name,
        raw_climbing_m=climbing_m(elevation_m),
        repairs=tuple(notes),
        track_distance_m=track_m if has_positions else None,
        track_latitude_deg=latitude_deg if has_positions else None,
        track_longitude_deg=longitude_deg if has_positions else None,
        raw_distance_m=track_m,
        raw_elevation_m=elevation_m,
    )


STEEPEST_SPAN_M = 100.0
"""The distance a course's steepest climb and descent are measured over (`steepest_grades`),
so that one short steep section between two points is not called the course's steepest climb.
On the four Tour de France time trials in the test data, over 100 m (and between two
points): Lacapelle-Marival −9.9 / +12.4 % (−10.7 / +12.9 %), Passy −7.7 / +14.9 %
(−8.1 / +15.4 %), Nuits −8.9 / +7.6 % (−9.2 / +7.7 %), Monaco–Nice −18.0 / +13.5 %
(−18.8 / +13.8 %)."""


def steepest_grades(
    distance_m: np.ndarray, elevation_m: np.ndarray, span_m: float = STEEPEST_SPAN_M
) -> tuple[float, float]:
    """The steepest climb and descent of a profile as mean grades over `span_m` (fractions):
    the largest and smallest (e(s + L) − e(s)) / L over every s of the course, the elevation
    linear between points; over the whole course where it is shorter than L. The difference
    is linear in s between the places where s or s + L is a point, so those places (every
    point, and every point L before one) give its extremes exactly. NaN for fewer than two
    points."""
    d = np.asarray(distance_m, dtype=float)
    e = np.asarray(elevation_m, dtype=float)
    if d.size < 2:
        return math.nan, math.nan
    span = min(float(span_m), float(d[-1] - d[0]))
    if not span > 0.0:
        return math.nan, math.nan
    last = float(d[-1]) - span
    starts = np.concatenate((d, d - span))
    starts = starts[(starts >= d[0]) & (starts <= last)]
    grade = (np.interp(starts + span, d, e) - np.interp(starts, d, e)) / span
    return float(grade.max()), float(grade.min())


def course_summary(course: Course) -> dict[str, object]:
    """The course in JSON-ready numbers: length_m, climbing_m (cleaned), raw_climbing_m
    (None when unknown), max_grade and min_grade (fractions: the steepest section between two
    points), steepest_climb_100m and steepest_descent_100m (fractions: over 100 m,
    `steepest_grades`), points, repairs (list of str), name and has_positions."""
    raw = course.raw_climbing_m
    climb, descent = steepest_grades(course.distance_m, course.elevation_m)
    return {
        "name": course.name,
        "length_m": course.length_m,
        "climbing_m": course.climbing_m,
        "raw_climbing_m": float(raw) if np.isfinite(raw) else None,
        "max_grade": course.max_grade,
        "min_grade": course.min_grade,
        "steepest_climb_100m": climb,
        "steepest_descent_100m": descent,
        "points": course.points,
        "repairs": list(course.repairs),
        "has_positions": course.latitude_deg is not None and course.longitude_deg is not None,
    }


def check_course_bounds(distance_m: np.ndarray, source: str) -> None:
    """InputError, naming `source` and the bound, for a course longer than
    MAX_COURSE_LENGTH_M or with a step between points longer than MAX_POINT_GAP_M (distances
    from 0, increasing)."""
    distance_m = np.asarray(distance_m, dtype=float)
    length_m = float(distance_m[-1] - distance_m[0]) if distance_m.size else 0.0
    if not length_m <= MAX_COURSE_LENGTH_M:
        raise InputError(
            f"{source} is {length_m / 1000:,.0f} km long; a course may be at most "
            f"{MAX_COURSE_LENGTH_M / 1000:,.0f} km: are its distances in metres? Split a "
            "longer route into stages"
        )
    steps_m = np.diff(distance_m)
    if steps_m.size and not steps_m.max() <= MAX_POINT_GAP_M:
        at = int(np.argmax(steps_m))
        raise InputError(
            f"{source} has {steps_m[at] / 1000:,.1f} km between two points (from km "
            f"{distance_m[at] / 1000:,.1f}); a course may have at most "
            f"{MAX_POINT_GAP_M / 1000:,.0f} km between points: export the whole route, with "
            "its points, or check that the distances are in metres"
        )


def check_course_points(count: int, source: str) -> None:
    """InputError, naming `source` and the bound, for more than MAX_COURSE_POINTS points."""
    if count > MAX_COURSE_POINTS:
        raise InputError(
            f"{source} has {count:,} points; a course may have at most {MAX_COURSE_POINTS:,} "
            "(a point every 2 m of 1,000 km): export the route with fewer points, or simplify "
            "it in a route planner"
        )


def _require_points(count: int, source: str) -> None:
    """Refuse a track of fewer than two points."""
    if count < 2:
        raise InputError(
            f"{source} has {count_text(count, 'usable point')}; a course needs a track of at least "
            "two points: export the whole route"
        )


def course_section(course: Course, start_m: float, end_m: float) -> Course:
    """The part of `course` from `start_m` to `end_m`, its distance counted from `start_m`.

    Interior points are kept as they are; the two ends are placed on the course's own
    piecewise-linear profile, so every grade of the section is a grade of the course.
    """
    if not 0.0 <= start_m < end_m <= course.distance_m[-1]:
        raise InputError(
            f"section {start_m:g}–{end_m:g} m is not within the {course.length_m:.0f} m course"
        )
    inside = (course.distance_m > start_m) & (course.distance_m < end_m)
    distance_m = np.concatenate(([start_m], course.distance_m[inside], [end_m]))
    elevation_m = np.interp(distance_m, course.distance_m, course.elevation_m)
    # section i of the new course lies in the course's section containing its midpoint
    middle_m = 0.5 * (distance_m[:-1] + distance_m[1:])
    index = np.clip(np.searchsorted(course.distance_m, middle_m) - 1, 0, course.points - 2)
    return Course(
        distance_m=distance_m - start_m,
        elevation_m=elevation_m,
        heading_deg=None if course.heading_deg is None else course.heading_deg[index],
        crr=None if course.crr is None else course.crr[index],
        name=course.name,
    )
