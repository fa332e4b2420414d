"""CP and W' from the power-duration curve of ordinary rides (the paper's Eq. 1).

The mean-maximal power MMP(t) is the highest mean power over any t consecutive seconds. If the
rides hold maximal efforts of several durations, MMP follows the 2-parameter model

    P(t) = CP + W'/t                                                        (Eq. 1)

(the paper writes AWC for W'), fitted as the linear work-time relation work(t) = P(t)·t =
CP·t + W' on 2–20 min: below ~2 min Eq. (1) runs off to infinity and overestimates what a rider
can hold, beyond ~20 min efforts become limited by other things than W'. Morton's (1996)
3-parameter model adds a finite power at t = 0,

    P(t) = CP + W'/(t + W'/(Pmax − CP)),

and is fitted by least squares on 1–20 min: the extra parameter bends the curve for the short
durations that the 2-parameter model cannot follow, while sprints under a minute are limited by
neuromuscular power and technique rather than by W' and would pull Pmax around; Pmax is then an
extrapolation, not the rider's sprint peak.

The curve gives CP and W' only; alpha of the maximum-power model P = alpha·w + CP (Eq. 5) needs
the fade of a 3-minute all-out test and cannot come from a power curve.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from pacinglab.errors import InputError

DEFAULT_DURATIONS_S = (
    1, 2, 3, 5, 10, 15, 20, 30, 45, 60, 90, 120, 150, 180, 240, 300, 360, 420, 480, 600, 720,
    900, 1200, 1800, 2400, 3600,
)  # fmt: skip
"""Durations (s) of the mean-maximal power curve unless others are asked for."""

TWO_PARAMETER_RANGE_S = (120, 1200)
THREE_PARAMETER_RANGE_S = (60, 1200)
"""Durations used by each model (inclusive), as justified in the module docstring."""

TAU_MIN_S = 1e-6
"""W'/(Pmax − CP) below this (s) means no finite Pmax: the 2-parameter model."""

SUBMAXIMAL_FRACTION = 0.03
"""A duration whose best power is 3 % or more below the fitted curve looks sub-maximal."""

ALPHA_NOTE = (
    "alpha of the maximum-power model P = alpha·w + CP (Eq. 5) needs a 3-minute all-out test; "
    "a power curve gives CP and W' only"
)


@dataclass(frozen=True)
class TwoParameterFit:
    """P = CP + W'/t (Eq. 1), least squares on work = CP·t + W'. SEs are NaN for 2 durations."""

    cp_w: float
    w_prime_j: float
    cp_se_w: float
    w_prime_se_j: float
    durations_s: tuple[int, ...]
    rms_error_w: float


@dataclass(frozen=True)
class ThreeParameterFit:
    """Morton's P = CP + W'/(t + W'/(Pmax − CP)), least squares on power."""

    cp_w: float
    w_prime_j: float
    pmax_w: float
    cp_se_w: float
    w_prime_se_j: float
    pmax_se_w: float
    durations_s: tuple[int, ...]
    rms_error_w: float


@dataclass(frozen=True)
class PowerCurveFit:
    """The mean-maximal power across rides (NaN where no ride is that long) and both models.

    A model is None when too few durations in its range have a mean-maximal power.
    """

    durations_s: tuple[int, ...]
    mmp_w: tuple[float, ...]
    two_parameter: TwoParameterFit | None
    three_parameter: ThreeParameterFit | None
    warnings: tuple[str, ...] = field(default_factory=tuple)
    notes: tuple[str, ...] = (ALPHA_NOTE,)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: NaN as None, tuples as lists."""
        return {
            "durations_s": list(self.durations_s),
            "mmp_w": [_json_number(v) for v in self.mmp_w],
            "two_parameter": _model_dict(self.two_parameter),
            "three_parameter": _model_dict(self.three_parameter),
            "warnings": list(self.warnings),
            "notes": list(self.notes),
        }

    def summary_lines(self) -> list[str]:
        """One line per model, for the command line."""
        lines = []
        if self.two_parameter is not None:
            m = self.two_parameter
            lines.append(
                f"2-parameter (Eq. 1, {m.durations_s[0]}–{m.durations_s[-1]} s): CP "
                f"{m.cp_w:.1f} ± {m.cp_se_w:.1f} W, W' {m.w_prime_j:.0f} ± {m.w_prime_se_j:.0f} "
                f"J, RMS error {m.rms_error_w:.1f} W"
            )
        if self.three_parameter is not None:
            m = self.three_parameter
            lines.append(
                f"3-parameter (Morton, {m.durations_s[0]}–{m.durations_s[-1]} s): CP "
                f"{m.cp_w:.1f} ± {m.cp_se_w:.1f} W, W' {m.w_prime_j:.0f} ± {m.w_prime_se_j:.0f} "
                f"J, Pmax {m.pmax_w:.0f} ± {m.pmax_se_w:.0f} W, RMS error {m.rms_error_w:.1f} W"
            )
        return lines + list(self.notes)


def mean_maximal_power(power_w: np.ndarray, durations_s: Sequence[int]) -> np.ndarray:
    """Highest mean power over any `d` consecutive 1 Hz samples, for each d in `durations_s`.

    MMP(d) = max_i (S[i + d] − S[i]) / d with S the cumulative sum (S[0] = 0); NaN where the
    ride is shorter than d.
    """
    power_w = np.asarray(power_w, dtype=float)
    durations = _validated_durations(durations_s)
    if power_w.ndim != 1 or not np.all(np.isfinite(power_w)):
        raise InputError("power must be a 1-D array of 1 Hz samples without NaN (use power_1hz)")
    cumulative = np.concatenate(([0.0], np.cumsum(power_w)))
    result = np.full(durations.size, np.nan)
    for i, d in enumerate(durations):
        if d <= power_w.size:
            result[i] = float(np.max(cumulative[d:] - cumulative[:-d])) / d
    return result


def fit_power_curve(
    rides: Sequence[np.ndarray], durations_s: Sequence[int] | None = None
) -> PowerCurveFit:
    """Mean-maximal power across `rides` (1 Hz power arrays) and the 2- and 3-parameter fits.

    Each model uses the durations of `durations_s` (default `DEFAULT_DURATIONS_S`) inside its
    range (2–20 min for Eq. 1, 1–20 min for Morton's model) that some ride is long enough for.
    The fits assume those best powers are maximal efforts; MMP points of durations nobody rode
    all-out lie below the curve and are reported as looking sub-maximal.
    """
    if len(rides) == 0:
        raise InputError("no rides given; a power curve needs at least one ride with power")
    durations = np.unique(
        _validated_durations(DEFAULT_DURATIONS_S if durations_s is None else durations_s)
    )
    curves = [mean_maximal_power(ride, durations) for ride in rides]
    if all(np.asarray(ride).size == 0 for ride in rides):
        raise InputError("the rides hold no power samples; a power curve needs at least one")
    stacked = np.vstack(curves)
    mmp_w = np.full(durations.size, np.nan)
    ridden = ~np.all(np.isnan(stacked), axis=0)
    mmp_w[ridden] = np.nanmax(stacked[:, ridden], axis=0)

    warnings: list[str] = []
    two = _fit_two_parameter(durations, mmp_w, warnings)
    three = _fit_three_parameter(durations, mmp_w, warnings)
    for model in (two, three):
        if model is not None:
            check_submaximal(model, durations, mmp_w, warnings)
    return PowerCurveFit(
        durations_s=tuple(int(d) for d in durations),
        mmp_w=tuple(float(v) for v in mmp_w),
        two_parameter=two,
        three_parameter=three,
        warnings=tuple(dict.fromkeys(warnings)),
    )


def _validated_durations(durations_s: Sequence[int]) -> np.ndarray:
    durations = np.asarray(durations_s)
    if durations.ndim != 1 or durations.size == 0:
        raise InputError("durations must be a non-empty list of whole seconds")
    if not np.all(durations == np.round(durations)) or np.any(durations < 1):
        raise InputError(f"durations must be whole seconds of at least 1 s (got {durations_s})")
    return durations.astype(np.int64)


def _usable(durations: np.ndarray, mmp_w: np.ndarray, bounds: tuple[int, int]) -> np.ndarray:
    return (durations >= bounds[0]) & (durations <= bounds[1]) & np.isfinite(mmp_w)


def _fit_two_parameter(
    durations: np.ndarray, mmp_w: np.ndarray, warnings: list[str]
) -> TwoParameterFit | None:
    """OLS of work = CP·t + W' (Eq. 1 times t); SEs from s²(XᵀX)⁻¹ with s² = SSR/(n − 2)."""
    use = _usable(durations, mmp_w, TWO_PARAMETER_RANGE_S)
    lo, hi = TWO_PARAMETER_RANGE_S
    n = int(np.count_nonzero(use))
    if n < 3:
        warnings.append(
            f"only {n} duration(s) between {lo} and {hi} s have a best power; the 2-parameter "
            "model needs 3 or more to be checked (2 fix it exactly, without error estimate): "
            "add maximal efforts of other lengths"
        )
        if n < 2:
            return None
    t = durations[use].astype(float)
    work_j = mmp_w[use] * t
    design = np.column_stack([t, np.ones_like(t)])
    coefficients, *_ = np.linalg.lstsq(design, work_j, rcond=None)
    cp_w, w_prime_j = (float(c) for c in coefficients)
    if n > 2:
        r = work_j - design @ coefficients
        covariance = float(r @ r) / (n - 2) * np.linalg.inv(design.T @ design)
        cp_se_w, w_prime_se_j = (math.sqrt(v) for v in np.diag(covariance))
    else:
        cp_se_w = w_prime_se_j = math.nan
    predicted_w = cp_w + w_prime_j / t
    return TwoParameterFit(
        cp_w=cp_w,
        w_prime_j=w_prime_j,
        cp_se_w=cp_se_w,
        w_prime_se_j=w_prime_se_j,
        durations_s=tuple(int(d) for d in durations[use]),
        rms_error_w=float(np.sqrt(np.mean((mmp_w[use] - predicted_w) ** 2))),
    )


def _fit_three_parameter(
    durations: np.ndarray, mmp_w: np.ndarray, warnings: list[str]
) -> ThreeParameterFit | None:
    """Least squares of P = CP + W'/(t + tau) on power, tau = W'/(Pmax − CP) ≥ 0.

    For fixed tau the model is linear in CP and W'; tau is started from the best of a grid and
    all three are then refined together. SEs from the Jacobian, Pmax's by the delta method.
    """
    use = _usable(durations, mmp_w, THREE_PARAMETER_RANGE_S)
    lo, hi = THREE_PARAMETER_RANGE_S
    n = int(np.count_nonzero(use))
    if n < 4:
        warnings.append(
            f"only {n} duration(s) between {lo} and {hi} s have a best power; the 3-parameter "
            "model needs 4 or more: add maximal efforts of other lengths"
        )
        return None
    t = durations[use].astype(float)
    power_w = mmp_w[use]

    def linear_fit(tau: float) -> tuple[np.ndarray, float]:
        design = np.column_stack([np.ones_like(t), 1.0 / (t + tau)])
        coefficients, *_ = np.linalg.lstsq(design, power_w, rcond=None)
        r = design @ coefficients - power_w
        return coefficients, float(r @ r)

    grid_s = np.concatenate(([0.0], np.geomspace(0.1, 1000.0, 200)))
    tau0 = min(grid_s, key=lambda tau: linear_fit(tau)[1])
    (cp0, w0), _ = linear_fit(tau0)

    def residuals(x: np.ndarray) -> np.ndarray:
        return x[0] + x[1] / (t + x[2]) - power_w

    def jacobian(x: np.ndarray) -> np.ndarray:
        return np.column_stack([np.ones_like(t), 1.0 / (t + x[2]), -x[1] / (t + x[2]) ** 2])

    result = least_squares(
        residuals,
        [cp0, w0, tau0],
        jac=jacobian,
        bounds=([-np.inf, -np.inf, 0.0], [np.inf, np.inf, np.inf]),
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
    )
    cp_w, w_prime_j, tau_s = (float(v) for v in result.x)
    r = result.fun
    rms_w = float(np.sqrt(np.mean(r**2)))
    j = jacobian(result.x)
    covariance = float(r @ r) / (n - 3) * np.linalg.pinv(j.T @ j)
    if tau_s > TAU_MIN_S:
        pmax_w = cp_w + w_prime_j / tau_s
        gradient = np.array([1.0, 1.0 / tau_s, -w_prime_j / tau_s**2])
        pmax_se_w = math.sqrt(max(float(gradient @ covariance @ gradient), 0.0))
    else:
        pmax_w = pmax_se_w = math.inf
        warnings.append(
            "the 3-parameter fit found no finite Pmax (the efforts follow the 2-parameter "
            "model): add maximal efforts of 1–2 min"
        )
    return ThreeParameterFit(
        cp_w=cp_w,
        w_prime_j=w_prime_j,
        pmax_w=pmax_w,
        cp_se_w=math.sqrt(max(covariance[0, 0], 0.0)),
        w_prime_se_j=math.sqrt(max(covariance[1, 1], 0.0)),
        pmax_se_w=pmax_se_w,
        durations_s=tuple(int(d) for d in durations[use]),
        rms_error_w=rms_w,
    )


def check_submaximal(
    model: TwoParameterFit | ThreeParameterFit,
    durations: np.ndarray,
    mmp_w: np.ndarray,
    warnings: list[str],
) -> None:
    """Add to `warnings` why the best powers `mmp_w` (at `durations`) look sub-maximal for
    `model`: a CP or W' of 0 or below, or a best power `SUBMAXIMAL_FRACTION` or more below
    the model's curve."""
    if model.w_prime_j <= 0 or model.cp_w <= 0:
        warnings.append(
            f"the fit gives CP {model.cp_w:.0f} W and W' {model.w_prime_j:.0f} J: the best "
            "powers do not fall with duration as maximal efforts do; they look sub-maximal"
        )
        return
    t = np.asarray(model.durations_s, dtype=float)
    if isinstance(model, ThreeParameterFit) and math.isfinite(model.pmax_w):
        tau_s = model.w_prime_j / (model.pmax_w - model.cp_w)
    else:
        tau_s = 0.0
    predicted_w = model.cp_w + model.w_prime_j / (t + tau_s)
    measured_w = mmp_w[np.isin(durations, model.durations_s)]
    for d, measured, predicted in zip(t, measured_w, predicted_w, strict=True):
        shortfall = 1.0 - measured / predicted
        if shortfall >= SUBMAXIMAL_FRACTION:
            warnings.append(
                f"the best {int(d)} s ({measured:.0f} W) is {100 * shortfall:.0f} % below the "
                f"curve ({predicted:.0f} W): it looks sub-maximal, and CP and W' are only as good "
                "as the hardest efforts"
            )


def _json_number(value: float) -> float | None:
    return None if math.isnan(value) else value


def _model_dict(model: TwoParameterFit | ThreeParameterFit | None) -> dict[str, object] | None:
    if model is None:
        return None
    document: dict[str, object] = {}
    for name in model.__dataclass_fields__:
        value = getattr(model, name)
        if isinstance(value, tuple):
            value = list(value)
        elif isinstance(value, float) and not math.isfinite(value):
            value = None
        document[name] = value
    return document
