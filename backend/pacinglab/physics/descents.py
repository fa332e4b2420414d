"""Course realism on descents: corner speed limits from the course's curvature, braking into
them, and the spin-out speed above which pedalling adds no propulsion.

A rider cannot take a corner of radius R faster than the tyres' grip allows: the lateral
acceleration v²/R is at most a_lat, so

    v_corner = sqrt(a_lat · R).

Before a corner the rider brakes at no more than a_brake, so the speed allowed at s, before a
corner at s_c with its v_c, is sqrt(v_c² + 2·a_brake·(s_c − s)) (v² falls linearly in distance at
constant deceleration), and the cap at s is the least of these over every later corner:

    v_cap(s) = min over s_c ≥ s of sqrt(v_corner(s_c)² + 2·a_brake·(s_c − s)).

It is computed at the course points by one backward pass, cap_i = min(v_corner_i,
sqrt(cap_{i+1}² + 2·a_brake·(s_{i+1} − s_i))), which is that minimum exactly (the braking
parabola from a corner two points on passes through the one a point on).

**The turn radius** comes from the positions: GPS noise and the points of a drawn route make
false hairpins where three neighbouring points are compared, so the radius at s is that of the
circle through the positions at s − h, s and s + h along the track (h = `CURVATURE_HALF_WINDOW_M`,
15 m, a 30 m window), the circumradius R = abc / (4·area) of the three points in a local plane
(east and north metres about the middle point). A GPS error of 1 m across the road at the middle
point makes a straight road read as a corner of R ≈ h²/(2·1 m) ≈ 110 m (v_corner ≈ 21 m/s at the
default grip), where three points 5 m apart would read R ≈ 12 m. The window costs resolution on
the tightest hairpins (R below h, about 15 m, reads larger), which the conservative default grip
below allows for. Straight roads (collinear points) have R = ∞ and no cap; a road that turns back
on itself (an out-and-back course's turnaround: collinear points folding back) has the tightest
radius, `MIN_TURN_RADIUS_M` (3 m, a U-turn across two lanes), the least of any corner.

**The spin-out speed** is the speed at the athlete's top gear and highest cadence,
v = cadence/60 · chainring/cog · wheel circumference (`spin_out_speed_mps`: 53×11 at 120 rpm on
a 2.1 m wheel is 20.2 m/s, 72.9 km/h). Above it the pedals turn faster than the legs can, so
pedalling adds no propulsion. The propulsive power (`propulsive_power_w`) is the pedal power
below v_spin − `SPIN_OUT_TAPER_MPS` and fades linearly to 0 at v_spin: at v_spin and above the
power adds nothing, and on a flat road a rider at spin-out holds about v_spin (the taper keeps
Eq. 9 Lipschitz in v, so the integrators need no special case there). The W' balance (Eq. 10)
still counts the power pedalled: effort spent spinning out is wasted, and the DP avoids it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from pacinglab.physics.course import Course
from pacinglab.physics.parameters import DEFAULT_LATERAL_ACCEL_MPS2

DEFAULT_BRAKING_MPS2 = 3.0
"""The deceleration braking into a corner, m/s² (0.31 g): firm, controlled braking, about half
of what a bicycle's front brake can do on a dry road before the rear wheel lifts (≈ 0.6 g)."""

CURVATURE_HALF_WINDOW_M = 15.0
"""The turn radius at s is that of the circle through the positions at s − h, s, s + h (m)."""

SPIN_OUT_TAPER_MPS = 0.5
"""The propulsive power fades from the pedal power to 0 over this speed below spin-out (m/s)."""

MIN_TURN_RADIUS_M = 3.0
"""The tightest turn a road allows (m): a U-turn across two lanes, and the radius of an
out-and-back course's turnaround, where the positions fold back onto a line."""

EARTH_RADIUS_M = 6371008.8
"""The mean Earth radius (IUGG), for the local plane of the curvature."""


@dataclass(frozen=True)
class SpeedLimits:
    """The speed cap along a course, at its points (`distance_m`), and the spin-out speed.

    `radius_m` the turn radius at each point (∞ on a straight; None without positions or
    without a lateral limit), `corner_mps` = sqrt(a_lat·R), `cap_mps` the corner limits with
    braking into them (∞ where nothing limits). `spin_out_mps` None: pedalling adds power at
    every speed."""

    distance_m: np.ndarray
    radius_m: np.ndarray | None
    corner_mps: np.ndarray
    cap_mps: np.ndarray
    lateral_accel_mps2: float | None
    braking_mps2: float
    spin_out_mps: float | None

    @property
    def capped(self) -> bool:
        """True when some point of the course has a finite speed cap."""
        return bool(np.isfinite(self.cap_mps).any())

    def caps_between(self, edges_m: np.ndarray) -> np.ndarray:
        """The cap on each interval between `edges_m` (course distance, increasing): the least
        cap at its ends and at the course points inside it."""
        edges = np.asarray(edges_m, dtype=np.float64)
        at_edges = _interp_with_inf(edges, self.distance_m, self.cap_mps)
        caps = np.minimum(at_edges[:-1], at_edges[1:])
        first = np.searchsorted(self.distance_m, edges[:-1], side="right")
        last = np.searchsorted(self.distance_m, edges[1:], side="left")
        for k in np.flatnonzero(last > first):
            caps[k] = min(caps[k], float(self.cap_mps[first[k] : last[k]].min()))
        return caps


def _interp_with_inf(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Linear interpolation where ∞ stays ∞ (np.interp would give nan next to it)."""
    finite = np.where(np.isfinite(fp), fp, 1e300)
    values = np.interp(x, xp, finite)
    return np.where(values >= 1e299, np.inf, values)


def turn_radius_m(
    distance_m: np.ndarray,
    latitude_deg: np.ndarray,
    longitude_deg: np.ndarray,
    at_m: np.ndarray,
    half_window_m: float = CURVATURE_HALF_WINDOW_M,
) -> np.ndarray:
    """The turn radius at the distances `at_m` of a track (positions at `distance_m`): the
    circumradius R = abc/(4·area) of the positions at s − h, s, s + h (h = `half_window_m`,
    interpolated along the track, clipped to its ends) in the local east–north plane of the
    middle one (module docstring). ∞ where the three are collinear or coincide, on a straight;
    at least `MIN_TURN_RADIUS_M`, which is also the radius where the road turns back on itself
    (an out-and-back course's turn: the three collinear, both ends on one side)."""
    distance = np.asarray(distance_m, dtype=np.float64)
    at = np.asarray(at_m, dtype=np.float64)
    lat = np.asarray(latitude_deg, dtype=np.float64)
    lon = np.asarray(longitude_deg, dtype=np.float64)

    def position(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.clip(s, distance[0], distance[-1])
        return np.interp(s, distance, lat), np.interp(s, distance, lon)

    lat_b, lon_b = position(at)
    scale = math.pi / 180.0 * EARTH_RADIUS_M
    points = []
    for s in (at - half_window_m, at + half_window_m):
        lat_p, lon_p = position(s)
        east = (lon_p - lon_b) * scale * np.cos(np.radians(lat_b))
        north = (lat_p - lat_b) * scale
        points.append((east, north))
    (xa, ya), (xc, yc) = points
    a = np.hypot(xa, ya)
    c = np.hypot(xc, yc)
    b = np.hypot(xc - xa, yc - ya)
    twice_area = np.abs(xa * yc - ya * xc)
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = a * b * c / (2.0 * twice_area)
    flat = (twice_area <= 1e-9 * np.maximum(a * c, 1e-12)) | ~np.isfinite(radius)
    # collinear with both ends on one side of the middle: the road turns back (a U-turn)
    turned_back = flat & (xa * xc + ya * yc > 0.0)
    radius = np.where(flat, np.inf, radius)
    return np.maximum(np.where(turned_back, MIN_TURN_RADIUS_M, radius), MIN_TURN_RADIUS_M)


def braking_cap_mps(
    distance_m: np.ndarray, corner_mps: np.ndarray, braking_mps2: float = DEFAULT_BRAKING_MPS2
) -> np.ndarray:
    """v_cap(s_i) = min over j ≥ i of sqrt(v_corner_j² + 2·a_brake·(s_j − s_i)), by the
    backward pass of the module docstring (∞ where no corner lies ahead)."""
    distance = np.asarray(distance_m, dtype=np.float64)
    cap = np.asarray(corner_mps, dtype=np.float64).copy()
    for i in range(cap.size - 2, -1, -1):
        braked = math.sqrt(cap[i + 1] ** 2 + 2.0 * braking_mps2 * (distance[i + 1] - distance[i]))
        if braked < cap[i]:
            cap[i] = braked
    return cap


def speed_limits(
    course: Course,
    lateral_accel_mps2: float | None = DEFAULT_LATERAL_ACCEL_MPS2,
    spin_out_mps: float | None = None,
    *,
    braking_mps2: float = DEFAULT_BRAKING_MPS2,
    half_window_m: float = CURVATURE_HALF_WINDOW_M,
) -> SpeedLimits | None:
    """The speed limits of `course`: corner caps from its positions (the repaired track where
    the course keeps it, else its points) at grip `lateral_accel_mps2` with braking at
    `braking_mps2`, and the spin-out speed. None when neither applies (no lateral limit or no
    positions, and no spin-out)."""
    distance = np.asarray(course.distance_m, dtype=np.float64)
    radius = None
    if lateral_accel_mps2 is not None:
        if course.track_latitude_deg is not None and course.track_distance_m is not None:
            track = (course.track_distance_m, course.track_latitude_deg, course.track_longitude_deg)
        elif course.latitude_deg is not None and course.longitude_deg is not None:
            track = (distance, course.latitude_deg, course.longitude_deg)
        else:
            track = None
        if track is not None:
            radius = turn_radius_m(*track, distance, half_window_m)
    if radius is None and spin_out_mps is None:
        return None
    if radius is None:
        corner = np.full(distance.size, np.inf)
    else:
        corner = np.sqrt(float(lateral_accel_mps2) * radius)
    return SpeedLimits(
        distance_m=distance,
        radius_m=radius,
        corner_mps=corner,
        cap_mps=braking_cap_mps(distance, corner, braking_mps2),
        lateral_accel_mps2=None if radius is None else float(lateral_accel_mps2),
        braking_mps2=float(braking_mps2),
        spin_out_mps=None if spin_out_mps is None else float(spin_out_mps),
    )


def spin_out_speed_mps(
    chainring_teeth: float, cog_teeth: float, cadence_rpm: float, wheel_circumference_m: float
) -> float:
    """The speed at a gear and cadence: cadence/60 · chainring/cog · wheel circumference."""
    return cadence_rpm / 60.0 * chainring_teeth / cog_teeth * wheel_circumference_m


@njit(cache=True, nogil=True)
def propulsive_power_w(power_w: float, speed_mps: float, spin_out_mps: float) -> float:
    """The pedal power that propels at `speed_mps` (module docstring): all of it below
    v_spin − `SPIN_OUT_TAPER_MPS`, fading linearly to 0 at v_spin and above (∞: all of it)."""
    if speed_mps <= spin_out_mps - SPIN_OUT_TAPER_MPS:
        return power_w
    share = (spin_out_mps - speed_mps) / SPIN_OUT_TAPER_MPS
    return power_w * max(share, 0.0)
