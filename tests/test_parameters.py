"""What the energy balance and the power limit cannot use is refused, by the simulator and the
solver alike (one check, `pacinglab.physics.parameters.check_physiology`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import power_limit_w
from pacinglab.physics.parameters import Physiology, Rider, check_physiology
from pacinglab.physics.simulate import constant_power_plan, simulate
from pacinglab.solver.solve import solve

from support.subjects import TABLE_II

SUB_14 = Physiology(**TABLE_II[14])
BAD = [
    ({"cp_w": 0.0}, "CP is 0.0 W"),
    ({"cp_w": math.nan}, "CP is nan W"),
    ({"awc_j": -1.0}, "AWC is -1.0 J"),
    ({"alpha_per_s": -0.01}, "alpha is -0.01 1/s"),
    ({"alpha_per_s": math.inf}, "alpha is inf 1/s"),
    ({"max_power_w": 0.0}, "maximum power is 0.0 W"),
    ({"max_power_w": math.inf}, "maximum power is inf W"),
]


def _with(changes: dict[str, float]) -> Physiology:
    return Physiology(**{**TABLE_II[14], **changes})


@pytest.mark.parametrize(("changes", "message"), BAD)
def test_unusable_physiology_is_refused(changes, message) -> None:
    with pytest.raises(InputError, match=message):
        check_physiology(_with(changes))


@pytest.mark.parametrize(
    ("changes", "limit_w"),
    [
        ({}, 242.0 + 0.0441 * 7841.0),  # Table II, full tank: CP + alpha·AWC = 587.8 W
        ({"alpha_per_s": None, "max_power_w": 400.0}, 400.0),  # only a maximum power
        ({"alpha_per_s": None, "max_power_w": None, "awc_j": 0.0}, math.inf),  # no limit
    ],
)
def test_accepted_physiology_gives_the_limit_of_eq_5(changes, limit_w) -> None:
    physiology = _with(changes)
    check_physiology(physiology)
    assert power_limit_w(physiology.awc_j, physiology) == pytest.approx(limit_w, rel=1e-12)


def test_an_empty_tank_is_accepted_and_stays_empty_at_cp() -> None:
    """AWC = 0 J is a usable athlete (the range is AWC ≥ 0): at CP Eq. (10) spends nothing, so
    a 500 m flat ride at 242 W finishes with w = 0 J all the way."""
    course = Course(distance_m=np.array([0.0, 500.0]), elevation_m=np.array([100.0, 100.0]))
    rider = Rider(total_mass_kg=70.0, cda_m2=0.3, crr=0.004)
    physiology = _with({"alpha_per_s": None, "awc_j": 0.0})
    result = simulate(course, rider, physiology, constant_power_plan(course, 242.0))
    assert result.finished
    np.testing.assert_array_equal(result.w_j, 0.0)


@pytest.mark.parametrize("run", ["simulate", "solve"])
def test_the_simulator_and_the_solver_both_check(run: str) -> None:
    course = Course(distance_m=np.array([0.0, 500.0]), elevation_m=np.array([100.0, 100.0]))
    rider = Rider(total_mass_kg=70.0, cda_m2=0.3, crr=0.004)
    physiology = _with({"max_power_w": math.inf})
    with pytest.raises(InputError, match="maximum power is inf W"):
        if run == "simulate":
            simulate(course, rider, physiology, constant_power_plan(course, 250.0))
        else:
            solve(course, rider, physiology, preset="paper")
