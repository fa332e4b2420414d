"""The bicycle's longitudinal dynamics (Eq. 9) and the athlete's energy balance (Eq. 10).

Eq. (9), with a drivetrain efficiency η and the wheels' inertia in an effective mass m_eff
(η = 1 and m_eff = m in the paper):

    m_eff·dv/dt = η·u/v − m·g·(sin θ + Crr·cos θ) − ½·ρ·CdA·v_air·|v_air|,
    v_air = v + V_wind·cos(wind_from − heading)

so a headwind adds to the air speed and a tailwind stronger than v pushes the rider. On a
CompuTrainer (the paper's footnote 2) there is no aerodynamic drag and no push downhill: gravity
counts only uphill, max(sin θ, 0), rolling resistance stays, and the calibrated constant
resistance F = 15.5 N is added:

    m_eff·dv/dt = η·u/v − m·g·(max(sin θ, 0) + Crr·cos θ) − F.

Both are one formula once a section is reduced to three numbers (`SectionForces`): the
speed-independent resistance (slope and rolling, plus F on a trainer), the drag factor ½ρ·CdA
(0 on a trainer) and the headwind component (0 on a trainer or without a heading).

Eq. (10), the energy balance: dw/dt = −(u − CP) for u ≥ CP, and CP − (a·u + b) below CP, with
w capped at AWC (a full tank does not refill); without a recovery model (a, b unknown) the
balance is symmetric, dw/dt = CP − u, which is a = 1, b = 0. The power limit is
u ≤ CP + alpha·w (Eq. 5) where alpha is known, and u ≤ max_power_w where set.

The functions whose names end in `_from_forces_...` or that take plain numbers are scalar Numba
kernels that other kernels (the forward simulator, the dynamic programme) call directly; they
are also callable from Python. The others take the frozen parameter dataclasses. The kernels
read the athlete and the rider as named tuples (`PhysiologyNumbers`, `RiderNumbers`, made by
`physiology_numbers` and `rider_numbers`), never by index. Eq. (5) is `power_available_from_w`
and Eq. (10) `energy_rate_from_power_w`, both in `pacinglab.physiology.energy`: every caller
uses these two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.parameters import GRAVITY_M_S2, Conditions, Physiology, Rider
from pacinglab.physiology.energy import energy_rate_capped_w, power_available_from_w

# International Standard Atmosphere, troposphere (ISO 2533:1975; U.S. Standard Atmosphere 1976).
ISA_SEA_LEVEL_PRESSURE_PA = 101325.0
ISA_SEA_LEVEL_TEMPERATURE_K = 288.15
ISA_LAPSE_RATE_K_M = 0.0065
MOLAR_MASS_DRY_AIR_KG_MOL = 0.0289644
UNIVERSAL_GAS_CONSTANT_J_MOL_K = 8.31432
ZERO_CELSIUS_K = 273.15
ISA_TROPOPAUSE_M = 11000.0
EARTH_RADIUS_FOR_GEOPOTENTIAL_M = 6356766.0

STILL_AIR = Conditions()
"""The default conditions: on the road, no wind."""


@dataclass(frozen=True)
class SectionForces:
    """Eq. (9) reduced to three numbers per course section (n values each).

    `resistance_n`: m·g·(sin θ + Crr·cos θ), or on a trainer m·g·(max(sin θ, 0) + Crr·cos θ) + F.
    `drag_factor_kg_m`: ½·ρ·CdA (0 on a trainer). `headwind_mps`: V_wind·cos(wind_from − heading),
    positive against the rider (0 on a trainer or where the course has no heading).
    `wind_ignored` is True when there is wind but the course has no heading to resolve it.
    """

    resistance_n: np.ndarray
    drag_factor_kg_m: np.ndarray
    headwind_mps: np.ndarray
    wind_ignored: bool


class PhysiologyNumbers(NamedTuple):
    """The athlete as the kernels read it: Eq. (5) and (10) with NaN alpha and ∞ maximum power
    when unknown, (a, b) = (1, 0) without a recovery model, and the planning margins of the
    solver (`limit_margin_w` below the limit, `reserve_j` left in the tank; 0 for none)."""

    cp_w: float
    awc_j: float
    recovery_a: float
    recovery_b_w: float
    alpha_per_s: float
    max_power_w: float
    limit_margin_w: float = 0.0
    reserve_j: float = 0.0


class RiderNumbers(NamedTuple):
    """The rider and bike as the kernels read them: η and m_eff of Eq. (9)."""

    efficiency: float
    effective_mass_kg: float


def physiology_numbers(
    physiology: Physiology, *, limit_margin_w: float = 0.0, reserve_j: float = 0.0
) -> PhysiologyNumbers:
    """`physiology` as the kernels read it (see `PhysiologyNumbers`)."""
    recovery_a, recovery_b_w = recovery_coefficients(physiology)
    return PhysiologyNumbers(
        cp_w=float(physiology.cp_w),
        awc_j=float(physiology.awc_j),
        recovery_a=recovery_a,
        recovery_b_w=recovery_b_w,
        alpha_per_s=math.nan if physiology.alpha_per_s is None else float(physiology.alpha_per_s),
        max_power_w=math.inf if physiology.max_power_w is None else float(physiology.max_power_w),
        limit_margin_w=float(limit_margin_w),
        reserve_j=float(reserve_j),
    )


def rider_numbers(rider: Rider) -> RiderNumbers:
    """`rider` as the kernels read it (see `RiderNumbers`)."""
    return RiderNumbers(float(rider.drivetrain_efficiency), float(rider.effective_mass_kg))


# ---------------------------------------------------------------- scalar Numba kernels


@njit(cache=True, nogil=True)
def resistance_from_grade_n(
    grade: float, mass_kg: float, crr: float, trainer: bool, trainer_resistance_n: float
) -> float:
    """Speed-independent resistance of a section: m·g·(sin θ + Crr·cos θ), θ = arctan(grade).

    On a trainer (footnote 2): m·g·(max(sin θ, 0) + Crr·cos θ) + F, no push downhill.
    """
    theta = math.atan(grade)
    sin_theta = math.sin(theta)
    cos_theta = math.cos(theta)
    if trainer:
        return (
            mass_kg * GRAVITY_M_S2 * (max(sin_theta, 0.0) + crr * cos_theta) + trainer_resistance_n
        )
    return mass_kg * GRAVITY_M_S2 * (sin_theta + crr * cos_theta)


@njit(cache=True, nogil=True)
def drag_force_n(speed_mps: float, drag_factor_kg_m: float, headwind_mps: float) -> float:
    """Aerodynamic drag ½ρ·CdA·v_air·|v_air| with v_air = v + headwind (negative: a push)."""
    air_speed = speed_mps + headwind_mps
    return drag_factor_kg_m * air_speed * abs(air_speed)


@njit(cache=True, nogil=True)
def acceleration_from_forces_mps2(
    power_w: float,
    speed_mps: float,
    efficiency: float,
    effective_mass_kg: float,
    resistance_n: float,
    drag_factor_kg_m: float,
    headwind_mps: float,
) -> float:
    """Eq. (9): dv/dt = (η·u/v − resistance − ½ρ·CdA·v_air·|v_air|) / m_eff (speed > 0)."""
    return (
        efficiency * power_w / speed_mps
        - resistance_n
        - drag_force_n(speed_mps, drag_factor_kg_m, headwind_mps)
    ) / effective_mass_kg


@njit(cache=True, nogil=True)
def steady_speed_from_forces_mps(
    power_w: float,
    efficiency: float,
    resistance_n: float,
    drag_factor_kg_m: float,
    headwind_mps: float,
) -> float:
    """The speed at which Eq. (9) balances, dv/dt = 0, for power u ≥ 0.

    Without wind it is the positive root of the cubic ½ρCdA·v³ + R·v − η·u = 0 (R the
    resistance). For u > 0 the acceleration η·u/v − R − ½ρCdA·v_air·|v_air| decreases strictly
    in v from +∞ at v → 0, with or without wind, so the root is unique; it is found by Newton's
    method safeguarded by bisection in a bracket where the acceleration changes sign. For u = 0
    (coasting) the root is closed-form, v = −headwind + sign(−R)·√(|R| / ½ρCdA), and 0 where
    that is not positive (the rider comes to a stop). Without drag: η·u / R, or ∞ when R ≤ 0.
    """
    drive = efficiency * power_w
    k = drag_factor_kg_m
    if k <= 0.0:
        if resistance_n <= 0.0:
            return math.inf
        return drive / resistance_n
    if drive <= 0.0:
        air = math.copysign(math.sqrt(abs(resistance_n) / k), -resistance_n)
        return max(air - headwind_mps, 0.0)
    # Bracket [lo, hi] with a(lo) > 0 > a(hi); a(v)·v is the net power at the wheel.
    guess = (drive / k) ** (1.0 / 3.0)
    lo = guess
    while drive - resistance_n * lo - lo * drag_force_n(lo, k, headwind_mps) <= 0.0:
        lo *= 0.5
    hi = guess
    while drive - resistance_n * hi - hi * drag_force_n(hi, k, headwind_mps) >= 0.0:
        hi *= 2.0
    v = 0.5 * (lo + hi)
    for _ in range(200):
        air = v + headwind_mps
        a = drive / v - resistance_n - k * air * abs(air)
        if a > 0.0:
            lo = v
        elif a < 0.0:
            hi = v
        else:
            return v
        slope = -drive / (v * v) - 2.0 * k * abs(air)
        v_new = v - a / slope
        if not (lo < v_new < hi):
            v_new = 0.5 * (lo + hi)
        if abs(v_new - v) <= 4e-16 * v or hi - lo <= 4e-16 * hi:
            return v_new
        v = v_new
    return v


# ---------------------------------------------------------------- Python wrappers


def check_rider(rider: Rider) -> None:
    """Raise InputError for a rider whose numbers Eq. (9) cannot use."""
    if not (math.isfinite(rider.total_mass_kg) and rider.total_mass_kg > 0):
        raise InputError(f"rider + bike mass is {rider.total_mass_kg} kg; give a positive mass")
    if not (math.isfinite(rider.cda_m2) and rider.cda_m2 >= 0):
        raise InputError(f"CdA is {rider.cda_m2} m²; give a drag area ≥ 0 (about 0.2-0.4 m²)")
    if not (math.isfinite(rider.crr) and rider.crr >= 0):
        raise InputError(f"rolling resistance Crr is {rider.crr}; give Crr ≥ 0 (about 0.004)")
    if not (0 < rider.drivetrain_efficiency <= 1):
        raise InputError(
            f"drivetrain efficiency is {rider.drivetrain_efficiency}; give a value in (0, 1]"
        )
    if not (math.isfinite(rider.air_density_kg_m3) and rider.air_density_kg_m3 > 0):
        raise InputError(f"air density is {rider.air_density_kg_m3} kg/m³; give a positive one")
    if not (rider.wheel_inertia_kg_m2 >= 0 and rider.wheel_radius_m > 0):
        raise InputError("wheel inertia must be ≥ 0 kg·m² and the wheel radius positive")


def headwind_mps(heading_deg: float | np.ndarray, conditions: Conditions) -> float | np.ndarray:
    """Wind component against the direction of travel: V·cos(wind_from − heading) (m/s)."""
    return conditions.wind_speed_mps * np.cos(
        np.radians(conditions.wind_from_deg - np.asarray(heading_deg, dtype=float))
    )


def section_forces(course: Course, rider: Rider, conditions: Conditions) -> SectionForces:
    """Reduce every section of `course` to the three numbers of Eq. (9) (see `SectionForces`).

    The course's per-section `crr` overrides the rider's where present. Without a heading the
    wind cannot be resolved and is left out (`wind_ignored` says so when there is wind); the
    uniform `conditions.headwind_mps` is added everywhere.
    """
    check_rider(rider)
    grade = np.asarray(course.grade, dtype=np.float64)
    n = grade.size
    crr = np.full(n, rider.crr) if course.crr is None else np.asarray(course.crr, dtype=float)
    if crr.shape != (n,):
        raise InputError(f"course has {n} sections but {crr.size} rolling-resistance values")
    theta = np.arctan(grade)
    gravity_n = rider.total_mass_kg * GRAVITY_M_S2
    if conditions.trainer:
        resistance = (
            gravity_n * (np.maximum(np.sin(theta), 0.0) + crr * np.cos(theta))
            + conditions.trainer_resistance_n
        )
        return SectionForces(resistance, np.zeros(n), np.zeros(n), wind_ignored=False)
    resistance = gravity_n * (np.sin(theta) + crr * np.cos(theta))
    drag = np.full(n, 0.5 * rider.air_density_kg_m3 * rider.cda_m2)
    windy = conditions.wind_speed_mps != 0.0
    along = np.full(n, float(conditions.headwind_mps))
    if course.heading_deg is None or not windy:
        return SectionForces(resistance, drag, along, wind_ignored=windy)
    heading = np.asarray(course.heading_deg, dtype=float)
    if heading.shape != (n,):
        raise InputError(f"course has {n} sections but {heading.size} headings")
    return SectionForces(
        resistance, drag, headwind_mps(heading, conditions) + along, wind_ignored=False
    )


def _section_numbers(
    grade: float, rider: Rider, conditions: Conditions, heading_deg: float | None, crr: float | None
) -> tuple[float, float, float]:
    check_rider(rider)
    resistance = resistance_from_grade_n(
        float(grade),
        rider.total_mass_kg,
        rider.crr if crr is None else float(crr),
        conditions.trainer,
        conditions.trainer_resistance_n,
    )
    if conditions.trainer:
        return resistance, 0.0, 0.0
    drag = 0.5 * rider.air_density_kg_m3 * rider.cda_m2
    wind = 0.0 if heading_deg is None else float(headwind_mps(heading_deg, conditions))
    return resistance, drag, wind


def acceleration_mps2(
    power_w: float,
    speed_mps: float,
    grade: float,
    rider: Rider,
    conditions: Conditions = STILL_AIR,
    heading_deg: float | None = None,
    crr: float | None = None,
) -> float:
    """Eq. (9): dv/dt at pedal power u and speed v on a grade (fraction), in m/s².

    m_eff·dv/dt = η·u/v − m·g·(sin θ + Crr·cos θ) − ½ρ·CdA·v_air·|v_air|, or the trainer form
    of footnote 2. Without `heading_deg` the wind is left out.
    """
    if not speed_mps > 0:
        raise InputError(f"speed is {speed_mps} m/s; Eq. (9) needs a positive speed")
    resistance, drag, wind = _section_numbers(grade, rider, conditions, heading_deg, crr)
    return float(
        acceleration_from_forces_mps2(
            float(power_w),
            float(speed_mps),
            rider.drivetrain_efficiency,
            rider.effective_mass_kg,
            resistance,
            drag,
            wind,
        )
    )


def steady_speed_mps(
    power_w: float,
    grade: float,
    rider: Rider,
    conditions: Conditions = STILL_AIR,
    heading_deg: float | None = None,
    crr: float | None = None,
) -> float:
    """The speed at which pedal power u holds, dv/dt = 0 in Eq. (9) (m/s).

    Without wind it solves η·u = m·g·(sin θ + Crr·cos θ)·v + ½ρ·CdA·v³ (the unique positive
    root); with wind η·u = v·(m·g·(sin θ + Crr·cos θ) + ½ρ·CdA·v_air·|v_air|). On a trainer
    (footnote 2) there is no drag and v = η·u / (m·g·(max(sin θ, 0) + Crr·cos θ) + F).
    Returns 0 when the rider cannot move (u = 0 and no downhill push).
    """
    if not (math.isfinite(power_w) and power_w >= 0):
        raise InputError(f"power is {power_w} W; give a power ≥ 0")
    resistance, drag, wind = _section_numbers(grade, rider, conditions, heading_deg, crr)
    return float(
        steady_speed_from_forces_mps(
            float(power_w), rider.drivetrain_efficiency, resistance, drag, wind
        )
    )


def terminal_speed_mps(
    grade: float,
    rider: Rider,
    conditions: Conditions = STILL_AIR,
    heading_deg: float | None = None,
    crr: float | None = None,
) -> float:
    """Coasting speed (u = 0) on a grade: √(−m·g·(sin θ + Crr·cos θ) / ½ρCdA) without wind.

    0 where gravity does not overcome rolling resistance (and always on a trainer).
    """
    return steady_speed_mps(0.0, grade, rider, conditions, heading_deg, crr)


def energy_rate_w(power_w: float, w_j: float, physiology: Physiology) -> float:
    """Eq. (10): dw/dt (J/s) at pedal power u with w left in the tank.

    −(u − CP) for u ≥ CP; CP − (a·u + b) below CP (CP − u without a recovery model);
    0 when recovering with a full tank (w ≥ AWC).
    """
    a, b = recovery_coefficients(physiology)
    return float(
        energy_rate_capped_w(float(power_w), float(w_j), physiology.cp_w, physiology.awc_j, a, b)
    )


def power_limit_w(w_j: float, physiology: Physiology) -> float:
    """The most the athlete can produce with w left: min(CP + alpha·w, max_power) (Eq. 5).

    ∞ when neither alpha nor a maximum power is known.
    """
    numbers = physiology_numbers(physiology)
    return float(
        power_available_from_w(float(w_j), numbers.cp_w, numbers.alpha_per_s, numbers.max_power_w)
    )


def power_limits_w(w_j: np.ndarray, physiology: Physiology) -> np.ndarray:
    """`power_limit_w` at every W' balance of an array, min(CP + alpha·w, max_power) (Eq. 5),
    in the same float arithmetic; all ∞ when neither alpha nor a maximum power is known."""
    numbers = physiology_numbers(physiology)
    w = np.asarray(w_j, dtype=float)
    if math.isnan(numbers.alpha_per_s):
        return np.full(w.shape, numbers.max_power_w)
    return np.minimum(numbers.cp_w + numbers.alpha_per_s * w, numbers.max_power_w)


def recovery_coefficients(physiology: Physiology) -> tuple[float, float]:
    """(a, b) of Eq. (4), P_adj = a·P + b; (1, 0) without a recovery model (P_adj = P)."""
    if physiology.recovery_a is None or physiology.recovery_b_w is None:
        return 1.0, 0.0
    return float(physiology.recovery_a), float(physiology.recovery_b_w)


def air_density_kg_m3(
    altitude_m: float,
    temperature_c: float | None = None,
    sea_level_pressure_pa: float = ISA_SEA_LEVEL_PRESSURE_PA,
) -> float:
    """Dry-air density at an altitude from the ISA barometric formula and the ideal gas law.

    Pressure (ISA troposphere, ISO 2533): p = p0·(1 − L·H/T0)^(g0·M / (R·L)) at the
    geopotential height H = r0·z / (r0 + z) of the altitude z above sea level
    (r0 = 6356766 m, U.S. Standard Atmosphere 1976), with
    p0 = 101325 Pa (or the day's sea-level pressure), T0 = 288.15 K, L = 0.0065 K/m,
    g0 = 9.80665 m/s², M = 0.0289644 kg/mol, R = 8.31432 J/(mol·K) (the
    standard atmosphere's value). Density:
    ρ = p·M / (R·T) with T the air temperature given, or the ISA temperature T0 − L·H.
    Sea level at 15 °C gives 1.225 kg/m³. Humidity is neglected (moist air is up to ~1 % lighter).
    """
    if not (math.isfinite(altitude_m) and -500.0 <= altitude_m <= ISA_TROPOPAUSE_M):
        raise InputError(
            f"altitude {altitude_m} m is outside the troposphere formula (−500 to 11000 m)"
        )
    if not (math.isfinite(sea_level_pressure_pa) and 80000.0 <= sea_level_pressure_pa <= 110000.0):
        raise InputError(
            f"sea-level pressure {sea_level_pressure_pa} Pa is implausible; give it in Pa "
            "(about 101325)"
        )
    geopotential_m = (
        EARTH_RADIUS_FOR_GEOPOTENTIAL_M
        * altitude_m
        / (EARTH_RADIUS_FOR_GEOPOTENTIAL_M + altitude_m)
    )
    isa_temperature_k = ISA_SEA_LEVEL_TEMPERATURE_K - ISA_LAPSE_RATE_K_M * geopotential_m
    exponent = (
        GRAVITY_M_S2
        * MOLAR_MASS_DRY_AIR_KG_MOL
        / (UNIVERSAL_GAS_CONSTANT_J_MOL_K * ISA_LAPSE_RATE_K_M)
    )
    pressure_pa = sea_level_pressure_pa * (isa_temperature_k / ISA_SEA_LEVEL_TEMPERATURE_K) ** (
        exponent
    )
    if temperature_c is None:
        temperature_k = isa_temperature_k
    else:
        if not (math.isfinite(temperature_c) and -60.0 <= temperature_c <= 60.0):
            raise InputError(f"air temperature {temperature_c} °C is implausible; give it in °C")
        temperature_k = temperature_c + ZERO_CELSIUS_K
    return (
        pressure_pa * MOLAR_MASS_DRY_AIR_KG_MOL / (UNIVERSAL_GAS_CONSTANT_J_MOL_K * temperature_k)
    )
