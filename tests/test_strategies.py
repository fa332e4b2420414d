"""Average and normalised power of a ride (`pacinglab.analysis.ride_summary`)."""

from __future__ import annotations

import numpy as np
import pytest

from pacinglab.analysis.ride_summary import average_power_w, normalised_power_w, summarise
from pacinglab.analysis.traces import RideTrace


def _ride(seconds: np.ndarray, power_w: np.ndarray) -> RideTrace:
    time_s = np.concatenate(([0.0], np.cumsum(seconds)))
    return RideTrace(
        distance_m=10.0 * time_s + np.arange(time_s.size), time_s=time_s, power_w=power_w
    )


def test_a_constant_power_is_its_own_average_and_normalised_power() -> None:
    ride = _ride(np.full(600, 1.0), np.full(600, 250.0))
    assert average_power_w(ride) == pytest.approx(250.0)
    assert normalised_power_w(ride) == pytest.approx(250.0)


def test_normalised_power_of_alternating_minutes() -> None:
    # 60 s at 400 W, 60 s at 100 W, twenty times: average 250 W. The 30 s rolling mean is 400 W
    # for 30 s, 100 W for 30 s and ramps evenly between them for 60 s of each 120 s, so its mean
    # fourth power is 0.25·400⁴ + 0.25·100⁴ + 0.5·(400⁵ − 100⁵)/(5·300), whose root is 314.9 W
    power_w = np.tile([400.0, 100.0], 20)
    ride = _ride(np.full(40, 60.0), power_w)
    expected = (0.25 * 400**4 + 0.25 * 100**4 + 0.5 * (400**5 - 100**5) / 1500) ** 0.25
    assert average_power_w(ride) == pytest.approx(250.0)
    assert normalised_power_w(ride) == pytest.approx(expected, abs=1.5)


def test_a_ride_shorter_than_the_window_and_one_without_power() -> None:
    short = _ride(np.array([10.0, 10.0]), np.array([300.0, 200.0]))
    assert normalised_power_w(short) == pytest.approx(250.0)
    unpowered = RideTrace(distance_m=np.array([0.0, 100.0]), time_s=np.array([0.0, 10.0]))
    summary = summarise(unpowered, name="self-paced", label="Self-paced ride")
    assert summary.average_power_w is None and summary.normalised_power_w is None
    assert summary.w_finish_j is None and summary.total_time_s == 10.0
