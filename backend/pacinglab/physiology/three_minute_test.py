"""CP, AWC and alpha from a 3-minute all-out test (3MT; the paper's Section II-C, III and IV).

The athlete sprints from the first second and keeps pedalling as hard as possible for 180 s.
The paper reads the test this way (the "naive" values here):

    CP  = mean power of the last 30 s                                        (Section II-C)
    AWC = ∫_0^180 (P − CP) dt                                                (Fig. 2)
    w(t) = AWC − ∫_0^t (P − CP) dt                                           (Eq. 3)
    P = alpha·w + CP, fitted on the seconds from the peak on                 (Eq. 5)

Table II lists the results for six subjects, e.g. Sub 14: CP 242 W, AWC 7841 J, alpha
0.0441 1/s.

If the athlete really is at maximum power, Eq. (3) and Eq. (5) together say dw/dt = −alpha·w,
so from the first second at maximum power t1 on

    w(t) = w1·exp(−alpha (t − t1)),      P(t) = CP + alpha·w1·exp(−alpha (t − t1)).

The tank empties exponentially and is never quite empty: with Sub 16's alpha = 0.0248 1/s the
power over the last 30 s still averages about 4 W above CP, so the paper's CP is 4 W too high
and its AWC 9 % too low. The corrected fit (`cp_w`, `awc_j`, `alpha_per_s`) fits that
exponential to the seconds [t1, end) by nonlinear least squares. A 1 Hz sample is the mean power
over its second, so the model of sample k = 0, 1, ... after t1 is

    P_k = CP + A·exp(−alpha·k),      A = w1·(1 − exp(−alpha))

(the mean of alpha·w over one second, exact for 1 Hz data), and

    AWC = Σ_{onset ≤ k < t1, P_k > CP} (P_k − CP) + A / (1 − exp(−alpha)),

the first term being what the ramp-up before the peak spent (the paper's "2 to 3 seconds";
seconds below CP leave a full tank full). Equivalently, the instantaneous excess at t1 is
alpha·w1 and w1 = (P(t1) − CP)/alpha.

Eq. (3) + Eq. (5) also give a linear form, P_k = c0 + c1·k + c2·E_k with E_k the work done in
[t1, t1 + k), c2 = −(1 − exp(−alpha)), c1 = (1 − exp(−alpha))·CP. It is exact for noiseless
data and needs no starting guess, so it supplies the starting point; it is not the estimate,
because E_k accumulates the noise of every earlier second (an error-in-variables regression
whose standard errors would be wrong). Nonlinear least squares on P is the maximum-likelihood
fit for independent noise on each second, and its Jacobian gives the standard errors.

Precision: for white noise of sigma W per second, the standard errors scale with sigma; the
AWC error is dominated by the CP error times the 180 s (≈ 0.11–0.17 W and 13–29 J per watt of
noise for the six Table II subjects, see tests/support/synthetic.py for the table).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from pacinglab.errors import InputError
from pacinglab.ranges import RANGES, range_text

TEST_DURATION_S = 180
"""A 3MT lasts 3 minutes."""

MIN_EFFORT_S = 120
"""Shortest effort that is still fitted (with a warning): the fit needs the fade towards CP."""

LAST_SECONDS_FOR_CP_S = 30
"""The paper's CP is the mean power of the last 30 s."""

PEAK_SEARCH_BEFORE_S = 30
"""The peak is looked for from 30 s before the hardest 180 s to their end."""

RISE_LEVEL_FRACTION = 0.15
"""The sprint starts at the first second above baseline + 15 % of the rise to the peak."""

MAX_POWER_RESIDUALS = 3.0
"""Seconds before the highest one within 3 RMS residuals of the fitted fade are at maximum."""

COLLAPSE_FRACTION = 0.6
"""The effort ends when power drops below 60 % of the mean of the 30 s before."""

COLLAPSE_WINDOW_S = 5
"""... judged on the mean of 5 s, so that a single dropout second does not end it."""

MIN_FADE_W = 5.0
MIN_FADE_FRACTION = 0.02
"""An all-out test fades: first 30 s at least max(5 W, 2 % of the last 30 s) above the last."""

MIN_RISE_W = 5.0
"""Hardest 180 s whose last 30 s exceed the first 30 s by this much: power rises (ramp/step)."""

CLIMB_FRACTIONS = (0.8, 0.97)
"""The 3 min before a flat hardest 3 min averaging 80–97 % of it: power climbed in steps."""

PACED_START_S = 10
"""Peak power later than 10 s after the start means the athlete paced the start."""

RAMP_UP_S = 3
"""Seconds after the start ignored when judging a paced start (the paper's 2 to 3 s)."""

SHORT_TEST_S = 175
"""An effort more than 5 s short of 180 s is reported as a short test (onset and end are
found to a second or two)."""

TANK_LEFT_FRACTION = 0.03
"""Energy left at the end above 3 % of AWC: the tank was not empty."""

NAIVE_CP_BIAS_W = 2.0
"""The last 30 s averaging 2 W or more above the fitted CP biases the paper's CP noticeably."""

RISING_END_T = 3.0
RISING_END_W = 5.0
"""A slope over the last 30 s with t-statistic above 3 and a rise of at least 5 W."""

MAX_RESIDUAL_FRACTION_OF_CP = 0.08
"""Fit quality: an RMS residual above 8 % of CP means the power does not follow the fade of
Eq. (3) + Eq. (5). Generated 3MTs of the Table II subjects stay at or below 2.6 % with 5 W of
noise per second and 5.2 % with 10 W; the hardest 3 minutes of real rides sit at 12–16 %
(docs/calibration.md)."""

MAX_FADE_RATE_PER_S = 0.2
"""A fade faster than 0.2 1/s (time constant under 5 s) is a sprint followed by steady riding,
not the 3MT's fade; Table II's alphas are 0.025–0.046 1/s (time constants of 22–40 s)."""

MAX_TANK_LEFT_FRACTION = 0.2
"""A fitted model that leaves more than 20 % of AWC at the end has not reached its plateau
within the test (Table II's subjects leave at most 1.3 %, Sub 16)."""


@dataclass(frozen=True)
class ThreeMinuteTestFit:
    """The fit of one 3MT. Powers in W, energies in J, alpha in 1/s, times in the file's seconds.

    `cp_w`, `awc_j`, `alpha_per_s` are the corrected fit (exponential fade of Eq. 3 + Eq. 5);
    `*_naive_*` the paper's reading (last-30-s mean, area above it, linear fit of Eq. 5). The
    effort covers the seconds [effort_start_s, effort_end_s); the exponential is fitted from
    `alpha_fit_start_s` (the peak) to the end. `*_se_*` are standard errors from the fit's
    Jacobian; `residual_w` is the RMS residual of the fit and `r_squared` its R².
    `tank_left_j` is what the fitted model leaves in the tank at the end of the effort.
    """

    cp_w: float
    awc_j: float
    alpha_per_s: float
    cp_se_w: float
    awc_se_j: float
    alpha_se_per_s: float
    cp_naive_w: float
    awc_naive_j: float
    alpha_naive_per_s: float
    r_squared: float
    residual_w: float
    effort_start_s: float
    effort_end_s: float
    effort_duration_s: int
    alpha_fit_start_s: float
    peak_power_w: float
    tank_left_j: float
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready fields; `warnings` as a list of sentences."""
        document: dict[str, object] = {
            name: getattr(self, name) for name in self.__dataclass_fields__ if name != "warnings"
        }
        document["warnings"] = list(self.warnings)
        return document


@dataclass(frozen=True)
class Effort:
    """Where the all-out effort is in a 1 Hz recording (`find_effort`), as second indices: the
    start of the hardest 180 s, the onset of the sharp rise, the first second at maximum
    power, and the end. One stage of `fit_three_minute_test`, public to be tested alone."""

    hardest: int
    onset: int
    peak: int
    end: int


def fit_three_minute_test(time_s: np.ndarray, power_w: np.ndarray) -> ThreeMinuteTestFit:
    """Find the 3MT in a 1 Hz recording and fit CP, AWC and alpha (Eq. 3, Eq. 5).

    `time_s` = 0, 1, 2, ... and `power_w` as from `pacinglab.io.series.power_1hz` (pauses 0 W).
    The recording may hold a warm-up and a cool-down or be trimmed to the effort. Raises
    `InputError` when the file holds no 3MT: too short, no power, a ramp or step test, a ride
    without an all-out effort, an effort shorter than 120 s, or a fit that does not describe a
    3MT (`three_minute_test_refusals`, every failed check named).
    """
    time_s, power_w = _validated(time_s, power_w)
    effort = find_effort(power_w)
    p = power_w
    duration_s = effort.end - effort.onset

    first_30_w = float(np.mean(p[effort.onset : effort.onset + LAST_SECONDS_FOR_CP_S]))
    last_30_w = float(np.mean(p[effort.end - LAST_SECONDS_FOR_CP_S : effort.end]))
    if first_30_w - last_30_w < max(MIN_FADE_W, MIN_FADE_FRACTION * last_30_w):
        raise InputError(no_fade_message(p, effort, first_30_w, last_30_w))
    if duration_s < MIN_EFFORT_S:
        raise InputError(
            f"3MT file has {duration_s} s of all-out effort; a 3-minute all-out test needs at "
            f"least {MIN_EFFORT_S} s (power collapsed at {time_s[effort.end]:.0f} s)"
        )

    fade = fit_fade(p[effort.peak : effort.end])
    first_max = first_second_at_max(p, effort, fade)
    if first_max < effort.peak:
        effort = replace(effort, peak=first_max)
        fade = fit_fade(p[effort.peak : effort.end])
    naive = naive_fit(p[effort.onset : effort.end], effort.peak - effort.onset)
    ramp_w = p[effort.onset : effort.peak]
    above = ramp_w > fade.cp_w
    ramp_excess_j = float(np.sum(ramp_w[above] - fade.cp_w))
    decay = -math.expm1(-fade.alpha_per_s)  # 1 − exp(−alpha)
    w1_j = fade.amplitude_w / decay
    awc_j = ramp_excess_j + w1_j

    gradient = np.array(
        [-float(np.count_nonzero(above)), 1.0 / decay, -w1_j * (1.0 - decay) / decay]
    )
    awc_var = float(gradient @ fade.covariance @ gradient) + np.count_nonzero(above) * fade.var_w2
    fit_s = effort.end - effort.peak
    tank_left_j = w1_j * math.exp(-fade.alpha_per_s * fit_s)

    fit = ThreeMinuteTestFit(
        cp_w=fade.cp_w,
        awc_j=awc_j,
        alpha_per_s=fade.alpha_per_s,
        cp_se_w=math.sqrt(fade.covariance[0, 0]),
        awc_se_j=math.sqrt(awc_var),
        alpha_se_per_s=math.sqrt(fade.covariance[2, 2]),
        cp_naive_w=naive[0],
        awc_naive_j=naive[1],
        alpha_naive_per_s=naive[2],
        r_squared=fade.r_squared,
        residual_w=fade.residual_w,
        effort_start_s=float(time_s[effort.onset]),
        effort_end_s=float(time_s[effort.end - 1] + 1.0),
        effort_duration_s=duration_s,
        alpha_fit_start_s=float(time_s[effort.peak]),
        peak_power_w=float(np.max(p[effort.onset : effort.end])),
        tank_left_j=tank_left_j,
    )
    refusals = three_minute_test_refusals(fit)
    if refusals:
        raise InputError(
            "this is not a 3-minute all-out test, so nothing was fitted: "
            + "; ".join(refusals)
            + ". A 3MT is one all-out effort of 180 s whose power fades from a sprint to a "
            "plateau at CP"
        )
    warnings = fit_warnings(p, effort, fit, fade)
    return replace(fit, warnings=tuple(warnings))


@dataclass(frozen=True)
class EnergyPowerPoints:
    """The paper's Fig. 5 for one 3MT: each second of the fade from the peak on, its energy
    left `w_j` (mid-second, J) and its power `power_w` (W), beside the fitted line of Eq. (5),
    P = alpha·w + CP, drawn through `line_w_j` and `line_power_w`."""

    w_j: np.ndarray
    power_w: np.ndarray
    line_w_j: np.ndarray
    line_power_w: np.ndarray

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready lists."""
        return {name: getattr(self, name).tolist() for name in self.__dataclass_fields__}


def energy_power_points(
    time_s: np.ndarray, power_w: np.ndarray, fit: ThreeMinuteTestFit
) -> EnergyPowerPoints:
    """Energy left against power over the fitted fade of a 3MT (Eq. 3 and Eq. 5, Fig. 5).

    `time_s` and `power_w` are the 1 Hz recording `fit` was fitted to. The tank at the peak is
    AWC less what the ramp-up spent above CP (seconds below CP leave a full tank full, as in
    the fit), then w_k = w_peak − Σ_{j<k} (P_j − CP) (Eq. 3); each second's power is the mean
    over the second, so it is set against the energy left at the middle of the second,
    w_k − (P_k − CP)/2. The fitted line runs from an empty tank (P = CP) to a full one.
    """
    t = np.asarray(time_s, dtype=np.float64)
    p = np.asarray(power_w, dtype=np.float64)
    onset = int(np.searchsorted(t, fit.effort_start_s))
    peak = int(np.searchsorted(t, fit.alpha_fit_start_s))
    end = int(np.searchsorted(t, fit.effort_end_s - 1.0)) + 1
    ramp_w = p[onset:peak]
    w_peak_j = fit.awc_j - float(np.sum(np.clip(ramp_w - fit.cp_w, 0.0, None)))
    excess_w = p[peak:end] - fit.cp_w
    w_start_j = w_peak_j - np.concatenate(([0.0], np.cumsum(excess_w)[:-1]))
    line_w_j = np.array([0.0, fit.awc_j])
    return EnergyPowerPoints(
        w_j=w_start_j - excess_w / 2.0,
        power_w=p[peak:end].copy(),
        line_w_j=line_w_j,
        line_power_w=fit.cp_w + fit.alpha_per_s * line_w_j,
    )


def three_minute_test_refusals(fit: ThreeMinuteTestFit) -> tuple[str, ...]:
    """Why a fit does not describe a 3MT, one sentence per failed check; empty when it does.

    The checks (thresholds and their reasons in docs/calibration.md):

    - the paper's AWC, the area above the last-30-s mean (Fig. 2), is positive: the effort
      ends at its lowest power;
    - the fit is good: RMS residual ≤ `MAX_RESIDUAL_FRACTION_OF_CP` of CP;
    - the power fades over seconds, not at once: alpha ≤ `MAX_FADE_RATE_PER_S`;
    - the fade reaches its plateau: the model leaves ≤ `MAX_TANK_LEFT_FRACTION` of AWC;
    - CP, AWC and alpha lie inside the athlete ranges (`pacinglab.ranges.RANGES`).
    """
    reasons = []
    if fit.awc_naive_j <= 0:
        reasons.append(
            f"the paper's area above CP (Fig. 2) is {fit.awc_naive_j:.0f} J, not positive: the "
            f"last 30 s ({fit.cp_naive_w:.0f} W) are not the plateau the effort fades to"
        )
    residual_fraction = fit.residual_w / fit.cp_w if fit.cp_w > 0 else math.inf
    if residual_fraction > MAX_RESIDUAL_FRACTION_OF_CP:
        reasons.append(
            f"the power does not follow the fade of Eq. (5): the fit's residual is "
            f"{fit.residual_w:.0f} W RMS, {100 * residual_fraction:.0f} % of CP (a 3MT stays "
            f"within {100 * MAX_RESIDUAL_FRACTION_OF_CP:.0f} %)"
        )
    if fit.alpha_per_s > MAX_FADE_RATE_PER_S:
        reasons.append(
            f"the power falls to its plateau within {1 / fit.alpha_per_s:.0f} s of the peak "
            f"(alpha {fit.alpha_per_s:.3f} 1/s): that is a sprint, not the fade of a 3MT, "
            f"which takes {1 / MAX_FADE_RATE_PER_S:.0f} s or more"
        )
    if fit.awc_j > 0 and fit.tank_left_j > MAX_TANK_LEFT_FRACTION * fit.awc_j:
        reasons.append(
            f"the power has not reached a plateau by the end: the fitted fade leaves "
            f"{100 * fit.tank_left_j / fit.awc_j:.0f} % of AWC (a 3MT leaves under "
            f"{100 * MAX_TANK_LEFT_FRACTION:.0f} %)"
        )
    fitted = (
        ("cp_w", fit.cp_w, ".1f"),
        ("awc_j", fit.awc_j, ".0f"),
        ("alpha_per_s", fit.alpha_per_s, ".4f"),
    )
    for name, value, spec in fitted:
        low, high, unit = RANGES[name]
        if not low <= value <= high:
            reasons.append(
                f"the fitted {name} = {value:{spec}} {unit} lies outside the athlete range "
                f"{range_text(name)}"
            )
    return tuple(reasons)


def first_second_at_max(p: np.ndarray, effort: Effort, fade: Fade) -> int:
    """Earliest second from which power stays within 3 RMS residuals of the fitted fade.

    The highest second can come a few seconds after the first second at maximum power when the
    fade is slow and the power noisy (Sub 9 fades 1.3 W/s); the seconds between are at maximum
    power too and belong to the fit of Eq. (5).
    """
    first = effort.peak
    while first > effort.onset:
        k = first - 1 - effort.peak
        model_w = fade.cp_w + fade.amplitude_w * math.exp(-fade.alpha_per_s * k)
        if p[first - 1] < model_w - MAX_POWER_RESIDUALS * fade.residual_w:
            break
        first -= 1
    return first


def _validated(time_s: np.ndarray, power_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    time_s = np.asarray(time_s, dtype=float)
    power_w = np.asarray(power_w, dtype=float)
    if time_s.ndim != 1 or time_s.shape != power_w.shape:
        raise InputError(
            f"3MT time and power must be 1-D arrays of one length (got {time_s.shape} and "
            f"{power_w.shape}); resample the file with power_1hz"
        )
    if power_w.size < MIN_EFFORT_S:
        raise InputError(
            f"3MT file has {power_w.size} s of power; a 3-minute all-out test needs at least "
            f"{MIN_EFFORT_S} s"
        )
    if not np.all(np.isfinite(power_w)) or np.any(power_w < 0):
        raise InputError(
            "3MT power has missing or negative samples; resample the file with power_1hz "
            "(it counts missing seconds as 0 W)"
        )
    if not np.allclose(np.diff(time_s), 1.0):
        raise InputError("3MT power must be sampled at 1 Hz; resample the file with power_1hz")
    if not np.any(power_w > 0):
        raise InputError("3MT file has no power above 0 W; check that the power meter recorded")
    return time_s, power_w


def find_effort(p: np.ndarray) -> Effort:
    """Onset (start of the sharp rise), peak (first second at maximum power) and end."""
    n = p.size
    window = min(TEST_DURATION_S, n)
    cumulative = np.concatenate(([0.0], np.cumsum(p)))
    window_means = (cumulative[window:] - cumulative[:-window]) / window
    hardest = int(np.argmax(window_means))

    first_30_w = float(np.mean(p[hardest : hardest + LAST_SECONDS_FOR_CP_S]))
    last_30_w = float(np.mean(p[hardest + window - LAST_SECONDS_FOR_CP_S : hardest + window]))
    peak_10s = hardest + int(
        np.argmax(np.convolve(p[hardest : hardest + window], np.ones(10), "valid"))
    )
    if last_30_w > first_30_w + MIN_RISE_W and peak_10s >= hardest + window // 2:
        raise InputError(
            f"power rises through the hardest {window} s (first 30 s {first_30_w:.0f} W, last "
            f"30 s {last_30_w:.0f} W): this looks like a ramp or step test, not a 3-minute "
            "all-out test"
        )

    lo = max(0, hardest - PEAK_SEARCH_BEFORE_S)
    peak = lo + int(np.argmax(p[lo : hardest + window]))
    before = p[max(0, peak - 4 * PEAK_SEARCH_BEFORE_S) : peak]
    floor_w = float(np.percentile(before, 25)) if before.size else float(p[peak])
    mid_w = 0.5 * (p[peak] + floor_w)
    crossing = peak
    while crossing > 0 and p[crossing - 1] >= mid_w:
        crossing -= 1
    if crossing < 3:
        onset = 0  # the file starts inside the rise: it starts with the sprint
    else:
        rise_level_w = floor_w + RISE_LEVEL_FRACTION * (p[peak] - floor_w)
        onset = crossing
        while onset > 0 and p[onset - 1] > rise_level_w:
            onset -= 1

    end = min(n, onset + TEST_DURATION_S)
    for second in range(onset + LAST_SECONDS_FOR_CP_S, end):
        reference_w = float(np.mean(p[second - LAST_SECONDS_FOR_CP_S : second]))
        ahead = p[second : second + COLLAPSE_WINDOW_S]
        if np.mean(ahead) < COLLAPSE_FRACTION * reference_w:
            below = np.flatnonzero(ahead < COLLAPSE_FRACTION * reference_w)
            end = second + int(below[0])
            break
    return Effort(hardest=hardest, onset=onset, peak=peak, end=end)


def no_fade_message(p: np.ndarray, effort: Effort, first_30_w: float, last_30_w: float) -> str:
    """Why a recording whose hardest 3 minutes do not fade is not a 3MT, in words: power that
    climbs to them (a ramp or step test), or no all-out effort at all."""
    effort_w = float(np.mean(p[effort.hardest : effort.hardest + TEST_DURATION_S]))
    previous = p[max(0, effort.hardest - TEST_DURATION_S) : effort.hardest]
    if previous.size >= TEST_DURATION_S // 2:
        previous_w = float(np.mean(previous))
        if CLIMB_FRACTIONS[0] * effort_w <= previous_w <= CLIMB_FRACTIONS[1] * effort_w:
            return (
                f"power climbs to the hardest 3 minutes (the 3 min before average "
                f"{previous_w:.0f} W, the hardest 3 min {effort_w:.0f} W) and does not fade "
                f"within them (first 30 s {first_30_w:.0f} W, last 30 s {last_30_w:.0f} W): this "
                "looks like a ramp or step test, not a 3-minute all-out test"
            )
    return (
        f"no all-out effort found: the hardest 3 minutes do not fade (first 30 s "
        f"{first_30_w:.0f} W, last 30 s {last_30_w:.0f} W); a 3-minute all-out test starts with "
        "a sprint and fades towards CP"
    )


def naive_fit(effort_w: np.ndarray, peak_offset: int) -> tuple[float, float, float]:
    """The paper's reading: CP = last-30-s mean, AWC = area above it, alpha from Eq. (5).

    w is taken at the middle of each second, w_k − (P_k − CP)/2, so that for a noiseless
    exponential fade with the true CP the slope of Eq. (5) is alpha to O(alpha³).
    """
    cp_w = float(np.mean(effort_w[-LAST_SECONDS_FOR_CP_S:]))
    excess_w = effort_w - cp_w
    awc_j = float(np.sum(excess_w))
    w_start_j = awc_j - np.concatenate(([0.0], np.cumsum(excess_w)[:-1]))
    w_mid_j = (w_start_j - 0.5 * excess_w)[peak_offset:]
    alpha = float(np.dot(w_mid_j, excess_w[peak_offset:]) / np.dot(w_mid_j, w_mid_j))
    return cp_w, awc_j, alpha


@dataclass(frozen=True)
class Fade:
    """The fitted fade P_k = CP + A·exp(−alpha·k) of the effort after its peak (`fit_fade`),
    with the parameters' covariance, the residual variance, R² and the residuals."""

    cp_w: float
    amplitude_w: float
    alpha_per_s: float
    covariance: np.ndarray
    var_w2: float
    r_squared: float
    residual_w: float
    residuals_w: np.ndarray


def fit_fade(fade_w: np.ndarray) -> Fade:
    """Least-squares fit of P_k = CP + A·exp(−alpha·k), k = 0 .. len − 1, with its covariance."""
    k = np.arange(fade_w.size, dtype=float)

    def residuals(x: np.ndarray) -> np.ndarray:
        return x[0] + x[1] * np.exp(-x[2] * k) - fade_w

    def jacobian(x: np.ndarray) -> np.ndarray:
        e = np.exp(-x[2] * k)
        return np.column_stack([np.ones_like(k), e, -x[1] * k * e])

    result = least_squares(
        residuals, linear_start(fade_w), jac=jacobian, method="lm", xtol=1e-12, ftol=1e-12
    )
    cp_w, amplitude_w, alpha = (float(v) for v in result.x)
    if not (alpha > 0 and amplitude_w > 0):
        raise InputError(
            "power does not fade from the peak the way an all-out effort does (the fitted "
            f"decay rate is {alpha:.4f} 1/s); check that the file holds a 3-minute all-out test"
        )
    r = result.fun
    ssr = float(r @ r)
    var_w2 = ssr / max(fade_w.size - 3, 1)
    j = jacobian(result.x)
    covariance = var_w2 * np.linalg.inv(j.T @ j)
    sst = float(np.sum((fade_w - fade_w.mean()) ** 2))
    return Fade(
        cp_w=cp_w,
        amplitude_w=amplitude_w,
        alpha_per_s=alpha,
        covariance=covariance,
        var_w2=var_w2,
        r_squared=1.0 - ssr / sst if sst > 0 else 1.0,
        residual_w=math.sqrt(ssr / fade_w.size),
        residuals_w=r,
    )


def linear_start(fade_w: np.ndarray) -> np.ndarray:
    """(CP, A, alpha) from the linear form P_k = c0 + c1·k + c2·E_k of Eq. (3) + Eq. (5)."""
    k = np.arange(fade_w.size, dtype=float)
    work_before_j = np.concatenate(([0.0], np.cumsum(fade_w)[:-1]))
    design = np.column_stack([np.ones_like(k), k, work_before_j])
    c0, c1, c2 = np.linalg.lstsq(design, fade_w, rcond=None)[0]
    decay = -c2
    if 0.0 < decay < 1.0:
        cp_w = c1 / decay
        return np.array([cp_w, c0 - cp_w, -math.log1p(-decay)])
    cp_w = float(np.mean(fade_w[-LAST_SECONDS_FOR_CP_S:]))
    return np.array([cp_w, max(fade_w[0] - cp_w, 1.0), 0.035])


def fit_warnings(p: np.ndarray, effort: Effort, fit: ThreeMinuteTestFit, fade: Fade) -> list[str]:
    """Sentences a coach can act on."""
    warnings = []
    peak_after_s = effort.peak - effort.onset
    if peak_after_s > PACED_START_S:
        paced = np.arange(effort.onset + RAMP_UP_S, effort.peak)
        # w at the start of each paced second, from w at the peak and the work done since
        w_peak_j = fade.amplitude_w / -math.expm1(-fade.alpha_per_s)
        spent_after_j = np.cumsum((p[paced] - fit.cp_w)[::-1])[::-1]
        available_w = fit.cp_w + (w_peak_j + spent_after_j) * -math.expm1(-fade.alpha_per_s)
        shortfall_w = float(np.mean(available_w - p[paced]))
        warnings.append(
            f"paced start: peak power came {peak_after_s} s after the start; before it the "
            f"athlete rode on average {shortfall_w:.0f} W below what the fitted model says was "
            "available. A 3-minute all-out test starts all-out from the first second"
        )

    if fit.effort_duration_s < SHORT_TEST_S:
        warnings.append(
            f"test shorter than 180 s: the effort ended after {fit.effort_duration_s} s; CP, AWC "
            "and alpha were fitted on what there is, and the last 30 s used for the paper's CP "
            "are not the last 30 s of a full test. Repeat the test for the full 3 minutes"
        )

    tail_w = p[effort.end - LAST_SECONDS_FOR_CP_S : effort.end]
    t = np.arange(tail_w.size, dtype=float) - (tail_w.size - 1) / 2
    slope_w_per_s = float(t @ (tail_w - tail_w.mean()) / (t @ t))
    residual = tail_w - tail_w.mean() - slope_w_per_s * t
    slope_se = math.sqrt(float(residual @ residual) / (tail_w.size - 2) / float(t @ t))
    rise_w = slope_w_per_s * (tail_w.size - 1)
    if rise_w >= RISING_END_W and (slope_se == 0 or slope_w_per_s / slope_se > RISING_END_T):
        warnings.append(
            f"power rising at the end: it climbs {rise_w:.0f} W over the last 30 s, so the "
            "athlete held something back and CP is overestimated while AWC is underestimated. "
            "Repeat the test all-out from the start"
        )

    k_tail = np.arange(effort.end - effort.peak, dtype=float)[-LAST_SECONDS_FOR_CP_S:]
    bias_w = fade.amplitude_w * float(np.mean(np.exp(-fade.alpha_per_s * k_tail)))
    if fit.tank_left_j > TANK_LEFT_FRACTION * fit.awc_j or bias_w >= NAIVE_CP_BIAS_W:
        warnings.append(
            f"tank not empty at the end: the fitted model leaves {fit.tank_left_j:.0f} J "
            f"({100 * fit.tank_left_j / fit.awc_j:.1f} % of AWC) and puts the last 30 s "
            f"{bias_w:.1f} W above CP, so the paper's CP (last-30-s mean, "
            f"{fit.cp_naive_w:.0f} W) is biased by {bias_w:.1f} W; use cp_w = {fit.cp_w:.0f} W"
        )
    return warnings


def stored_fit_refusals(stored_fit: dict[str, object]) -> tuple[str, ...]:
    """`three_minute_test_refusals` of a fit stored as `ThreeMinuteTestFit.to_dict()` (one
    analysed before the checks were stored with it, say); a fit missing a number is refused
    for that."""
    names = [name for name in ThreeMinuteTestFit.__dataclass_fields__ if name != "warnings"]
    missing = [name for name in names if not isinstance(stored_fit.get(name), int | float)]
    if missing:
        return (f"the stored fit has no {', '.join(missing)}",)
    return three_minute_test_refusals(
        ThreeMinuteTestFit(**{name: float(stored_fit[name]) for name in names})
    )
