"""The athlete's energy balance (Eq. 10) and power limit (Eq. 5) as Numba kernels.

These are the one implementation of each equation: the simulator, the dynamic programme, the
W' balance of a ride and the ride comparison all call them (directly, or through
`pacinglab.physics.dynamics`, which re-exports them).

Eq. (10): dw/dt = −(u − CP) for u ≥ CP and CP − (a·u + b) below CP; pass a = 1, b = 0 for the
symmetric balance CP − u. Eq. (5): u ≤ CP + alpha·w, and u ≤ max_power where set.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def energy_rate_from_power_w(
    power_w: float, cp_w: float, recovery_a: float, recovery_b_w: float
) -> float:
    """Eq. (10), uncapped: dw/dt = −(u − CP) for u ≥ CP, CP − (a·u + b) below CP.

    Pass a = 1, b = 0 for the symmetric balance CP − u.
    """
    if power_w >= cp_w:
        return cp_w - power_w
    return cp_w - (recovery_a * power_w + recovery_b_w)


@njit(cache=True, nogil=True)
def energy_rates_from_power_w(
    power_w: np.ndarray, cp_w: float, recovery_a: float, recovery_b_w: float
) -> np.ndarray:
    """Eq. (10), uncapped, at every power of an array (`energy_rate_from_power_w` on each)."""
    rates = np.empty(power_w.size)
    for k in range(power_w.size):
        rates[k] = energy_rate_from_power_w(power_w[k], cp_w, recovery_a, recovery_b_w)
    return rates


@njit(cache=True, nogil=True)
def energy_rate_capped_w(
    power_w: float,
    w_j: float,
    cp_w: float,
    awc_j: float,
    recovery_a: float,
    recovery_b_w: float,
) -> float:
    """Eq. (10) with the state constraint w ≤ AWC: a full tank does not refill (rate 0)."""
    rate = energy_rate_from_power_w(power_w, cp_w, recovery_a, recovery_b_w)
    if rate > 0.0 and w_j >= awc_j:
        return 0.0
    return rate


@njit(cache=True, nogil=True)
def power_available_from_w(
    w_j: float, cp_w: float, alpha_per_s: float, max_power_w: float
) -> float:
    """Eq. (5) and the peak: min(CP + alpha·w, max_power). Pass NaN alpha and ∞ max when unknown."""
    if math.isnan(alpha_per_s):
        return max_power_w
    return min(cp_w + alpha_per_s * w_j, max_power_w)
