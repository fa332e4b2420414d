"""Per-km tables at whole kilometres: `physics.splits.at_whole_km`, and the table of
`pacinglab simulate`, whose breakpoints (the course's points) fall between the kilometres."""

from __future__ import annotations

import numpy as np
import pytest

from pacinglab.athlete_profile import load_athlete, rider_of
from pacinglab.physics.dynamics import steady_speed_mps
from pacinglab.physics.splits import at_whole_km, km_marks_m
from pacinglab.text import clock_text

from support.subjects import TABLE_II


def test_marks_are_the_whole_kilometres_after_the_start_and_the_finish():
    assert km_marks_m(0.0, 2997.9) == pytest.approx([1000.0, 2000.0, 2997.9], abs=1e-12)
    # a re-plan from 1499 m: the next whole kilometre from the course start is 2 km
    assert km_marks_m(1499.0, 4496.9) == pytest.approx([2000.0, 3000.0, 4000.0, 4496.9])
    # a finish 1 µm past a whole kilometre is that kilometre, not a split of 1 µm
    assert km_marks_m(0.0, 1000.000001).tolist() == [1000.000001]
    assert km_marks_m(0.0, 800.0).tolist() == [800.0]


def test_channels_are_interpolated_at_the_marks_between_the_points():
    # points every 24.9825 m (a 2997.9 m course cut into 120 sections): 1000 m lies 0.7 m
    # past the point at 999.3 m, where time = 2·distance and w = 5000 − distance exactly
    distance_m = np.linspace(0.0, 2997.9, 121)
    marks_m, at = at_whole_km(distance_m, time_s=2.0 * distance_m, w_j=5000.0 - distance_m)
    assert marks_m == pytest.approx([1000.0, 2000.0, 2997.9], abs=1e-12)
    assert at["time_s"] == pytest.approx([2000.0, 4000.0, 5995.8], abs=1e-9)
    assert at["w_j"] == pytest.approx([4000.0, 3000.0, 2002.1], abs=1e-9)
    # the first point at or after 1 km, which a table of samples would show, is 24.3 m on
    assert distance_m[np.searchsorted(distance_m, 1000.0)] == pytest.approx(1024.2825)


def test_the_simulate_table_shows_the_ride_at_each_whole_kilometre(cli, tmp_path, athlete):
    # 260 W on a flat 2997.9 m road from the steady speed v: the speed stays v, time at a
    # kilometre is its distance over v, and above CP the tank drains at P − CP = 18 J/s
    # (Eq. 10), so W' at k km is 7841 − 18·k·1000/v. The course's points are 24.98 m apart,
    # so none but the start falls on a whole kilometre.
    flat = tmp_path / "flat.csv"
    flat.write_text("distance_m,elevation_m\n0,50\n2997.9,50\n")
    power_w, cp_w, awc_j = 260.0, TABLE_II[14]["cp_w"], TABLE_II[14]["awc_j"]
    v_mps = steady_speed_mps(power_w, 0.0, rider_of(load_athlete(athlete)))
    code, out, err = cli(
        "simulate", "--course", flat, "--athlete", athlete, "--power", power_w, "--v0-mps", v_mps
    )
    assert code == 0, err
    rows = [line.split() for line in out.splitlines()[1:4]]
    expected = []
    for mark_m in (1000.0, 2000.0, 2997.9):
        time_s = mark_m / v_mps
        expected.append(
            [
                f"{mark_m / 1000:.1f}",
                clock_text(time_s),
                f"{3.6 * v_mps:.1f}",
                f"{awc_j - (power_w - cp_w) * time_s:.0f}",
            ]
        )
    assert rows == expected
