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

from support.subjects import TABLE_II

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
    (440.0, 8.0, 8.8, 5000.0, 5000.0, "max", "9.5 % faster, 22.5 W from the limit, 198 W above CP"),
    (300.0, 8.0, 8.8, 5000.0, 5000.0, "singular", "9.5 % faster, nearer CP than the limit"),
    (352.25, 8.0, 8.8, 5000.0, 5000.0, "singular", "110.25 W from both: a tie holds the speed"),
    (2.0, 16.0, 16.5, 5000.0, 5100.0, "coast", "2 W is below 1 % of CP"),
    (2.42, 16.0, 16.5, 5000.0, 5100.0, "coast", "exactly 1 % of CP still coasts"),
    (200.0, 49.5, 50.5, 5000.0, 5000.0, "singular", "exactly 2 %: 1 m/s change at 50 m/s"),
    (200.0, 0.60, 0.62, 5000.0, 5000.0, "recover", "3.3 % at a crawl (no floor at 1 m/s)"),
]


@pytest.mark.parametrize(("power_w", "v_in", "v_out", "w_in", "w_out", "label", "why"), STEPS)
def test_a_step_of_known_mode_gets_its_label(power_w, v_in, v_out, w_in, w_out, label, why):
    modes = classify_modes(
        np.array([power_w]), np.array([v_in, v_out]), np.array([w_in, w_out]), SUB_14
    )
    assert modes == (label,), why


def test_a_maximum_power_caps_the_limit():
    # With a 400 W maximum the limit is min(CP + alpha·w, 400) = 400 W at 5000 J (Eq. 5): 396 W
    # is within 1 % of it. Without alpha the maximum alone is the limit: 380 W, 20 W below it
    # and 138 W above CP while the speed changes 9.5 %, is nearer the limit.
    capped = Physiology(**{**TABLE_II[14], "max_power_w": 400.0})
    only_max = Physiology(cp_w=242.0, awc_j=7841.0, max_power_w=400.0)
    speed, w = np.array([8.0, 8.8]), np.full(2, 5000.0)
    # exactly 1 % below the limit still counts as at it, even at a steady speed
    assert classify_modes(np.array([396.0]), np.full(2, 10.0), w, capped) == ("max",)
    assert classify_modes(np.array([380.0]), speed, w, only_max) == ("max",)
    assert classify_modes(np.array([300.0]), speed, w, only_max) == ("singular",)


def test_without_a_limit_power_above_cp_holds_the_speed():
    # With neither alpha nor a maximum power the limit is infinite: above CP the nearer of the
    # two is always the speed-holding power, even while the speed changes by 10 %.
    modes = classify_modes(
        np.array([400.0, 150.0]), np.array([8.0, 8.8, 9.7]), np.full(3, 7841.0), NO_LIMIT
    )
    assert modes == ("singular", "recover")


def test_exactly_1_percent_from_cp_is_cp():
    # CP 200 W makes the 1 % band exact in binary: 202 W and 198 W are `cp`.
    physiology = Physiology(cp_w=200.0, awc_j=7841.0)
    speed, w = np.array([8.0, 8.8, 9.7]), np.full(3, 7841.0)
    assert classify_modes(np.array([202.0, 198.0]), speed, w, physiology) == ("cp", "cp")


def test_labels_follow_the_plan_step_by_step():
    """n powers and n + 1 edge states give n labels, each read from its own step's two edges.

    Step 1 (200 W, 10 → 10.15 m/s) holds its speed, though it follows the start from 1 m/s;
    step 2 (246.4 W) is at the limit only because W' falls to 100 J at its end (CP + alpha·100
    = 246.41 W), not at the 5000 J of the edge before it.
    """
    power = np.array([462.5, 200.0, 246.4, 243.0, 0.0, 150.0])
    speed = np.array([1.0, 10.0, 10.15, 10.15, 12.0, 12.5, 13.2])
    w = np.array([5000.0, 5000.0, 5000.0, 100.0, 100.0, 200.0, 250.0])
    assert classify_modes(power, speed, w, SUB_14) == (
        "max",
        "singular",
        "max",
        "cp",
        "coast",
        "recover",
    )
