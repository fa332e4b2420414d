"""1 Hz power recordings generated from the paper's models, for testing the fits.

3-minute all-out tests follow Eq. (3) and Eq. (5): the tank w starts full at AWC, the rider
ramps up over `ramp_s` seconds and then holds the maximum power P = CP + alpha·w, so
dw/dt = −alpha·w. Each 1 Hz sample is the exact mean of that exponential over its second,
P_k = CP + w_k·(1 − exp(−alpha)), and w_{k+1} = w_k·exp(−alpha). Ramp-up seconds below CP leave
the full tank full; seconds above CP spend P − CP.

Noise is measurement noise: independent N(0, noise_w²) added to each recorded second (it does
not feed back into w), clipped at 0 W. How much noise the tolerances of the tests allow
(CP within 1.5 W, AWC within 2 %, alpha within 5 %) follows from the standard errors of the
exponential fit, which grow in proportion to the noise. Per watt of noise, for a full 180 s test
with a 3 s ramp-up (computed from the Jacobian of the fit):

    subject     CP SE (W)   AWC SE (J, % of AWC)   alpha SE (% of alpha)
    Sub 6        0.12         17  (0.14 %)            0.18 %
    Sub 9        0.12         18  (1.7 %)             2.2 %
    Sub 11       0.12         16  (0.10 %)            0.14 %
    Sub 12       0.11         13  (0.24 %)            0.32 %
    Sub 14       0.11         14  (0.18 %)            0.24 %
    Sub 16       0.17         29  (0.32 %)            0.37 %

The AWC error is mostly the CP error times 180 s. Sub 9 (AWC 1010 J, peak only ~36 W above CP)
sets the limit: its 2 % AWC tolerance (20 J) is 4 standard errors only for noise up to
~0.3 W per second, about what rounding to whole watts adds (1/√12 = 0.29 W). So the tolerance
tests use `TOLERANCE_NOISE_W = 0.3` for Sub 9 and `ERGOMETER_NOISE_W = 2.0` for the others.
A real power meter is much noisier second to second (an ergometer in ERG mode ~2 W, a road
power meter 5–10 W), and then one 3MT gives Sub 9's AWC only to ±9 % (1 SE at 5 W) and alpha
to ±11 %; the other subjects' CP to ±0.6–0.9 W, AWC to ±0.5–1.6 %, alpha to ±0.7–1.9 %.
`REALISTIC_NOISE_W = 5.0` checks that the reported standard errors are honest at such noise.
"""

from __future__ import annotations

import math

import numpy as np

TOLERANCE_NOISE_W = 0.3
"""Noise (W per second) at which every Table II subject meets the tolerances with margin."""

ERGOMETER_NOISE_W = 2.0
"""Second-to-second scatter of a lab ergometer holding a set power (W)."""

REALISTIC_NOISE_W = 5.0
"""Second-to-second scatter of a road power meter at 1 Hz (W)."""


def synthetic_three_minute_test(
    cp_w: float,
    awc_j: float,
    alpha_per_s: float,
    *,
    seed: int,
    noise_w: float = TOLERANCE_NOISE_W,
    ramp_s: int = 3,
    warmup_s: int = 600,
    cooldown_s: int = 300,
    effort_s: int = 180,
    paced_start_s: int = 0,
    paced_fraction: float = 0.5,
    end_rise_w: float = 0.0,
    warmup_fraction: float = 0.5,
    cooldown_fraction: float = 0.4,
) -> tuple[np.ndarray, np.ndarray]:
    """A 3MT recording: (time_s, power_w) at 1 Hz, the effort starting at second `warmup_s`.

    Warm-up at `warmup_fraction`·CP, then the effort of `effort_s` seconds: second i of the
    ramp-up (i = 0 .. ramp_s − 1) holds the warm-up power plus (i + 1)/(ramp_s + 1) of the rise
    to the maximum power; during a paced start the rider holds CP + `paced_fraction` of the
    available excess for `paced_start_s` seconds before going all-out; then maximum power.
    `end_rise_w` adds a linear rise over the last 30 s (a rider who held back). Cool-down at
    `cooldown_fraction`·CP. Noise as in the module docstring.
    """
    decay = -math.expm1(-alpha_per_s)  # 1 − exp(−alpha): fraction of w spent per second
    start_w = warmup_fraction * cp_w
    w_j = awc_j
    effort = np.empty(effort_s)
    for i in range(effort_s):
        max_w = cp_w + decay * w_j
        paced_w = cp_w + paced_fraction * (max_w - cp_w) if paced_start_s else max_w
        if i < ramp_s:
            power = start_w + (i + 1) / (ramp_s + 1) * (paced_w - start_w)
        elif i < ramp_s + paced_start_s:
            power = paced_w
        else:
            effort[i] = max_w
            w_j *= 1.0 - decay
            continue
        effort[i] = power
        w_j = min(awc_j, w_j - (power - cp_w))
    if end_rise_w:
        tail = min(30, effort_s)
        effort[-tail:] += end_rise_w * np.arange(1, tail + 1) / tail
    power_w = np.concatenate(
        [np.full(warmup_s, start_w), effort, np.full(cooldown_s, cooldown_fraction * cp_w)]
    )
    return _recorded(power_w, noise_w, seed)


def three_minute_test_analytic(cp_w: float, awc_j: float, alpha_per_s: float) -> dict[str, float]:
    """Closed-form facts about a noiseless synthetic 3MT with `ramp_s=0` (all-out from second 0).

    Then w_k = AWC·q^k with q = exp(−alpha) and P_k − CP = (1 − q)·w_k, so over 180 s:
    tank left = AWC·q^180; the paper's CP (mean of seconds 150..179) is too high by
    bias = AWC·q^150·(1 − q^30)/30; the paper's AWC = AWC − tank left − 180·bias.
    """
    q = math.exp(-alpha_per_s)
    left_j = awc_j * q**180
    bias_w = awc_j * q**150 * (1.0 - q**30) / 30.0
    return {
        "tank_left_j": left_j,
        "naive_cp_bias_w": bias_w,
        "naive_cp_w": cp_w + bias_w,
        "naive_awc_j": awc_j - left_j - 180.0 * bias_w,
    }


def synthetic_ramp_test(
    *,
    seed: int,
    start_w: float = 80.0,
    end_w: float = 313.0,
    step_w: float = 1.0,
    step_s: int = 6,
    warmup_s: int = 300,
    cooldown_s: int = 300,
    noise_w: float = REALISTIC_NOISE_W,
) -> tuple[np.ndarray, np.ndarray]:
    """A ramp test to exhaustion: `step_w` more every `step_s` s from `start_w` to `end_w`."""
    steps = np.arange(start_w, end_w + 1e-9, step_w)
    power_w = np.concatenate(
        [np.full(warmup_s, start_w), np.repeat(steps, step_s), np.full(cooldown_s, 0.3 * start_w)]
    )
    return _recorded(power_w, noise_w, seed)


def synthetic_step_test(
    *,
    seed: int,
    start_w: float = 130.0,
    end_w: float = 330.0,
    step_w: float = 20.0,
    step_s: int = 180,
    last_step_s: int | None = None,
    warmup_s: int = 300,
    cooldown_s: int = 300,
    noise_w: float = REALISTIC_NOISE_W,
) -> tuple[np.ndarray, np.ndarray]:
    """A step test: `step_s`-second steps of `step_w` from `start_w` to `end_w`.

    `last_step_s` shortens the last step (exhaustion part-way through it).
    """
    steps = np.arange(start_w, end_w + 1e-9, step_w)
    blocks = [np.full(warmup_s, 0.6 * start_w)]
    blocks += [np.full(step_s, level) for level in steps[:-1]]
    blocks += [np.full(step_s if last_step_s is None else last_step_s, steps[-1])]
    blocks += [np.full(cooldown_s, 0.5 * start_w)]
    return _recorded(np.concatenate(blocks), noise_w, seed)


def synthetic_flat_ride(
    *, seed: int, power_w: float = 200.0, duration_s: int = 3600, noise_w: float = REALISTIC_NOISE_W
) -> tuple[np.ndarray, np.ndarray]:
    """An even ride: constant power with noise, no all-out effort."""
    return _recorded(np.full(duration_s, power_w), noise_w, seed)


def synthetic_power_curve_rides(
    cp_w: float,
    w_prime_j: float,
    durations_s: list[int],
    *,
    pmax_w: float | None = None,
    shortfall: dict[int, float] | None = None,
    efforts_per_ride: int = 2,
    easy_s: int = 1200,
    seed: int = 0,
    noise_w: float = 0.0,
) -> list[np.ndarray]:
    """Rides holding one maximal constant-power effort for each duration, easy riding between.

    The effort of duration t holds P(t) = CP + W'/t (Eq. 1, 2-parameter) or, with `pmax_w`,
    Morton's P(t) = CP + W'/(t + W'/(Pmax − CP)). `shortfall` maps a duration to a fraction by
    which that effort falls short (a sub-maximal effort). Easy riding at 0.5·CP for `easy_s`
    seconds before, between and after the efforts. Without noise the mean-maximal power of
    duration t is exactly P(t): any other t-second window holds easy riding (below CP) or part
    of a longer effort (at lower power).
    """
    shortfall = shortfall or {}
    efforts = []
    for duration in durations_s:
        if pmax_w is None:
            power = cp_w + w_prime_j / duration
        else:
            power = cp_w + w_prime_j / (duration + w_prime_j / (pmax_w - cp_w))
        efforts.append(np.full(duration, power * (1.0 - shortfall.get(duration, 0.0))))
    easy = np.full(easy_s, 0.5 * cp_w)
    rides = []
    for first in range(0, len(efforts), efforts_per_ride):
        blocks = [easy]
        for effort in efforts[first : first + efforts_per_ride]:
            blocks += [effort, easy]
        rides.append(_recorded(np.concatenate(blocks), noise_w, seed + first)[1])
    return rides


def _recorded(power_w: np.ndarray, noise_w: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    if noise_w:
        power_w = np.clip(power_w + rng.normal(0.0, noise_w, power_w.size), 0.0, None)
    return np.arange(power_w.size, dtype=float), power_w
