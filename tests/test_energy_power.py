"""The paper's Fig. 5 from a 3MT: energy left against power over the fade, beside the fitted
line P = alpha·w + CP (`energy_power_points`)."""

from __future__ import annotations

import numpy as np
import pytest

from pacinglab.physiology.three_minute_test import energy_power_points, fit_three_minute_test

from support.synthetic import synthetic_three_minute_test

# Table II, subject 14
CP_W, AWC_J, ALPHA_PER_S = 242.0, 7841.0, 0.0441


def test_the_fade_lies_on_the_fitted_line_from_a_full_tank_to_an_empty_one() -> None:
    time_s, power_w = synthetic_three_minute_test(CP_W, AWC_J, ALPHA_PER_S, seed=14)
    fit = fit_three_minute_test(time_s, power_w)
    points = energy_power_points(time_s, power_w, fit)
    # one point per second from the peak to the end of the effort
    assert points.w_j.size == points.power_w.size
    assert points.w_j.size == round(fit.effort_end_s - fit.alpha_fit_start_s)
    # the tank is nearly full at the peak (only the 3 s ramp-up spent from it) and ends with
    # what the fit leaves in it
    assert 0.85 * fit.awc_j < points.w_j[0] <= fit.awc_j
    assert points.w_j[-1] == pytest.approx(fit.tank_left_j, abs=0.02 * fit.awc_j)
    # Eq. (5): power is alpha·w + CP up to the recording's noise, the fit's RMS residual
    off_w = points.power_w - (fit.cp_w + fit.alpha_per_s * points.w_j)
    assert np.sqrt(np.mean(off_w**2)) < 1.5 * fit.residual_w
    assert points.line_w_j.tolist() == [0.0, fit.awc_j]
    assert points.line_power_w.tolist() == pytest.approx(
        [fit.cp_w, fit.cp_w + fit.alpha_per_s * fit.awc_j]
    )
    assert set(points.to_dict()) == {"w_j", "power_w", "line_w_j", "line_power_w"}


def test_the_points_are_those_of_eq_3_written_out_second_by_second():
    """A slow reference: the tank at the peak is AWC less what the ramp's seconds above CP spent
    (those below CP spend nothing), then each second spends P − CP (Eq. 3); a second's power is
    set against the tank at its middle. The effort's peak is the highest power of the file."""
    time_s, power_w = synthetic_three_minute_test(CP_W, AWC_J, ALPHA_PER_S, seed=14)
    fit = fit_three_minute_test(time_s, power_w)
    onset, peak, end = int(fit.effort_start_s), int(fit.alpha_fit_start_s), int(fit.effort_end_s)
    assert fit.peak_power_w == max(power_w[onset:end])
    w_j = fit.awc_j
    for second in range(onset, peak):
        w_j -= max(power_w[second] - fit.cp_w, 0.0)
    expected = []
    for second in range(peak, end):
        excess_w = power_w[second] - fit.cp_w
        expected.append(w_j - excess_w / 2)
        w_j -= excess_w
    points = energy_power_points(time_s, power_w, fit)
    assert points.w_j.tolist() == pytest.approx(expected, rel=1e-12, abs=1e-9)


def test_the_seconds_before_the_effort_are_not_part_of_its_ramp():
    """Riding above CP before the effort's onset (here 50 W above, from the file's start) spends
    nothing of the effort's tank: the points are those of the file without it."""
    time_s, power_w = synthetic_three_minute_test(CP_W, AWC_J, ALPHA_PER_S, seed=14)
    fit = fit_three_minute_test(time_s, power_w)
    hard_before = power_w.copy()
    hard_before[: int(fit.effort_start_s)] = fit.cp_w + 50.0
    points = energy_power_points(time_s, power_w, fit)
    assert energy_power_points(time_s, hard_before, fit).w_j.tolist() == points.w_j.tolist()
