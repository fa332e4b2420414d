"""CdA and Crr by the virtual-elevation method, on rides simulated with known values."""

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.parameters import GRAVITY_M_S2, Rider
from pacinglab.physics.virtual_elevation import fit_cda_crr

RIDER = Rider(mass_kg=78.0, cda_m2=0.30, crr=0.005)


def elevation_m(s):
    """A rolling road: waves of 30 m and 16 m from crest to trough (grades within ±8 %)."""
    return 15.0 * np.sin(2 * np.pi * s / 3000.0) + 8.0 * np.sin(2 * np.pi * s / 1100.0)


def grade_sin(s):
    slope = 15.0 * 2 * np.pi / 3000.0 * np.cos(2 * np.pi * s / 3000.0)
    slope += 8.0 * 2 * np.pi / 1100.0 * np.cos(2 * np.pi * s / 1100.0)
    return slope  # dh/ds along the road = sin θ


def simulated_ride(rider: Rider, duration_s: int = 1800, seed: int = 0):
    """1 Hz samples of a ride integrated in time by RK4 at 0.02 s (Eq. 9, calm air).

    Power changes every 30 s between 180 and 400 W (a range of speeds, so CdA and Crr separate).
    Recorded power is the mean over the past second, exact here since power steps on whole
    seconds. Returns time, power, speed, altitude.
    """
    rng = np.random.default_rng(seed)
    steps = rng.uniform(180.0, 400.0, size=duration_s // 30 + 1)
    m, g = rider.mass_kg, GRAVITY_M_S2

    def accel(s, v, p):
        sin_t = grade_sin(s)
        cos_t = np.sqrt(1 - sin_t**2)
        force = p / v - m * g * (sin_t + rider.crr * cos_t)
        force -= 0.5 * rider.air_density_kg_m3 * rider.cda_m2 * v * v
        return force / rider.effective_mass_kg

    h = 0.02
    s, v = 0.0, 8.0
    out = [(0.0, steps[0], v, elevation_m(0.0))]
    for second in range(duration_s):
        p = steps[second // 30]
        for _ in range(round(1 / h)):
            k1s, k1v = v, accel(s, v, p)
            k2s, k2v = v + h / 2 * k1v, accel(s + h / 2 * k1s, v + h / 2 * k1v, p)
            k3s, k3v = v + h / 2 * k2v, accel(s + h / 2 * k2s, v + h / 2 * k2v, p)
            k4s, k4v = v + h * k3v, accel(s + h * k3s, v + h * k3v, p)
            s += h / 6 * (k1s + 2 * k2s + 2 * k3s + k4s)
            v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        out.append((second + 1.0, p, v, elevation_m(s)))
    return tuple(np.array(column) for column in zip(*out, strict=True))


def test_recovers_cda_and_crr_of_a_simulated_ride():
    # The fit's only approximation is ∫v³dt ≈ v̄³·dt over each second and cos θ ≈ 1 in the
    # rolling term (grades ≤ 8 %: cos θ ≥ 0.996); both are far below 1 % of the aerodynamic
    # and rolling work, hence the tolerances.
    time_s, power_w, speed_mps, altitude_m = simulated_ride(RIDER)
    fit = fit_cda_crr(time_s, power_w, speed_mps, altitude_m, RIDER)
    assert fit.cda_m2 == pytest.approx(0.30, rel=0.01)
    assert fit.crr == pytest.approx(0.005, rel=0.05)
    assert fit.rms_elevation_error_m < 0.5
    # never below 2 m/s (180 W on 8 % holds ~2.9 m/s): every second is used, in one stretch
    assert (fit.stretches, fit.samples) == (1, 1800)


def test_elevation_noise_shows_in_the_error_and_the_standard_errors():
    # 0.5 m of independent noise on each recorded elevation: the RMS error reports it, and the
    # estimates stay within 3 standard errors of the truth (a lower bound SE, as documented).
    time_s, power_w, speed_mps, altitude_m = simulated_ride(RIDER, seed=1)
    noisy = altitude_m + np.random.default_rng(2).normal(0.0, 0.5, altitude_m.size)
    fit = fit_cda_crr(time_s, power_w, speed_mps, noisy, RIDER)
    assert fit.rms_elevation_error_m == pytest.approx(0.5, rel=0.15)
    assert abs(fit.cda_m2 - 0.30) < 3 * fit.cda_se_m2 + 0.003
    assert abs(fit.crr - 0.005) < 3 * fit.crr_se + 0.00025


def test_a_pause_splits_the_ride_into_two_stretches():
    time_s, power_w, speed_mps, altitude_m = simulated_ride(RIDER, duration_s=600)
    time_s = np.where(time_s > 300, time_s + 120.0, time_s)  # a 2-minute stop after 5 min
    fit = fit_cda_crr(time_s, power_w, speed_mps, altitude_m, RIDER)
    assert fit.stretches == 2
    assert fit.cda_m2 == pytest.approx(0.30, rel=0.02)


def test_a_ride_without_continuous_riding_is_refused():
    time_s = np.arange(0.0, 300.0, 5.0)  # one sample every 5 s: no usable interval
    ones = np.ones_like(time_s)
    with pytest.raises(InputError, match="no stretch of a minute"):
        fit_cda_crr(time_s, 200 * ones, 8 * ones, ones, RIDER)
