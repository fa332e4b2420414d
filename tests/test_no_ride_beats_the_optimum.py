"""No ride the simulator rides is faster than the optimal solve of the same course (Hypothesis).

The simulator holds the power limit of Eq. (5) by default, as a rider must: whatever plan it
is given (a constant power, or a power per 250 m section, up to 700 W, far above the limit),
the finish cannot beat the optimum by more than the solver's stated accuracy (docs/solver.md):
0.2 % on courses of 3 km and more, 0.6 % on shorter ones, where the optimum rides at the limit
from the start and the plan's constant power per 100 m step cannot follow its decay as closely
as the simulator holding the limit does (1 km flat: 0.56 %, 1.5 km: 0.21 %, 3 km: none).
Ridden past the limit (`enforce_power_limit=False`), 600 W for 3 km beats the optimum by
seconds.

The examples are drawn from a fixed seed (`derandomize`) and bounded (10 examples).
"""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import PowerPlan, constant_power_plan, simulate
from pacinglab.solver.solve import solve

from support.subjects import TABLE_II

SECTION_M = 250.0
SHORT_COURSE_M = 3000.0


def stated_accuracy(length_m: float) -> float:
    """The `default` preset's accuracy as docs/solver.md states it (a fraction of the time)."""
    return 2e-3 if length_m >= SHORT_COURSE_M else 6e-3


RIDER = Rider(total_mass_kg=78.0, cda_m2=0.3, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])

grades = st.lists(st.floats(min_value=-0.06, max_value=0.08), min_size=4, max_size=16)
powers = st.lists(st.floats(min_value=100.0, max_value=700.0), min_size=1, max_size=8)


def sectioned_course(section_grades: list[float]) -> Course:
    distance_m = np.arange(0.0, len(section_grades) * SECTION_M + 1.0, 25.0)
    grade = np.asarray(section_grades)[
        np.minimum((distance_m[:-1] // SECTION_M).astype(int), len(section_grades) - 1)
    ]
    elevation_m = np.concatenate([[100.0], 100.0 + np.cumsum(grade * 25.0)])
    return Course(distance_m=distance_m, elevation_m=elevation_m)


@settings(
    max_examples=10,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(section_grades=grades, section_powers=powers)
def test_no_simulated_ride_is_faster_than_the_optimum(section_grades, section_powers):
    course = sectioned_course(section_grades)
    optimum = solve(course, RIDER, SUB_14)
    length_m = float(course.distance_m[-1])
    edges = np.linspace(0.0, length_m, len(section_powers) + 1)
    plans = [
        PowerPlan(distance_m=edges, power_w=np.asarray(section_powers)),
        constant_power_plan(course, section_powers[0]),
    ]
    for plan in plans:
        ride = simulate(course, RIDER, SUB_14, plan)
        if not ride.finished:
            continue
        assert ride.min_w_j >= 0.0
        accuracy = stated_accuracy(float(course.distance_m[-1]))
        assert ride.total_time_s >= optimum.total_time_s * (1.0 - accuracy)


def test_riding_past_the_limit_would_beat_the_optimum():
    # Why the limit must be held: 3 km flat at 600 W ridden as given (W' far below 0) is
    # faster than the optimum; held at CP + alpha·w it is not.
    course = sectioned_course([0.0] * 12)
    optimum = solve(course, RIDER, SUB_14)
    plan = constant_power_plan(course, 600.0)
    ignored = simulate(course, RIDER, SUB_14, plan, enforce_power_limit=False)
    held = simulate(course, RIDER, SUB_14, plan)
    assert ignored.min_w_j < 0.0 and ignored.total_time_s < optimum.total_time_s - 10.0
    assert held.limited and held.total_time_s > optimum.total_time_s * (1.0 - 2e-3)
