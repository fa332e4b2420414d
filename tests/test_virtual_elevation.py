"""CdA and Crr by the virtual-elevation method, on rides simulated with known values."""

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.dynamics import steady_speed_mps
from pacinglab.physics.parameters import Rider
from pacinglab.physics.virtual_elevation import fit_cda_crr

from support.synthetic_rides import simulated_ride

RIDER = Rider(total_mass_kg=78.0, cda_m2=0.30, crr=0.005)


def test_recovers_cda_and_crr_of_a_simulated_ride():
    # The fit's only approximation is ∫v³dt ≈ v̄³·dt over each second and cos θ ≈ 1 in the
    # rolling term (grades ≤ 8 %: cos θ ≥ 0.996); both are far below 1 % of the aerodynamic
    # and rolling work, hence the tolerances.
    time_s, power_w, speed_mps, altitude_m, _ = simulated_ride(RIDER)
    fit = fit_cda_crr(time_s, power_w, speed_mps, altitude_m, RIDER)
    assert fit.cda_m2 == pytest.approx(0.30, rel=0.01)
    assert fit.crr == pytest.approx(0.005, rel=0.05)
    assert fit.rms_elevation_error_m < 0.05
    assert fit.method == "cda-and-crr"
    # never below 2 m/s (180 W on 8 % holds ~2.9 m/s): every second is used, 30 windows of 60 s
    assert (fit.windows, fit.samples) == (30, 1800)


def test_elevation_noise_shows_in_the_error_and_the_standard_errors():
    # 0.5 m of independent noise on each recorded elevation: a window's elevation change carries
    # √2 · 0.5 = 0.71 m of it, which the RMS error reports, and the estimates stay within 3
    # standard errors of the truth.
    time_s, power_w, speed_mps, altitude_m, _ = simulated_ride(RIDER, seed=1)
    noisy = altitude_m + np.random.default_rng(2).normal(0.0, 0.5, altitude_m.size)
    fit = fit_cda_crr(time_s, power_w, speed_mps, noisy, RIDER)
    assert fit.rms_elevation_error_m == pytest.approx(0.71, rel=0.25)
    assert abs(fit.cda_m2 - 0.30) < 3 * fit.cda_se_m2 + 0.003
    assert abs(fit.crr - 0.005) < 3 * fit.crr_se + 0.00025


def test_a_pause_splits_the_ride_into_two_stretches():
    time_s, power_w, speed_mps, altitude_m, _ = simulated_ride(RIDER, duration_s=600)
    time_s = np.where(time_s > 300, time_s + 120.0, time_s)  # a 2-minute stop after 5 min
    fit = fit_cda_crr(time_s, power_w, speed_mps, altitude_m, RIDER)
    # 300 intervals before the stop make 5 windows; the interval across it is unusable and the
    # 299 after it make 4 more
    assert fit.windows == 9
    assert fit.cda_m2 == pytest.approx(0.30, rel=0.02)


def test_a_steady_ride_holds_crr_and_fits_cda_alone():
    # Constant power on a flat road from the steady speed: the speed never changes, so Σ Δs and
    # Σ v³dt are proportional and no ride could separate CdA from Crr. The fit says so, holds
    # the rider's Crr (the true one here) and then finds CdA exactly.
    v_steady = steady_speed_mps(250.0, 0.0, RIDER)
    time_s, power_w, speed_mps, altitude_m, _ = simulated_ride(
        RIDER, duration_s=600, hills_m=(0.0, 0.0), steady_w=250.0, v0=v_steady
    )
    fit = fit_cda_crr(time_s, power_w, speed_mps, altitude_m, RIDER)
    assert fit.method == "cda-only"
    assert fit.crr == RIDER.crr
    assert fit.cda_m2 == pytest.approx(0.30, rel=1e-3)
    assert any("cannot tell CdA from Crr" in w for w in fit.warnings)


def test_a_ride_without_continuous_riding_is_refused():
    time_s = np.arange(0.0, 300.0, 5.0)  # one sample every 5 s: no usable interval
    ones = np.ones_like(time_s)
    with pytest.raises(InputError, match="0 windows of 60 s"):
        fit_cda_crr(time_s, 200 * ones, 8 * ones, ones, RIDER)
