"""Interval tests (the paper's Fig. 4) simulated by the paper's own model, for testing the fit.

The rider's energy w follows Eq. (10) at 1 Hz: dw/dt = −(P − CP) above CP and
dw/dt = CP − (a·P + b) below CP (Eq. (3) with Eq. (4)), capped at AWC; in the all-out the
rider holds the maximum power of Eq. (5), P = CP + alpha·w, so w decays exponentially and each
second's power is the exact mean of that exponential over the second.

Noise (all four off with zero): the rider's power in the steady phases scatters around the
target with a standard deviation of `noise_w` (2 W by default, what an ergometer in ERG mode
shows second to second); in the all-out the rider falls short of the maximum by a random
fraction |N(0, all_out_shortfall)| of the excess each second (2 % by default); the meter adds
N(0, `meter_noise_w`) to each second it records (0 by default), and records whole watts
(`meter_resolution_w`). The model is driven by the power the rider actually produced, so only
the meter's noise and rounding are measurement error: the meter noise makes an all-out that
has emptied the tank waver around CP, some seconds above it and some below.
"""

from __future__ import annotations

import math
from itertools import product
from typing import NamedTuple

import numpy as np

from pacinglab.plans.lab_workouts import RECOVERY_POWERS, recovery_power_w

RAMP_UP_FRACTIONS = (0.35, 0.75)
"""Fraction of the maximal excess power held in the first seconds of the all-out (flywheel)."""


def synthetic_interval_test(
    cp_w: float,
    awc_j: float,
    alpha_per_s: float,
    recovery_a: float,
    recovery_b_w: float,
    *,
    recovery_power_w: float,
    recovery_s: int,
    seed: int,
    noise_w: float = 2.0,
    all_out_shortfall: float = 0.02,
    meter_resolution_w: float = 1.0,
    meter_noise_w: float = 0.0,
    warmup_s: int = 600,
    warmup_power_w: float | None = None,
    all_out_s: int = 180,
    cooldown_s: int = 300,
) -> tuple[np.ndarray, np.ndarray]:
    """One interval test at 1 Hz: (time_s, power_w).

    Warm-up at `warmup_power_w` (0.6·CP by default), 120 s at CP4 = CP + AWC/240, `recovery_s`
    at `recovery_power_w`, `all_out_s` of maximal effort, and a cool-down at the warm-up power.
    """
    rng = np.random.default_rng(seed)
    easy_w = 0.6 * cp_w if warmup_power_w is None else warmup_power_w
    cp4_w = cp_w + awc_j / 240.0

    def steady(target_w: float, n: int) -> np.ndarray:
        return np.maximum(target_w + noise_w * rng.standard_normal(n), 0.0)

    w_j = awc_j
    recorded: list[float] = []

    def ride(power: np.ndarray) -> None:
        nonlocal w_j
        for p in power.tolist():
            rate = cp_w - p if p >= cp_w else cp_w - (recovery_a * p + recovery_b_w)
            w_j = min(w_j + rate, awc_j)
            recorded.append(p)

    ride(steady(easy_w, warmup_s))
    ride(steady(cp4_w, 120))
    ride(steady(recovery_power_w, recovery_s))
    shortfall = np.minimum(np.abs(all_out_shortfall * rng.standard_normal(all_out_s)), 0.2)
    for k in range(all_out_s):
        effort = RAMP_UP_FRACTIONS[k] if k < len(RAMP_UP_FRACTIONS) else 1.0 - shortfall[k]
        w_next = w_j * math.exp(-effort * alpha_per_s)
        recorded.append(cp_w + (w_j - w_next))
        w_j = w_next
    ride(steady(easy_w, cooldown_s))

    power_w = np.array(recorded)
    if meter_noise_w > 0:
        power_w = np.maximum(power_w + meter_noise_w * rng.standard_normal(power_w.size), 0.0)
    if meter_resolution_w > 0:
        power_w = np.round(power_w / meter_resolution_w) * meter_resolution_w
    return np.arange(power_w.size, dtype=float), power_w


def true_recovered_j(
    cp_w: float,
    awc_j: float,
    recovery_a: float,
    recovery_b_w: float,
    *,
    recovery_power_w: float,
    recovery_s: float,
) -> float:
    """Energy the model recovers in a noiseless test: min(AWC/2, T·(CP − a·P − b)) (Eq. (10))."""
    return min(awc_j / 2.0, recovery_s * (cp_w - recovery_a * recovery_power_w - recovery_b_w))


# Recovery protocols (power W, duration s) per subject. The paper's 80 W / 2, 6, 15 min plus two
# powers between 80 W and CP, chosen from Table II so that two or more powers stay unsaturated:
# a test is saturated when T·(CP − a·P − b) ≥ AWC/2. Subject 9 (AWC 1010 J) refills its 505 J
# deficit in 23 s at 80 W, so it needs 30-45 s recoveries close to CP, repeated to average out
# meter rounding, which is the main error left (±0.5 W each second over 300 hard seconds).
PAPER_DURATIONS_S = (120, 360, 900)
PROTOCOLS = {
    subject: [(power_w, s) for power_w, durations_s in plan.items() for s in durations_s]
    for subject, plan in {
        6: {80: PAPER_DURATIONS_S, 180: PAPER_DURATIONS_S, 225: PAPER_DURATIONS_S},
        9: {80: PAPER_DURATIONS_S, 190: (120,), 170: (30, 30), 200: (30, 30), 225: (30, 45)},
        11: {80: PAPER_DURATIONS_S, 200: PAPER_DURATIONS_S, 300: PAPER_DURATIONS_S},
        12: {80: PAPER_DURATIONS_S, 120: PAPER_DURATIONS_S, 150: PAPER_DURATIONS_S},
        14: {80: PAPER_DURATIONS_S, 160: PAPER_DURATIONS_S, 200: PAPER_DURATIONS_S},
        16: {80: PAPER_DURATIONS_S, 120: (120, 360), 160: PAPER_DURATIONS_S},
    }.items()
}

# Second-to-second scatter of the rider's power. Subject 9's CP4 is only AWC/240 = 4.2 W above
# CP, so a 2 W scatter drops seconds of the CP4 interval below CP, where the model recovers
# instead of spending; 1 W (a steady ergometer) keeps the interval above CP as the protocol means.
NOISE_W = {9: 1.0}


# The paper's nine interval tests (Section IV, Fig. 4): recoveries at 80 W, 0.9·P_GET and midway
# between P_GET and CP, each for 2, 6 and 15 min. P_GET is Sub 12's 173 W and, for Subs 6 and 14,
# 0.75·CP (the gas exchange threshold typically lies at 70-80 % of CP). Sub 12's midway power,
# (173 + 217)/2 = 195 W, lies above (CP − b)/a = 174 W, where his a·P + b exceeds CP: that
# recovery drains the tank, by 217 − (0.1176·195 + 196.5) = −2.43 J each second.
FIG4_P_GET_W = {6: 0.75 * 269.0, 12: 173.0, 14: 0.75 * 242.0}
FIG4_RECOVERY_MINUTES = (2, 6, 15)
FIG4_NOISE_W = (3.0, 5.0)
"""Each test's meter noise, drawn uniformly from 3 to 5 W: N(0, noise) on each second."""


class Fig4Test(NamedTuple):
    """One of the nine interval tests: its recovery (`RECOVERY_POWERS` name, W, s), the
    standard deviation of its meter noise (W) and its 1 Hz record."""

    recovery: str
    recovery_power_w: float
    recovery_s: int
    noise_w: float
    time_s: np.ndarray
    power_w: np.ndarray


def fig4_interval_tests(
    cp_w: float,
    awc_j: float,
    alpha_per_s: float,
    recovery_a: float,
    recovery_b_w: float,
    *,
    p_get_w: float,
    seed: int,
) -> list[Fig4Test]:
    """The nine interval tests of Fig. 4 for one rider, simulated by `synthetic_interval_test`.

    The recovery powers come from `pacinglab.plans.lab_workouts.recovery_power_w`, the one
    implementation the workouts use. The rider holds the trainer's targets exactly
    (`noise_w` = 0) and falls short of the all-out's maximum by 2 % of the excess (the default);
    the meter adds N(0, sigma) to every second with sigma drawn per test from `FIG4_NOISE_W`,
    and records whole watts. The model is driven by the power ridden, so the true a and b hold
    exactly and only the meter's noise stands between the fit and them.
    """
    rng = np.random.default_rng(seed)
    tests = []
    for i, (recovery, minutes) in enumerate(product(RECOVERY_POWERS, FIG4_RECOVERY_MINUTES)):
        power_w = recovery_power_w(recovery, cp_w=cp_w, p_get_w=p_get_w)
        noise_w = float(rng.uniform(*FIG4_NOISE_W))
        time_s, power = synthetic_interval_test(
            cp_w,
            awc_j,
            alpha_per_s,
            recovery_a,
            recovery_b_w,
            recovery_power_w=power_w,
            recovery_s=60 * minutes,
            seed=1000 * seed + i,
            noise_w=0.0,
            meter_noise_w=noise_w,
        )
        tests.append(Fig4Test(recovery, power_w, 60 * minutes, noise_w, time_s, power))
    return tests
