"""Invariants of the optimal plan on random courses and athletes (Hypothesis).

Whatever the course, a plan must keep the W' balance within [0, AWC] (Eq. 10 and Eq. 12), never
ask for more than the power limit CP + alpha·w (Eq. 5) — the solver applies it at each step's
end, where a constant power above CP has drained w the most — hold no NaN, and the DP's own
finish time must agree with the accurate replay of its plan within 0.2 %: two errors of up to
0.1 % each by design, the forward pass keeping the previous power where changing it gains at
most 0.1 % of the step, and the DP's value read bilinearly off its grid. A course of 1.25 km
flat then 250 m at 9.4 % (below, as an explicit example) put them at 0.102 %.

The examples are drawn from a fixed seed (`derandomize`), so a run on a fresh machine checks
the same courses as the last one: a failure is a change in the solver, not a new draw.
"""

import math

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.solver.solve import solve

from support.subjects import TABLE_II

SECTION_M = 250.0

courses = st.lists(st.floats(min_value=-0.08, max_value=0.12), min_size=4, max_size=10)
athletes = st.sampled_from(sorted(TABLE_II))
masses = st.floats(min_value=55.0, max_value=95.0)


@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(grades=courses, subject=athletes, mass_kg=masses)
@example(grades=[0.0, 0.0, 0.0, 0.0, 0.0, 0.09375], subject=11, mass_kg=65.0)
def test_plans_respect_the_model_on_random_courses(grades, subject, mass_kg):
    distance_m = np.arange(0.0, len(grades) * SECTION_M + 1.0, 25.0)
    grade = np.asarray(grades)[
        np.minimum((distance_m[:-1] // SECTION_M).astype(int), len(grades) - 1)
    ]
    course = Course(
        distance_m=distance_m,
        elevation_m=np.concatenate([[100.0], 100.0 + np.cumsum(grade * 25.0)]),
    )
    physiology = Physiology(**TABLE_II[subject])
    rider = Rider(total_mass_kg=mass_kg, cda_m2=0.3, crr=0.004)
    solution = solve(course, rider, physiology, preset="default", step_m=125.0)

    arrays = [solution.power_w, solution.speed_mps, solution.w_j, solution.time_s]
    assert all(np.all(np.isfinite(a)) for a in arrays)
    w = np.asarray(solution.w_j)
    assert w.min() >= -1e-6 and w.max() <= physiology.awc_j + 1e-6
    limit_w = physiology.cp_w + physiology.alpha_per_s * w[1:]
    assert np.all(np.asarray(solution.power_w) <= limit_w + 0.5)
    assert np.all(np.asarray(solution.power_w) >= 0.0)
    assert math.isclose(solution.dp_time_s, solution.total_time_s, rel_tol=2e-3)
    assert np.all(np.diff(solution.time_s) > 0)
