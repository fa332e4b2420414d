"""W' balance: the anaerobic work capacity left at every second of a ride.

Four models of how W' (the paper's AWC, in J) is spent above critical power (CP) and rebuilt
below it, all on a 1 Hz elapsed-time series where `power_w[k]` is the mean power over second
`[k, k + 1)` (as `pacinglab.io.series.power_1hz` returns it, pauses at 0 W):

- ``paper``: the paper's Eq. (3)/(4) (Eq. (10) in Section V), linear expenditure and linear
  recovery at the fitted adjusted power.
- ``skiba-integral``: Skiba et al. (2012), the convolution integral with one time constant per ride.
- ``skiba-differential``: Skiba et al. (2015) / Froncioni & Clarke, exponential recovery towards W'.
- ``bartram``: Bartram et al. (2018), the integral model with the time constant refitted for
  elite cyclists.

Every model is integrated exactly for piecewise-constant power within each second, so the
result depends on the data only, not on a step size. The balance is not clipped at 0 J: a
negative value means the ride held more above CP than the model allows, which is worth
showing rather than hiding; `WPrimeBalance.time_below_zero_s` counts those seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

from pacinglab.errors import InputError
from pacinglab.physiology.energy import energy_rates_from_power_w
from pacinglab.text import clock_text

WBAL_MODELS: tuple[str, ...] = ("paper", "skiba-integral", "skiba-differential", "bartram")

OVERDRAWN_FRACTION_OF_AWC = 0.10
"""A balance below −10 % of AWC is more than the noise of a power meter and a fitted AWC
explain: the ride was harder than the profile allows, so the profile underrates the athlete."""


@dataclass(frozen=True)
class WPrimeBalance:
    """W' balance through a ride.

    `time_s` holds n + 1 instants 0, 1, ..., n for n seconds of power: `w_j[0]` is the full tank
    (AWC) at the start and `w_j[k + 1]` the balance at the end of second k. `tau_s` is the
    recovery time constant of the integral models (one per ride) and None for the others.
    `warnings` says when the balance falls below −10 % of AWC (`OVERDRAWN_FRACTION_OF_AWC`).
    """

    model: str
    cp_w: float
    awc_j: float
    time_s: np.ndarray
    w_j: np.ndarray
    min_w_j: float
    min_time_s: float
    time_below_zero_s: float
    tau_s: float | None = None
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        """JSON-ready form: arrays as lists, the minimum and when it happens."""
        return {
            "model": self.model,
            "cp_w": self.cp_w,
            "awc_j": self.awc_j,
            "time_s": self.time_s.tolist(),
            "w_j": self.w_j.tolist(),
            "min_w_j": self.min_w_j,
            "min_time_s": self.min_time_s,
            "time_below_zero_s": self.time_below_zero_s,
            "tau_s": self.tau_s,
            "warnings": list(self.warnings),
        }


def skiba_tau_s(d_cp_w: float) -> float:
    """Skiba et al. (2012) recovery time constant: tau = 546·e^(−0.01·D_CP) + 316 (s)."""
    return 546.0 * math.exp(-0.01 * d_cp_w) + 316.0


def bartram_tau_s(d_cp_w: float) -> float:
    """Bartram et al. (2018) time constant for elite cyclists: tau = 2287.2·D_CP^(−0.688) (s).

    Infinite when D_CP is 0 (no recovery at all).
    """
    return math.inf if d_cp_w <= 0.0 else 2287.2 * d_cp_w**-0.688


def mean_shortfall_below_cp_w(power_w: np.ndarray, cp_w: float) -> float:
    """D_CP: CP minus the mean of the samples below CP over the whole ride (0 if there are none)."""
    below = power_w[power_w < cp_w]
    return float(cp_w - below.mean()) if below.size else 0.0


def w_prime_balance(
    power_w: np.ndarray,
    *,
    cp_w: float,
    awc_j: float,
    model: str,
    recovery_a: float | None = None,
    recovery_b_w: float | None = None,
) -> WPrimeBalance:
    """W' balance of a 1 Hz power series under one of `WBAL_MODELS`, starting from a full tank.

    With w the balance (J), P the power (W) and W' = AWC:

    ``paper`` (Eq. (3) with Eq. (4), i.e. Eq. (10)): dw/dt = −(P − CP) for P ≥ CP and
    dw/dt = CP − (a·P + b) for P < CP, with w capped at AWC. Needs `recovery_a` (a) and
    `recovery_b_w` (b, W) from the interval tests.

    ``skiba-integral`` (Skiba, Chidnok, Vanhatalo & Jones, 2012, Med Sci Sports Exerc):
    W'bal(t) = W' − ∫₀ᵗ W'exp(u)·e^(−(t−u)/tau) du with W'exp = max(P − CP, 0) and
    tau = 546·e^(−0.01·D_CP) + 316, D_CP = CP minus the mean power of the samples below CP over
    the whole ride. The convolution lets early expenditure decay even while the rider is still
    above CP, so constant work above CP gives W' − (P − CP)·tau·(1 − e^(−t/tau)), not a straight
    line. Computed in O(n) by the recursion
    S(k+1) = S(k)·e^(−1/tau) + W'exp(k)·tau·(1 − e^(−1/tau)), W'bal(k+1) = W' − S(k+1),
    which is the exact integral for power held constant within each second.

    ``skiba-differential`` (Skiba, Fulford, Clarke, Vanhatalo & Jones, 2015, Eur J Appl Physiol;
    the differential form of Froncioni & Clarke):
    dW'bal/dt = −(P − CP) for P ≥ CP and dW'bal/dt = (W' − W'bal)·(CP − P)/W' for P < CP,
    integrated exactly within each second: W'bal ← W' − (W' − W'bal)·e^(−(CP − P)/W').

    ``bartram`` (Bartram, Thewlis, Martin & Kennedy, 2018, Int J Sports Physiol Perform): the
    integral model with tau = 2287.2·D_CP^(−0.688); with no sample below CP, tau is infinite
    (no decay).

    The balance is not clipped at 0 J (see the module docstring).
    """
    power = _validated_power(power_w)
    if not (math.isfinite(cp_w) and cp_w > 0):
        raise InputError(f"CP must be a positive number of watts, got {cp_w}")
    if not (math.isfinite(awc_j) and awc_j > 0):
        raise InputError(f"AWC must be a positive number of joules, got {awc_j}")
    if model not in WBAL_MODELS:
        raise InputError(
            f"unknown W' balance model {model!r}: choose one of {', '.join(WBAL_MODELS)}"
        )

    tau_s: float | None = None
    if model == "paper":
        if recovery_a is None or recovery_b_w is None:
            raise InputError(
                "the paper model needs the recovery parameters a and b: run "
                "`pacinglab fit recovery` on your interval tests, or pick another model"
            )
        w_end = _paper_balance(power, cp_w, awc_j, float(recovery_a), float(recovery_b_w))
    elif model == "skiba-differential":
        w_end = _differential_balance(power, cp_w, awc_j)
    else:
        d_cp_w = mean_shortfall_below_cp_w(power, cp_w)
        tau_s = skiba_tau_s(d_cp_w) if model == "skiba-integral" else bartram_tau_s(d_cp_w)
        w_end = _integral_balance(power, cp_w, awc_j, tau_s)

    w_j = np.concatenate(([awc_j], w_end))
    time_s = np.arange(w_j.size, dtype=float)
    k_min = int(np.argmin(w_j))
    min_w_j = float(w_j[k_min])
    below_zero_s = float(np.count_nonzero(w_end < 0.0))
    warnings = []
    if min_w_j < -OVERDRAWN_FRACTION_OF_AWC * awc_j:
        refit = "CP and AWC with a 3MT" + (
            " and a and b with interval tests" if model == "paper" else ""
        )
        warnings.append(
            f"W' balance ({model} model) falls to {min_w_j:.0f} J ({100 * min_w_j / awc_j:.0f} % "
            f"of AWC) at {clock_text(float(time_s[k_min]))} and is below 0 for "
            f"{below_zero_s:.0f} s in all: the ride was harder than the profile (CP {cp_w:g} W, "
            f"AWC {awc_j:g} J) allows, so the profile underrates the rider; refit {refit}"
        )
    return WPrimeBalance(
        model=model,
        cp_w=float(cp_w),
        awc_j=float(awc_j),
        time_s=time_s,
        w_j=w_j,
        min_w_j=min_w_j,
        min_time_s=float(time_s[k_min]),
        time_below_zero_s=below_zero_s,
        tau_s=tau_s,
        warnings=tuple(warnings),
    )


def _validated_power(power_w: np.ndarray) -> np.ndarray:
    power = np.asarray(power_w, dtype=float)
    if power.ndim != 1 or power.size == 0:
        raise InputError("power must be a non-empty 1 Hz series (one value per second)")
    bad = np.flatnonzero(~np.isfinite(power) | (power < 0))
    if bad.size:
        raise InputError(
            f"power at second {int(bad[0])} is {power[bad[0]]}: W' balance needs finite, "
            "non-negative watts (resample with power_1hz, which fills gaps with 0 W)"
        )
    return power


def _paper_balance(
    power: np.ndarray, cp_w: float, awc_j: float, a: float, b_w: float
) -> np.ndarray:
    """Eq. (10): linear in each second, so one Euler step per second is exact; cap at AWC."""
    rate = energy_rates_from_power_w(np.ascontiguousarray(power, dtype=np.float64), cp_w, a, b_w)
    rate = rate.tolist()
    out = np.empty(power.size)
    w = awc_j
    for k, dw in enumerate(rate):
        w = min(w + dw, awc_j)
        out[k] = w
    return out


def _differential_balance(power: np.ndarray, cp_w: float, awc_j: float) -> np.ndarray:
    above = power >= cp_w
    spend = (power - cp_w).tolist()
    keep = np.exp(-(cp_w - power) / awc_j).tolist()  # fraction of the deficit left after 1 s
    out = np.empty(power.size)
    w = awc_j
    for k, is_above in enumerate(above.tolist()):
        w = w - spend[k] if is_above else awc_j - (awc_j - w) * keep[k]
        out[k] = w
    return out


def _integral_balance(power: np.ndarray, cp_w: float, awc_j: float, tau_s: float) -> np.ndarray:
    expended = np.maximum(power - cp_w, 0.0)
    if math.isinf(tau_s):
        return awc_j - np.cumsum(expended)
    decay = math.exp(-1.0 / tau_s)
    gain = -tau_s * math.expm1(-1.0 / tau_s)  # tau·(1 − e^(−1/tau)): one second's exact weight
    spent_j = lfilter([gain], [1.0, -decay], expended)
    return awc_j - spent_j
