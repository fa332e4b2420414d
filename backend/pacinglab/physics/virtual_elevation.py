"""CdA and Crr from a recorded ride: the virtual-elevation method (R. Chung, "Estimating CdA
with a power meter", 2003/2012).

Over one recording interval of dt seconds the energy balance of Eq. (9), with no wind, reads

    η·P·dt = m·g·Δh + m·g·Crr·Δs + ½·ρ·CdA·v³·dt + ½·m_eff·(v₁² − v₀²)

so the elevation change the power "explains" is

    Δh_virtual = (η·P·dt − ½·m_eff·(v₁² − v₀²)) / (m·g) − Crr·Δs − CdA·ρ·v³·dt / (2·m·g).

Summed along the ride this is the virtual elevation; the CdA and Crr that make it follow the
recorded elevation best are the estimates. Because Δh_virtual is linear in Crr and CdA, the fit
is a linear least-squares problem: recorded elevation − Σ(first term) = c_j − Crr·Σ Δs −
CdA·Σ ρv³dt/(2mg), with one offset c_j per stretch of continuous riding (the sums restart after
every pause, because a stop loses the kinetic-energy bookkeeping).

Limits, said in the result: wind is taken as calm (a headwind reads as extra CdA), and CdA and Crr
separate well only when the ride has a range of speeds (Crr scales with distance, CdA with v²).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.parameters import GRAVITY_M_S2, Rider

MAX_INTERVAL_S = 2.0
"""A recording step longer than this (s) breaks the ride into separate stretches."""

MIN_SPEED_MPS = 2.0
"""Slower samples (walking, stopping, a GPS stutter) are left out of the fit (m/s)."""

MIN_STRETCH_S = 60.0
"""Shorter stretches of continuous riding carry too little information for their own offset (s)."""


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
    stretches: int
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
            "stretches": self.stretches,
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
    Standard errors come from the least-squares residuals; they take the residuals as
    independent, which elevation errors are not, so they are a lower bound.
    """
    time_s, power_w, speed_mps, altitude_m = (
        np.asarray(a, dtype=float) for a in (time_s, power_w, speed_mps, altitude_m)
    )
    if not (time_s.size == power_w.size == speed_mps.size == altitude_m.size) or time_s.size < 3:
        raise InputError("a CdA/Crr fit needs time, power, speed and elevation at every sample")
    m, g = rider.mass_kg, GRAVITY_M_S2
    dt = np.diff(time_s)
    v0, v1 = speed_mps[:-1], speed_mps[1:]
    power = power_w[1:]
    usable = (
        (dt > 0)
        & (dt <= MAX_INTERVAL_S)
        & np.isfinite(power)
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

    # stretches of consecutive usable intervals; each gets its own elevation offset
    rows_y, rows_d, rows_e, labels = [], [], [], []
    start = 0
    n = usable.size
    while start < n:
        if not usable[start]:
            start += 1
            continue
        end = start
        while end < n and usable[end]:
            end += 1
        if time_s[end] - time_s[start] >= MIN_STRETCH_S:
            span = slice(start, end)
            # elevation at the end of each interval relative to the stretch's first sample
            recorded = altitude_m[start + 1 : end + 1] - altitude_m[start]
            rows_y.append(recorded - np.cumsum(explained[span]))
            rows_d.append(-np.cumsum(rolling[span]))
            rows_e.append(-np.cumsum(aero[span]))
            labels.append(np.full(end - start, len(labels)))
        start = end
    if not rows_y:
        raise InputError(
            "the ride has no stretch of a minute or more of continuous riding above "
            f"{MIN_SPEED_MPS:g} m/s with power, speed and elevation; CdA and Crr cannot be fitted"
        )
    y = np.concatenate(rows_y)
    design = np.column_stack([np.concatenate(rows_e), np.concatenate(rows_d)])
    stretch = np.concatenate(labels)
    # remove each stretch's mean (its free offset c_j) from both sides
    counts = np.bincount(stretch)
    y_c = y - (np.bincount(stretch, y) / counts)[stretch]
    design_c = design - np.column_stack(
        [(np.bincount(stretch, design[:, j]) / counts)[stretch] for j in range(2)]
    )
    (cda, crr), *_ = np.linalg.lstsq(design_c, y_c, rcond=None)
    residual = y_c - design_c @ np.array([cda, crr])
    dof = max(y.size - 2 - counts.size, 1)
    sigma2 = float(residual @ residual) / dof
    covariance = sigma2 * np.linalg.inv(design_c.T @ design_c)
    cda_se, crr_se = np.sqrt(np.diag(covariance))
    correlation = float(covariance[0, 1] / (cda_se * crr_se))
    warnings = ["wind is taken as calm: a headwind reads as extra CdA, a tailwind as less"]
    if not 0.15 <= cda <= 0.6:
        warnings.append(
            f"fitted CdA {cda:.3f} m² is outside the usual 0.15–0.6 m²: check the rider's mass, "
            "the power meter's calibration and the elevation source"
        )
    if not 0.001 <= crr <= 0.015:
        warnings.append(
            f"fitted Crr {crr:.4f} is outside the usual 0.001–0.015: CdA and Crr may not "
            "separate on this ride (too narrow a range of speeds)"
        )
    if abs(correlation) > 0.9:
        warnings.append(
            f"CdA and Crr are strongly correlated ({correlation:+.2f}): the ride's speeds are too "
            "uniform to tell them apart; fix one and fit the other, or ride a loop at two speeds"
        )
    return VirtualElevationFit(
        cda_m2=float(cda),
        crr=float(crr),
        cda_se_m2=float(cda_se),
        crr_se=float(crr_se),
        correlation=correlation,
        rms_elevation_error_m=float(np.sqrt(np.mean(residual**2))),
        samples=int(y.size),
        stretches=int(counts.size),
        warnings=tuple(warnings),
    )
