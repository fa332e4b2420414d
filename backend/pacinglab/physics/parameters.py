"""The parameters of a ride: the rider and bike, the conditions, the athlete's physiology."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pacinglab.errors import InputError

GRAVITY_M_S2 = 9.80665
"""Standard gravity (m/s²)."""

TRAINER_RESISTANCE_N = 15.5
"""The CompuTrainer's calibrated constant resistance in the paper's footnote 2 (N)."""

DEFAULT_LATERAL_ACCEL_MPS2 = 4.0
"""The grip of a planned corner, m/s² (0.41 g, a lean of 22°). Racers' cornering is commonly
quoted near 0.6–0.8 g on dry roads; a plan takes less: it is ridden on a time-trial bike (the
hands on the extensions or moving to the brakes), on roads the rider may not know, dry or not,
and the 30 m curvature window reads the tightest hairpins wider than they are. The real rides'
corners (docs/validation.md) are taken at 0.2–0.5 g by the riders recorded."""


@dataclass(frozen=True)
class Rider:
    """Rider and bike as Eq. (9) sees them.

    `total_mass_kg` is rider + bike (the paper's m_t). The wheels' rotational inertia adds an
    effective mass I/r² to the inertial term only (not to gravity or rolling resistance):
    `effective_mass_kg`. `drivetrain_efficiency` turns pedal power into power at the wheel
    (1.0 in the paper, which equates the two).
    """

    total_mass_kg: float
    cda_m2: float
    crr: float
    drivetrain_efficiency: float = 1.0
    air_density_kg_m3: float = 1.225
    wheel_inertia_kg_m2: float = 0.0
    wheel_radius_m: float = 0.335

    @property
    def effective_mass_kg(self) -> float:
        """Mass for acceleration: m + I/r² (I is the wheels' total moment of inertia)."""
        return self.total_mass_kg + self.wheel_inertia_kg_m2 / self.wheel_radius_m**2


@dataclass(frozen=True)
class Conditions:
    """What the day adds: wind, and whether the ride is on a trainer.

    Wind blows *from* `wind_from_deg` (meteorological convention, 0 = from the north,
    clockwise) at `wind_speed_mps`; against a course section heading h the air speed is
    v + wind_speed·cos(wind_from − h) (a headwind adds). On a trainer (the paper's footnote 2,
    CompuTrainer) there is no aerodynamic drag and no push downhill: gravity counts only
    uphill, and a constant `trainer_resistance_n` replaces drag. `headwind_mps` is a uniform wind
    along the direction of travel (positive against the rider), added on every section with or
    without a heading (a what-if of `pacinglab whatif`).
    """

    wind_speed_mps: float = 0.0
    wind_from_deg: float = 0.0
    trainer: bool = False
    trainer_resistance_n: float = TRAINER_RESISTANCE_N
    headwind_mps: float = 0.0


@dataclass(frozen=True)
class Physiology:
    """The athlete's energy balance and power limit (Eq. 3-5 and 10).

    Above CP the tank w drains at u − CP; below CP it refills at CP − (a·u + b), capped at AWC
    (Eq. 10). Without a recovery model (a, b None) recovery uses P_adj = P, the classic
    symmetric balance. The power limit is u ≤ CP + alpha·w (Eq. 5) where alpha is known, and
    u ≤ `max_power_w` where set.
    """

    cp_w: float
    awc_j: float
    alpha_per_s: float | None = None
    recovery_a: float | None = None
    recovery_b_w: float | None = None
    max_power_w: float | None = None


def check_physiology(physiology: Physiology) -> None:
    """Refuse what the balance (Eq. 10) and the limit (Eq. 5) cannot use: a CP that is not
    positive, a negative AWC, an alpha or maximum power that is not a positive finite number."""
    if not (math.isfinite(physiology.cp_w) and physiology.cp_w > 0):
        raise InputError(f"CP is {physiology.cp_w} W; give a positive critical power")
    if not (math.isfinite(physiology.awc_j) and physiology.awc_j >= 0):
        raise InputError(f"AWC is {physiology.awc_j} J; give an anaerobic capacity ≥ 0 J")
    if physiology.alpha_per_s is not None and not (
        math.isfinite(physiology.alpha_per_s) and physiology.alpha_per_s > 0
    ):
        raise InputError(f"alpha is {physiology.alpha_per_s} 1/s; give a positive value or none")
    if physiology.max_power_w is not None and not (
        math.isfinite(physiology.max_power_w) and physiology.max_power_w > 0
    ):
        raise InputError(f"maximum power is {physiology.max_power_w} W; give a positive value")
