"""How sure the finish time is: a band of ±1σ around it, from the calibration's standard errors
and the rider's stated uncertainties, propagated at first order.

The model's parameters θ are the athlete's CP, AWC and alpha (the 3MT fit, Eq. 5), the recovery
model's a and b (the interval tests' fit, Eq. 2–4) and the rider's CdA, mass and Crr (Eq. 9).
Each has a standard deviation σ_θ: the fit's standard error stored beside the value in the
athlete profile (`cp_se_w`, …; none for a value typed in), and for the rider the solve's options
`cda_sd_pct` (default 3 % of CdA), `mass_sd_kg` (1 kg) and `crr_sd_pct` (10 % of Crr). With the
errors taken as independent, the finish T has

    σ_T² = Σ_θ (∂T/∂θ · σ_θ)²,    band = (T − σ_T, T + σ_T).

The sensitivities ∂T/∂θ come from the one solve's cost-to-go J_k(v, w) (Eq. 39–40) by the
envelope theorem: re-optimising every later choice changes J only to second order, so

    ∂J_0/∂θ = Σ_k ∂Q_k/∂θ,   Q_k = Δt_k + J_{k+1}(v_{k+1}(θ), w_{k+1}(θ)),

each step's cost taken at the path's state and power with θ moved and J_{k+1} held
(`pacinglab.solver.dp.path_step_costs`), a centred difference over ±`RELATIVE_STEP` of θ.
AWC is the tank's size: from the last edge where the tank is full (the start of a fresh ride)
a joule more of it is a joule more of W', worth ∂J_k/∂w there (Eq. 20's λ₃). alpha acts only
through the power limit of Eq. (5), whose multiplier the sum does not carry: its term is 0,
which the re-solves bear out on the Tour's courses (±10 % of alpha moves the finish by less than
the DP's resolution; `benchmarks/bench_finish_band.py`). The whole propagation is 2 × 7
passes over the path's N steps and one prepare of the course per rider change — a small part
of one solve.

The band holds for small errors (first order). A parameter whose what-if re-solves are lopsided
beyond the solve's resolution (`pacinglab.solver.sensitivity`) is where it is least to be trusted.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pacinglab.physics.parameters import Rider

RELATIVE_STEP = 0.01
"""The ± of the centred differences, a fraction of each parameter (RK4 and Eq. 10 are smooth on
that scale; J is bilinear between nodes, so a step much smaller reads one cell's slope only)."""

PHYSIOLOGY_PARAMETERS = ("cp_w", "awc_j", "alpha_per_s", "recovery_a", "recovery_b_w")
RIDER_PARAMETERS = ("cda_m2", "total_mass_kg", "crr")
PARAMETERS = PHYSIOLOGY_PARAMETERS + RIDER_PARAMETERS
"""The parameters of the band, in the order the solution lists them."""

UNITS = {
    "cp_w": "W",
    "awc_j": "J",
    "alpha_per_s": "1/s",
    "recovery_a": "",
    "recovery_b_w": "W",
    "cda_m2": "m²",
    "total_mass_kg": "kg",
    "crr": "",
}

DEFAULT_CDA_SD_PCT = 3.0
DEFAULT_MASS_SD_KG = 1.0
DEFAULT_CRR_SD_PCT = 10.0
"""The rider's stated uncertainties unless the solve gives its own: a CdA known to 3 % (a good
field test), the mass on the day to 1 kg, Crr to 10 % (tyre and road)."""


@dataclass(frozen=True)
class Uncertainties:
    """The standard deviation of each parameter of the band (0: taken as known), in its unit;
    `total_mass_kg` is the mass of rider and bike together (Eq. 9's m_t, `Rider.total_mass_kg`)."""

    cp_w: float = 0.0
    awc_j: float = 0.0
    alpha_per_s: float = 0.0
    recovery_a: float = 0.0
    recovery_b_w: float = 0.0
    cda_m2: float = 0.0
    total_mass_kg: float = 0.0
    crr: float = 0.0


@dataclass(frozen=True)
class BandTerm:
    """One parameter's share of the band: its value, σ, ∂T/∂θ (s per unit) and the seconds
    ∂T/∂θ·σ it adds (in quadrature)."""

    parameter: str
    value: float
    sd: float
    s_per_unit: float
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "parameter": self.parameter,
            "value": self.value,
            "sd": self.sd,
            "unit": UNITS[self.parameter],
            "s_per_unit": self.s_per_unit,
            "seconds": self.seconds,
        }


@dataclass(frozen=True)
class FinishBand:
    """The finish `finish_s` ± `sigma_s` and the terms it is made of."""

    finish_s: float
    sigma_s: float
    terms: tuple[BandTerm, ...]

    @property
    def low_s(self) -> float:
        return self.finish_s - self.sigma_s

    @property
    def high_s(self) -> float:
        return self.finish_s + self.sigma_s

    def to_dict(self) -> dict[str, Any]:
        """The solution's `finish_uncertainty` object (its `finish_band_s` is [low, high])."""
        return {
            "sigma_s": self.sigma_s,
            "terms": [term.to_dict() for term in self.terms],
        }


def band_of(
    finish_s: float,
    values: dict[str, float],
    sensitivities: dict[str, float],
    uncertainties: Uncertainties,
) -> FinishBand:
    """σ_T = sqrt(Σ (∂T/∂θ·σ_θ)²) over the parameters with a finite sensitivity (module
    docstring); a parameter without one (the path infeasible on both sides) adds nothing."""
    terms = []
    for name in PARAMETERS:
        sd = float(getattr(uncertainties, name))
        slope = sensitivities.get(name, math.nan)
        seconds = abs(slope) * sd if math.isfinite(slope) else 0.0
        terms.append(BandTerm(name, float(values.get(name, math.nan)), sd, slope, seconds))
    sigma = math.sqrt(sum(term.seconds**2 for term in terms))
    return FinishBand(float(finish_s), sigma, tuple(terms))


@dataclass(frozen=True)
class PathCosts:
    """What the sensitivities read of one solve: its cost-to-go (N + 1, n_v, n_w), the speed
    grid of each edge and the W' spacing, the DP path (N powers, N + 1 states), the numerics,
    the kernels' tuples of its physiology and rider, the rider itself, `pieces_of` the course
    pieces for another rider (the same steps and caps), and whether the start is a full tank
    (so that the start moves with AWC)."""

    cost_s: np.ndarray
    v_low_mps: np.ndarray
    v_spacing_mps: np.ndarray
    w_spacing_j: float
    power_w: np.ndarray
    speed_mps: np.ndarray
    w_j: np.ndarray
    numerics: Any
    physiology: Any
    rider: Rider
    rider_numbers_of: Callable[[Rider], Any]
    pieces_of: Callable[[Rider], Any]
    full_tank_start: bool


def _step_costs(path: PathCosts, pieces: Any, rider: Any, physiology: Any, delta_w: float = 0.0):
    from pacinglab.solver.dp import path_step_costs

    out = np.empty(path.power_w.size)
    path_step_costs(
        path.cost_s,
        path.v_low_mps,
        path.v_spacing_mps,
        float(path.w_spacing_j),
        path.power_w,
        path.speed_mps,
        path.w_j,
        float(delta_w),
        pieces,
        rider,
        physiology,
        path.numerics,
        out,
    )
    return out


def _centred(more: np.ndarray, less: np.ndarray, step: float) -> np.ndarray:
    """Per-step centred differences; 0 where either side is infeasible."""
    from pacinglab.solver.dp import FEASIBLE_BELOW_S

    finite = (more < FEASIBLE_BELOW_S) & (less < FEASIBLE_BELOW_S)
    return np.where(finite, (more - less) / (2.0 * step), 0.0)


def sensitivities(path: PathCosts) -> dict[str, float]:
    """∂T/∂θ (s per unit of θ) of every parameter of `PARAMETERS` (module docstring); NaN for a
    parameter the athlete has no value of (alpha or a recovery model unknown)."""

    base_pieces = path.pieces_of(path.rider)
    base_rider = path.rider_numbers_of(path.rider)
    physiology = path.physiology
    found: dict[str, float] = {}
    for name in PHYSIOLOGY_PARAMETERS:
        value = float(getattr(physiology, name))
        if not math.isfinite(value):
            found[name] = math.nan
            continue
        if name == "awc_j":
            found[name] = _capacity_slope(path)
            continue
        step = RELATIVE_STEP * max(abs(value), 1e-9)
        more = physiology._replace(**{name: value + step})
        less = physiology._replace(**{name: value - step})
        per_step = _centred(
            _step_costs(path, base_pieces, base_rider, more),
            _step_costs(path, base_pieces, base_rider, less),
            step,
        )
        found[name] = float(np.sum(per_step))
    for name in RIDER_PARAMETERS:
        value = float(getattr(path.rider, name))
        step = RELATIVE_STEP * value
        riders = [
            dataclasses.replace(path.rider, **{name: value + sign * step}) for sign in (1.0, -1.0)
        ]
        more, less = (
            _step_costs(path, path.pieces_of(rider), path.rider_numbers_of(rider), physiology)
            for rider in riders
        )
        found[name] = float(np.sum(_centred(more, less, step)))
    return found


def _capacity_slope(path: PathCosts) -> float:
    """∂T/∂AWC: a larger tank holds more W' from the last edge where the tank is full (the
    start, with a full tank; or where a recovery fills it) to the finish, so it is worth what a
    joule of W' is worth there, ∂J_k/∂w at that edge (Eq. 20's λ₃); 0 when the tank is never
    full (the capacity never binds)."""
    from pacinglab.solver.dp import slope_in_w_at

    awc_j = float(path.physiology.awc_j)
    full = np.flatnonzero(path.w_j >= awc_j * (1.0 - 1e-9) - 1e-9)
    if not path.full_tank_start:
        full = full[full > 0]
    if full.size == 0:
        return 0.0
    k = int(full[-1])
    if k >= path.power_w.size:
        return 0.0
    slope = slope_in_w_at(
        path.cost_s[k],
        float(path.speed_mps[k]),
        float(path.w_j[k]),
        float(path.v_low_mps[k]),
        float(path.v_spacing_mps[k]),
        float(path.w_spacing_j),
    )
    return float(slope) if math.isfinite(slope) else 0.0


def uncertainties_of(
    profile: Any, rider: Rider, *, cda_sd_pct: float, mass_sd_kg: float, crr_sd_pct: float
) -> Uncertainties:
    """The σ of each parameter: the profile's standard errors (None: 0, a value typed in) and
    the rider's stated ones, in the units of `Uncertainties`."""

    def se(name: str) -> float:
        value = getattr(profile, name, None)
        return 0.0 if value is None else float(value)

    return Uncertainties(
        cp_w=se("cp_se_w"),
        awc_j=se("awc_se_j"),
        alpha_per_s=se("alpha_se_per_s"),
        recovery_a=se("recovery_a_se"),
        recovery_b_w=se("recovery_b_se_w"),
        cda_m2=rider.cda_m2 * float(cda_sd_pct) / 100.0,
        total_mass_kg=float(mass_sd_kg),
        crr=rider.crr * float(crr_sd_pct) / 100.0,
    )
