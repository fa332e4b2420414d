"""CdA and Crr from a recorded ride: the virtual-elevation method (R. Chung, "Estimating CdA
with a power meter", 2003/2012).

Over one recording interval of dt seconds the energy balance of Eq. (9), with no wind, reads

    η·P·dt = m·g·Δh + m·g·Crr·Δs + ½·ρ·CdA·v³·dt + ½·m_eff·(v₁² − v₀²)

so the elevation change the power "explains" is

    Δh_virtual = (η·P·dt − ½·m_eff·(v₁² − v₀²)) / (m·g) − Crr·Δs − CdA·ρ·v³·dt / (2·m·g).

Summed along the ride this is the virtual elevation. On an open road the sum drifts: every
brake applied on a descent or before a corner takes energy the model does not know of. So the
fit compares elevation *changes* over windows of WINDOW_S seconds of continuous pedalling
(power > 0, which leaves out the coasting where braking happens) instead of the whole profile:
each window gives one equation, linear in Crr and CdA,

    Δh_recorded − Σ (first term) = −Crr·Σ Δs − CdA·Σ ρv³dt/(2mg),

solved by robust least squares (soft-L1 loss: a window with a hidden brake or a gust weighs
less). When the ride cannot tell CdA and Crr apart (the windows' rolling and aerodynamic sums
are nearly proportional, Crr lands outside a physical range, or its standard error exceeds
MAX_CRR_SE), CdA alone is fitted with the rider's
Crr held, and the result says so: a ride at steady speed on rolling roads rarely separates them.

Wind is taken as calm: a headwind reads as extra CdA.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from pacinglab.errors import InputError
from pacinglab.physics.parameters import GRAVITY_M_S2, Rider

MAX_INTERVAL_S = 2.0
"""A recording step longer than this (s) breaks the ride into separate stretches."""

MIN_SPEED_MPS = 2.0
"""Slower samples (walking, stopping, a GPS stutter) are left out of the fit (m/s)."""

WINDOW_S = 60
"""Length of the windows of continuous pedalling compared (recording intervals)."""

MAX_CONDITION = 1000.0
"""Beyond this condition number of the (column-scaled) fit, CdA and Crr cannot be separated."""

MAX_CRR_SE = 0.002
"""A Crr less certain than this (half a typical road Crr) is held, and CdA fitted alone."""

CRR_RANGE = (0.001, 0.015)
"""Crr of real bicycle tyres on real roads; a fit outside it has not separated CdA and Crr."""


@dataclass(frozen=True)
class VirtualElevationFit:
    """CdA and Crr that make the virtual elevation follow the recorded one."""

    cda_m2: float
    crr: float
    cda_se_m2: float
    crr_se: float
    correlation: float
    rms_elevation_error_m: float
    samples: int
    windows: int
    method: str
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        return {
            "cda_m2": self.cda_m2,
            "crr": self.crr,
            "cda_se_m2": self.cda_se_m2,
            "crr_se": self.crr_se,
            "correlation": self.correlation,
            "rms_elevation_error_m": self.rms_elevation_error_m,
            "samples": self.samples,
            "windows": self.windows,
            "method": self.method,
            "warnings": list(self.warnings),
        }


def fit_cda_crr(
    time_s: np.ndarray,
    power_w: np.ndarray,
    speed_mps: np.ndarray,
    altitude_m: np.ndarray,
    rider: Rider,
) -> VirtualElevationFit:
    """Fit CdA (m²) and Crr to a ride by the virtual-elevation method (module docstring).

    Arrays are the recorded samples (same length). Power over the interval from sample k to
    k + 1 is the power recorded at k + 1 (devices record the mean over the past interval).
    `rms_elevation_error_m` is the RMS misfit of the windows' elevation changes. Standard errors
    come from the Jacobian at the solution and take the windows as independent.
    """
    time_s, power_w, speed_mps, altitude_m = (
        np.asarray(a, dtype=float) for a in (time_s, power_w, speed_mps, altitude_m)
    )
    if not (time_s.size == power_w.size == speed_mps.size == altitude_m.size) or time_s.size < 3:
        raise InputError("a CdA/Crr fit needs time, power, speed and elevation at every sample")
    m, g = rider.total_mass_kg, GRAVITY_M_S2
    dt = np.diff(time_s)
    v0, v1 = speed_mps[:-1], speed_mps[1:]
    power = power_w[1:]
    usable = (
        (dt > 0)
        & (dt <= MAX_INTERVAL_S)
        & np.isfinite(power)
        & (np.nan_to_num(power) > 0)
        & np.isfinite(v0)
        & np.isfinite(v1)
        & (np.minimum(v0, v1) >= MIN_SPEED_MPS)
        & np.isfinite(altitude_m[:-1])
        & np.isfinite(altitude_m[1:])
    )
    v_mean = 0.5 * (v0 + v1)
    explained = (
        rider.drivetrain_efficiency * np.nan_to_num(power) * dt
        - 0.5 * rider.effective_mass_kg * (v1**2 - v0**2)
    ) / (m * g)
    rolling = v_mean * dt  # distance Δs over the interval
    aero = rider.air_density_kg_m3 * v_mean**3 * dt / (2.0 * m * g)
    climb = np.diff(altitude_m)

    rows = [
        (climb[window].sum() - explained[window].sum(), rolling[window].sum(), aero[window].sum())
        for window in pedalling_windows(usable)
    ]
    if len(rows) < 3:
        raise InputError(
            f"the ride has {len(rows)} windows of {WINDOW_S} s of continuous pedalling above "
            f"{MIN_SPEED_MPS:g} m/s with power, speed and elevation; CdA and Crr need at least 3"
        )
    table = np.array(rows)
    y, design = table[:, 0], -table[:, 1:]  # columns: Crr, CdA
    warnings = ["wind is taken as calm: a headwind reads as extra CdA, a tailwind as less"]

    condition = float(np.linalg.cond(design / np.linalg.norm(design, axis=0)))
    if condition > MAX_CONDITION:  # the two columns are (nearly) proportional
        crr, cda, crr_se, cda_se, correlation, residual = np.inf, np.nan, np.inf, np.nan, 1.0, y
    else:
        (crr, cda), covariance, residual = _robust_fit(design, y)
        crr_se, cda_se = np.sqrt(np.diag(covariance))
        both = crr_se > 0 and cda_se > 0
        correlation = covariance[0, 1] / (crr_se * cda_se) if both else 1.0
    method = "cda-and-crr"
    if crr_se > MAX_CRR_SE or not CRR_RANGE[0] <= crr <= CRR_RANGE[1]:
        warnings.append(
            f"this ride cannot tell CdA from Crr (the joint fit gives Crr {crr:.4f} ± "
            f"{crr_se:.4f}, correlation {correlation:+.2f}): Crr is held at the rider's "
            f"{rider.crr:g} and CdA fitted alone; "
            "for both, ride a loop at two clearly different speeds without braking"
        )
        (cda,), covariance, residual = _robust_fit(design[:, 1:], y - design[:, 0] * rider.crr)
        cda_se = float(np.sqrt(covariance[0, 0]))
        crr, crr_se, correlation, method = rider.crr, 0.0, 0.0, "cda-only"
    if not 0.15 <= cda <= 0.6:
        warnings.append(
            f"fitted CdA {cda:.3f} m² is outside the usual 0.15–0.6 m²: check the rider's mass, "
            "the power meter's calibration and the elevation source"
        )
    return VirtualElevationFit(
        cda_m2=float(cda),
        crr=float(crr),
        cda_se_m2=float(cda_se),
        crr_se=float(crr_se),
        correlation=float(correlation),
        rms_elevation_error_m=float(np.sqrt(np.mean(residual**2))),
        samples=int(len(rows) * WINDOW_S),
        windows=len(rows),
        method=method,
        warnings=tuple(warnings),
    )


def pedalling_windows(usable: np.ndarray, size: int = WINDOW_S) -> list[slice]:
    """Consecutive, non-overlapping runs of `size` usable recording steps, from the start: a
    window with an unusable step moves on past the first one."""
    windows, index = [], 0
    while index + size <= usable.size:
        window = slice(index, index + size)
        if usable[window].all():
            windows.append(window)
            index += size
        else:
            index += int(np.argmin(usable[window])) + 1
    return windows


def _robust_fit(design: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients, their covariance and the residuals of a soft-L1 fit of design · b ≈ y,
    started from ordinary least squares."""
    start, *_ = np.linalg.lstsq(design, y, rcond=None)
    fit = least_squares(lambda b: design @ b - y, start, loss="soft_l1", f_scale=_scale(y))
    residual = design @ fit.x - y
    return fit.x, _covariance(design, residual), residual


def _scale(y: np.ndarray) -> float:
    """Soft-L1 scale: the residual size beyond which a window counts as an outlier (m)."""
    spread = 1.4826 * float(np.median(np.abs(y - np.median(y))))
    return max(spread, 0.1)


def _covariance(design: np.ndarray, residual: np.ndarray) -> np.ndarray:
    dof = max(residual.size - design.shape[1], 1)
    return float(residual @ residual) / dof * np.linalg.pinv(design.T @ design)
