"""The solver carries all the physics of the simulator: wind, trainer mode, drivetrain losses.

The forward pass replays the plan with the accurate simulator under the same conditions, so the
DP's own estimate agreeing with that replay (within 0.1 %) shows that the DP integrated the same
forces; and the finish times move the way the physics says.
"""

import dataclasses

import numpy as np
import pytest

from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Conditions, Physiology, Rider
from pacinglab.solver.solve import solve

from support.subjects import TABLE_II

RIDER = Rider(total_mass_kg=70.0, cda_m2=0.32, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])


@pytest.fixture(scope="module")
def course():
    """2.5 km northwards: flat, a 5 % kilometre, then a −5 % half kilometre, flat."""
    distance_m = np.arange(0.0, 2501.0, 25.0)
    grade = np.select(
        [distance_m[:-1] < 500, distance_m[:-1] < 1500, distance_m[:-1] < 2000], [0.0, 0.05, -0.05],
        0.0,
    )  # fmt: skip
    elevation_m = np.concatenate([[100.0], 100.0 + np.cumsum(grade * 25.0)])
    return Course(distance_m=distance_m, elevation_m=elevation_m, heading_deg=np.zeros(grade.size))


@pytest.fixture(scope="module")
def still(course):
    return solve(course, RIDER, SUB_14)


# On a trainer there is no drag, so the cost-to-go curves more in v between nodes and the DP's
# estimate converges more slowly with the speed grid (0.38 % off its replay at 25 speed nodes,
# 0.10 % at 73 on this course); the replay itself moves by under 0.03 % across those grids.
@pytest.mark.parametrize(
    ("name", "conditions", "rider", "slower", "agreement"),
    [
        ("headwind", Conditions(wind_speed_mps=5.0, wind_from_deg=0.0), RIDER, True, 1e-3),
        ("tailwind", Conditions(wind_speed_mps=5.0, wind_from_deg=180.0), RIDER, False, 1e-3),
        (
            "drivetrain", Conditions(), dataclasses.replace(RIDER, drivetrain_efficiency=0.95),
            True, 1e-3,
        ),
        ("trainer", Conditions(trainer=True), RIDER, None, 5e-3),
    ],
)  # fmt: skip
def test_conditions_reach_the_dp(course, still, name, conditions, rider, slower, agreement):
    solution = solve(course, rider, SUB_14, conditions=conditions)
    assert solution.dp_time_s == pytest.approx(solution.total_time_s, rel=agreement), name
    if slower is True:
        assert solution.total_time_s > still.total_time_s * 1.01, name
    elif slower is False:
        assert solution.total_time_s < still.total_time_s * 0.99, name


def test_progress_is_reported_in_order_up_to_one(course):
    # The web service writes these fractions to the solve's row: after the course preparation
    # (0.05), after the DP sweeps (0.9 at most) and once the plan is replayed (1.0).
    reported: list[float] = []
    solve(course, RIDER, SUB_14, progress=reported.append)
    assert reported[0] == 0.05 and reported[-1] == 1.0
    assert reported == sorted(reported) and all(0.0 < f <= 1.0 for f in reported)
