"""Wind as a rider feels it: the headwind per section and the "feels like" grade and elevation.

Eq. (9) at a steady speed v (dv/dt = 0) balances the power at the wheel against the resistance,
η·u = v·F with

    F(θ, w) = m·g·(sin θ + Crr·cos θ) + ½·ρ·CdA·(v + w)·|v + w|,

w the headwind component (positive against the rider). The "feels like" grade of a section is
the grade θ_eq that costs the same power in still air at the same speed: F(θ_eq, 0) = F(θ, w),
so that

    m·g·(sin θ_eq + Crr·cos θ_eq) = m·g·(sin θ + Crr·cos θ) + ½·ρ·CdA·((v + w)·|v + w| − v²).

With S = sin θ + Crr·cos θ + ½·ρ·CdA·((v + w)·|v + w| − v²) / (m·g) and the identity
sin θ + Crr·cos θ = √(1 + Crr²)·sin(θ + φ), φ = arctan(Crr), the exact solution is

    θ_eq = arcsin(S / √(1 + Crr²)) − φ,     feels-like grade = tan θ_eq

(the branch of the road angles, where sin θ + Crr·cos θ increases with θ; |S| ≤ √(1 + Crr²) is
needed, i.e. the wind's extra drag must not exceed what a vertical wall would cost). Without
wind (w = 0) the extra drag is 0 and θ_eq = θ. A tailwind at the rider's speed (w = −v) removes
the drag: S = sin θ + Crr·cos θ − ½·ρ·CdA·v² / (m·g). On a trainer (footnote 2) there is no drag
and the grade is what it is. The headwind is the solver's own (`section_forces`): the wind
resolved along each section's heading where the course has positions, plus the uniform
`Conditions.headwind_mps`; without positions only the uniform part (`wind_ignored` says so).

The "feels like" elevation is the integral of the feels-like grade over the distance, started
at the course's elevation: the profile a rider in still air would climb for the same effort.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import section_forces
from pacinglab.physics.parameters import GRAVITY_M_S2, Conditions, Rider


@dataclass(frozen=True)
class FeelsLike:
    """The wind along a course at the planned speed: `distance_m` (n + 1 edges) and per interval
    `speed_mps`, `headwind_mps` (positive against the rider), `grade` and `feels_like_grade`
    (fractions), and `feels_like_elevation_m` (n + 1, the integral of the feels-like grade)."""

    distance_m: np.ndarray
    speed_mps: np.ndarray
    headwind_mps: np.ndarray
    grade: np.ndarray
    feels_like_grade: np.ndarray
    elevation_m: np.ndarray
    feels_like_elevation_m: np.ndarray
    wind_ignored: bool

    def summary(self) -> dict[str, Any]:
        """The interval with the strongest headwind, and the climbing (sum of the rises) of the
        course and of its feels-like profile over these edges, m."""
        strongest = int(np.argmax(self.headwind_mps))
        return {
            "strongest_headwind": {
                "from_m": float(self.distance_m[strongest]),
                "to_m": float(self.distance_m[strongest + 1]),
                "headwind_mps": float(self.headwind_mps[strongest]),
                "grade": float(self.grade[strongest]),
                "feels_like_grade": float(self.feels_like_grade[strongest]),
            },
            "climbing_m": _climbing_m(self.elevation_m),
            "feels_like_climbing_m": _climbing_m(self.feels_like_elevation_m),
            "wind_ignored": self.wind_ignored,
        }

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of the solution's `wind` (docs/solver.md)."""
        return {
            "distance_m": self.distance_m.tolist(),
            "speed_mps": self.speed_mps.tolist(),
            "headwind_mps": self.headwind_mps.tolist(),
            "grade": self.grade.tolist(),
            "feels_like_grade": self.feels_like_grade.tolist(),
            "feels_like_elevation_m": self.feels_like_elevation_m.tolist(),
            "summary": self.summary(),
        }


def feels_like_grade(
    grade: np.ndarray | float,
    headwind_mps: np.ndarray | float,
    speed_mps: np.ndarray | float,
    rider: Rider,
    crr: np.ndarray | float | None = None,
    drag_factor_kg_m: np.ndarray | float | None = None,
) -> np.ndarray:
    """The still-air grade that costs the same power at `speed_mps` (module docstring):
    tan(arcsin(S / √(1 + Crr²)) − arctan Crr). `crr` defaults to the rider's, the drag factor
    ½ρ·CdA to the rider's (0 on a trainer). Exactly `grade` where the wind adds no drag."""
    grade = np.asarray(grade, dtype=np.float64)
    wind = np.asarray(headwind_mps, dtype=np.float64)
    speed = np.asarray(speed_mps, dtype=np.float64)
    crr = np.asarray(rider.crr if crr is None else crr, dtype=np.float64)
    if drag_factor_kg_m is None:
        drag_factor_kg_m = 0.5 * rider.air_density_kg_m3 * rider.cda_m2
    drag = np.asarray(drag_factor_kg_m, dtype=np.float64)
    if not np.all(np.isfinite(speed) & (speed >= 0)):
        raise InputError("the speed for the feels-like grade must be a finite number ≥ 0 m/s")
    air = speed + wind
    extra_n = drag * (air * np.abs(air) - speed * speed)
    theta = np.arctan(grade)
    s = np.sin(theta) + crr * np.cos(theta) + extra_n / (rider.total_mass_kg * GRAVITY_M_S2)
    bound = np.sqrt(1.0 + crr * crr)
    if np.any(np.abs(s) > bound):
        raise InputError(
            "the wind's drag exceeds what any grade costs; check the wind speed (m/s, not km/h)"
        )
    with np.errstate(divide="ignore"):
        equivalent = np.tan(np.arcsin(s / bound) - np.arctan(crr))
    return np.where(extra_n == 0.0, grade, equivalent)


def feels_like(
    course: Course,
    rider: Rider,
    conditions: Conditions,
    speed_mps: np.ndarray | float,
    edges_m: np.ndarray | None = None,
) -> FeelsLike:
    """The headwind and the feels-like grade over the intervals between `edges_m` (the course's
    points by default; a solution's step edges for a plan) at `speed_mps` (one constant speed,
    or one per interval).

    Each interval is cut at the course points it holds; on each piece the section's headwind,
    grade and rolling resistance give the feels-like grade at the interval's speed, and an
    interval's values are the length-weighted means of its pieces (so the feels-like elevation
    at the edges is the exact integral of the pieces' feels-like grades).
    """
    course_m = np.asarray(course.distance_m, dtype=np.float64)
    edges = course_m if edges_m is None else np.asarray(edges_m, dtype=np.float64)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise InputError(
            "the edges for the feels-like grade must be at least 2 increasing distances"
        )
    if edges[0] < course_m[0] - 1e-6 or edges[-1] > course_m[-1] + 1e-6:
        raise InputError(
            f"the edges run from {edges[0]:g} to {edges[-1]:g} m, outside the "
            f"{course_m[0]:g}-{course_m[-1]:g} m course"
        )
    n = edges.size - 1
    speed = np.broadcast_to(np.asarray(speed_mps, dtype=np.float64), (n,)).copy()
    forces = section_forces(course, rider, conditions)
    crr = np.full(course_m.size - 1, rider.crr) if course.crr is None else np.asarray(course.crr)
    inside = course_m[(course_m > edges[0]) & (course_m < edges[-1])]
    cuts = np.unique(np.concatenate((edges, inside)))
    middle = 0.5 * (cuts[:-1] + cuts[1:])
    section = np.clip(np.searchsorted(course_m, middle, side="right") - 1, 0, course_m.size - 2)
    owner = np.clip(np.searchsorted(edges, middle, side="right") - 1, 0, n - 1)
    length = np.diff(cuts)
    grade = np.asarray(course.grade, dtype=np.float64)[section]
    wind = forces.headwind_mps[section]
    felt = feels_like_grade(
        grade,
        wind,
        speed[owner],
        rider,
        crr=crr[section],
        drag_factor_kg_m=forces.drag_factor_kg_m[section],
    )
    width = np.diff(edges)

    def mean(values: np.ndarray) -> np.ndarray:
        return np.bincount(owner, weights=values * length, minlength=n) / width

    elevation = np.interp(edges, course_m, np.asarray(course.elevation_m, dtype=np.float64))
    start = elevation[0]
    felt_rise = np.bincount(owner, weights=felt * length, minlength=n)
    return FeelsLike(
        distance_m=edges,
        speed_mps=speed,
        headwind_mps=mean(wind),
        grade=mean(grade),
        feels_like_grade=felt_rise / width,
        elevation_m=elevation,
        feels_like_elevation_m=start + np.concatenate(([0.0], np.cumsum(felt_rise))),
        wind_ignored=forces.wind_ignored,
    )


def feels_like_of_plan(
    course: Course,
    rider: Rider,
    conditions: Conditions,
    distance_m: np.ndarray,
    time_s: np.ndarray,
) -> FeelsLike:
    """`feels_like` over a plan's steps (a solution's `distance_m` and `time_s` edges) at each
    step's mean speed Δd/Δt."""
    distance = np.asarray(distance_m, dtype=np.float64)
    seconds = np.diff(np.asarray(time_s, dtype=np.float64))
    if np.any(seconds <= 0):
        raise InputError("the plan's times must increase from step to step")
    return feels_like(course, rider, conditions, np.diff(distance) / seconds, edges_m=distance)


def has_wind(conditions: Conditions) -> bool:
    """Whether `conditions` give a wind: a wind speed or a uniform headwind."""
    return conditions.wind_speed_mps != 0.0 or conditions.headwind_mps != 0.0


def _climbing_m(elevation_m: np.ndarray) -> float:
    return float(np.clip(np.diff(elevation_m), 0.0, None).sum())
