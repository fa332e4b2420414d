"""The paper's Fig. 5 from a 3MT: energy left against power over the fade, beside the fitted
line P = alpha·w + CP (`energy_power_points`)."""

from __future__ import annotations

import numpy as np
import pytest

from pacinglab.physiology.three_minute_test import energy_power_points, fit_three_minute_test

from synthetic import synthetic_three_minute_test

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
