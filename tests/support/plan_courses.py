"""Generated courses for pacing plans: four kinds at the scale of real time trials.

Sections of 25 m; grades as functions of the distance s at each section's middle:

* flat: 0;
* rolling: 2 % × sin(2πs / 2 km) + 1 % × sin(2πs / 700 m), rises of 20–30 m;
* hilly: 5 % × sin(2πs / 5 km), climbs of 2.5 km and 80 m;
* steep: 1 km at 8 % then 2 km at −3 %, repeated.
"""

from __future__ import annotations

import numpy as np

from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider

SECTION_M = 25.0
PLAN_RIDER = Rider(total_mass_kg=70.0, cda_m2=0.3, crr=0.004)
KINDS = ("flat", "rolling", "hilly", "steep")


def plan_course(kind: str, length_m: float = 20000.0) -> Course:
    """A course of `kind` (module docstring), `length_m` long."""
    s = (np.arange(round(length_m / SECTION_M)) + 0.5) * SECTION_M
    grade = {
        "flat": 0.0 * s,
        "rolling": 0.02 * np.sin(2 * np.pi * s / 2000.0) + 0.01 * np.sin(2 * np.pi * s / 700.0),
        "hilly": 0.05 * np.sin(2 * np.pi * s / 5000.0),
        "steep": np.where((s // 1000.0) % 3 == 0, 0.08, -0.03),
    }[kind]
    distance = np.arange(grade.size + 1) * SECTION_M
    elevation = np.r_[0.0, np.cumsum(grade * SECTION_M)]
    return Course(distance_m=distance, elevation_m=elevation, name=f"{kind} {length_m / 1000:g} km")


def plan_problem(
    course: Course,
    physiology: Physiology,
    *,
    rider: Rider = PLAN_RIDER,
    distance_m: float | None = None,
    speed_mps: float = 1.0,
    w_j: float | None = None,
):
    """The pacing problem that `solve(course, rider, physiology)` solves on `course` (still air,
    no speed limits; by default a rolling start at 1 m/s with a full tank from the course start),
    to ride a plan on as the solve solved it."""
    from pacinglab.physics.dynamics import STILL_AIR
    from pacinglab.solver.problem import PacingProblem, RiderState

    start = RiderState(
        distance_m=float(course.distance_m[0]) if distance_m is None else distance_m,
        speed_mps=speed_mps,
        w_j=physiology.awc_j if w_j is None else w_j,
    )
    return PacingProblem(course, rider, physiology, STILL_AIR, None, start, name=course.name)
