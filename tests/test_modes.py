"""The Eq. (34) labels of a pacing plan's steps (`classify_modes`) on steps whose mode is known.

Sub 14 (Table II): CP = 242 W, alpha = 0.0441 1/s, so with 5000 J left the limit of Eq. (5) is
CP + alpha·w = 242 + 220.5 = 462.5 W. The rules (the solver's module docstring): `max` within
1 % of the limit, `coast` below 1 % of CP (2.42 W), `cp` within 1 % of CP, `singular` when the
speed changes by at most 2 % of its mean over the step, else `recover` below CP, and above CP
whichever of the limit and the speed-holding power is nearer.
"""

from __future__ import annotations

import numpy as np
import pytest

from pacinglab.physics.parameters import Physiology
from pacinglab.solver.solve import classify_modes

from conftest import TABLE_II

SUB_14 = Physiology(**TABLE_II[14])
NO_LIMIT = Physiology(cp_w=242.0, awc_j=7841.0)

STEPS = [
    # (power W, speed in and out m/s, W' in and out J, label, why)
    (462.5, 1.0, 10.0, 5000.0, 5000.0, "max", "at CP + alpha·w: the all-out start"),
    (246.4, 10.0, 10.0, 5000.0, 100.0, "max", "the limit is taken at the step's lower W'"),
    (0.0, 16.0, 16.5, 5000.0, 5100.0, "coast", "no power on a descent"),
    (243.0, 10.0, 12.0, 5000.0, 5000.0, "cp", "within 2.42 W of CP, whatever the speed"),
    (200.0, 10.0, 10.15, 5000.0, 5000.0, "singular", "speed within 1.5 %: held"),
    (200.0, 12.0, 12.3, 5000.0, 5000.0, "recover", "speed changes 2.5 %: below CP, not held"),
    (150.0, 12.0, 12.6, 5000.0, 5050.0, "recover", "easing on a descent, 4.9 % faster"),
    (440.0, 8.0, 8.8, 5000.0, 4000.0, "max", "9.5 % faster, 22.5 W from the limit, 198 W above CP"),
    (300.0, 8.0, 8.8, 5000.0, 4000.0, "singular", "9.5 % faster, nearer CP than the limit"),
]


@pytest.mark.parametrize(("power_w", "v_in", "v_out", "w_in", "w_out", "label", "why"), STEPS)
def test_a_step_of_known_mode_gets_its_label(power_w, v_in, v_out, w_in, w_out, label, why):
    modes = classify_modes(
        np.array([power_w]), np.array([v_in, v_out]), np.array([w_in, w_out]), SUB_14
    )
    assert modes == (label,), why


def test_without_a_limit_power_above_cp_holds_the_speed():
    # With neither alpha nor a maximum power the limit is infinite: above CP the nearer of the
    # two is always the speed-holding power, even while the speed changes by 10 %.
    modes = classify_modes(
        np.array([400.0, 150.0]), np.array([8.0, 8.8, 9.7]), np.full(3, 7841.0), NO_LIMIT
    )
    assert modes == ("singular", "recover")


def test_labels_follow_the_plan_step_by_step():
    # One plan of the steps above in a row: n powers and n + 1 edge states give n labels, each
    # read from its own step's edges.
    power = np.array([462.5, 243.0, 0.0, 150.0])
    speed = np.array([1.0, 10.0, 12.0, 12.5, 13.2])
    w = np.array([5000.0, 5000.0, 5000.0, 5100.0, 5150.0])
    assert classify_modes(power, speed, w, SUB_14) == ("max", "cp", "coast", "recover")
