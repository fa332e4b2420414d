"""Plan files: steps of power by distance."""

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.io.plans import parse_power_plan, read_power_plan


def test_reads_steps_and_ignores_other_columns(tmp_path):
    path = tmp_path / "plan.csv"
    path.write_text("distance_m,power_w,speed_mps,mode\n0,400,1.0,max\n500,260,11.2,cp\n")
    distance_m, power_w = read_power_plan(path)
    np.testing.assert_array_equal(distance_m, [0.0, 500.0])
    np.testing.assert_array_equal(power_w, [400.0, 260.0])


def test_kilometres_are_converted():
    distance_m, _ = parse_power_plan("km,watts\n0,250\n1.5,300\n")
    np.testing.assert_array_equal(distance_m, [0.0, 1500.0])


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "the plan is empty"),
        ("time,power\n0,250\n", "needs a distance column"),
        ("distance_m,power_w\n", "no steps"),
        ("distance_m,power_w\n100,250\n", "must start at 0 m"),
        ("distance_m,power_w\n0,250\n500,260\n400,270\n", "line 4: distances must increase"),
        ("distance_m,power_w\n0,fast\n", "line 2 is not two numbers"),
        ("distance_m,power_w\n0,2800\n", "power_w = 2800 is outside 0–2500 W"),
        ("distance_m,power_w\n0,nan\n", "not a finite number"),
    ],
)
def test_bad_plans_are_refused_with_the_line(text, expected):
    with pytest.raises(InputError, match=expected):
        parse_power_plan(text)
