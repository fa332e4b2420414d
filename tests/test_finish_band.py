"""The finish band (`pacinglab.solver.uncertainty`): σ_T² = Σ (∂T/∂θ·σ_θ)², with each ∂T/∂θ
read from the solve's own cost-to-go, checked against what-if re-solves of the changed problem.

The re-solves are the reference: (T(θ + h) − T(θ − h)) / 2h over ±5 % of each parameter, which
the band's slope must meet within 20 % of itself plus the solve's resolution spread over the
step (resolution / 2h: the DP's finish is that sure,
`pacinglab.solver.sensitivity.resolution_s`)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from pacinglab.athlete_profile import AthleteProfile
from pacinglab.solver.sensitivity import resolution_s
from pacinglab.solver.solve import solve
from pacinglab.solver.uncertainty import (
    PARAMETERS,
    Uncertainties,
    band_of,
    uncertainties_of,
)

from support.course_rides import SUB_14
from support.plan_courses import PLAN_RIDER, plan_course

HILLY = plan_course("hilly", 10000.0)
STEP = 0.05


def test_the_band_adds_the_terms_in_quadrature() -> None:
    """Three terms of 3, 4 and 12 s give σ = 13 s (3² + 4² + 12² = 13²); a parameter without a
    finite slope (no recovery model) adds nothing, and the sign of a slope does not matter."""
    band = band_of(
        1000.0,
        {"cp_w": 242.0, "cda_m2": 0.3, "total_mass_kg": 78.0},
        {"cp_w": -1.5, "cda_m2": 400.0, "total_mass_kg": 6.0, "recovery_a": math.nan},
        Uncertainties(cp_w=2.0, cda_m2=0.01, total_mass_kg=2.0, recovery_a=0.01),
    )
    assert band.sigma_s == pytest.approx(13.0)
    assert (band.low_s, band.high_s) == pytest.approx((987.0, 1013.0))
    seconds = {term.parameter: term.seconds for term in band.terms}
    assert seconds["cp_w"] == pytest.approx(3.0)
    assert seconds["recovery_a"] == 0.0
    assert [term.parameter for term in band.terms] == list(PARAMETERS)


def test_standard_errors_come_from_the_profile_and_the_rider_from_the_options() -> None:
    """A value typed in has no standard error (None: taken as known); CdA and Crr are given as
    percentages of the rider's own values, the mass in kg."""
    profile = AthleteProfile(name="S14", cp_w=242.0, awc_j=7841.0, cp_se_w=3.5, awc_se_j=None)
    found = uncertainties_of(profile, PLAN_RIDER, cda_sd_pct=3.0, mass_sd_kg=1.0, crr_sd_pct=10.0)
    assert found.cp_w == 3.5
    assert found.awc_j == 0.0
    assert found.cda_m2 == pytest.approx(0.3 * 0.03)
    assert found.crr == pytest.approx(0.004 * 0.10)
    assert found.total_mass_kg == 1.0


@pytest.fixture(scope="module")
def base():
    return solve(HILLY, PLAN_RIDER, SUB_14, uncertainties=Uncertainties())


def test_no_uncertainty_gives_a_band_of_no_width(base) -> None:
    assert base.finish_band_s == (base.total_time_s, base.total_time_s)
    assert base.finish_uncertainty["sigma_s"] == 0.0
    assert all(term["seconds"] == 0.0 for term in base.finish_uncertainty["terms"])


@pytest.mark.parametrize(
    "name", ["cp_w", "awc_j", "recovery_b_w", "cda_m2", "total_mass_kg", "crr"]
)  # fmt: skip
def test_each_slope_agrees_with_re_solves(base, name: str) -> None:
    """On a hilly 10 km course (climbs of 2.5 km at 5 %), Table II subject 14: measured at
    these steps, cp −2.42 vs −2.92 s/W (the re-solves lopsided, −42.5/+28.3 s), AWC −0.0030 vs
    −0.0032 s/J, b 1.07 vs 0.94 s/W, CdA 878 vs 880 s/m², mass 3.97 vs 3.99 s/kg, Crr 11600
    vs 11660 s."""
    slopes = {term["parameter"]: term["s_per_unit"] for term in base.finish_uncertainty["terms"]}
    if name in ("cda_m2", "total_mass_kg", "crr"):
        value = getattr(PLAN_RIDER, name)
        step = STEP * value
        finishes = [
            solve(HILLY, dataclasses.replace(PLAN_RIDER, **{name: value + sign * step}), SUB_14)
            for sign in (1.0, -1.0)
        ]
    else:
        value = getattr(SUB_14, name)
        step = STEP * value
        finishes = [
            solve(HILLY, PLAN_RIDER, dataclasses.replace(SUB_14, **{name: value + sign * step}))
            for sign in (1.0, -1.0)
        ]
    re_solved = (finishes[0].total_time_s - finishes[1].total_time_s) / (2.0 * step)
    tolerance = 0.2 * abs(re_solved) + resolution_s(base) / (2.0 * step)
    assert slopes[name] == pytest.approx(re_solved, abs=tolerance)
    assert math.copysign(1.0, slopes[name]) == math.copysign(1.0, re_solved)


def test_the_band_is_centred_on_the_finish_and_as_wide_as_its_terms() -> None:
    """The solution's band is total_time_s ± σ, σ the quadrature of the terms it lists."""
    solution = solve(
        HILLY,
        PLAN_RIDER,
        SUB_14,
        uncertainties=Uncertainties(cp_w=4.0, cda_m2=0.009, total_mass_kg=1.0),
    )
    sigma = math.sqrt(sum(term["seconds"] ** 2 for term in solution.finish_uncertainty["terms"]))
    low, high = solution.finish_band_s
    assert (high - low) / 2.0 == pytest.approx(sigma)
    assert (high + low) / 2.0 == pytest.approx(solution.total_time_s)
    assert sigma > 5.0  # 4 W of CP alone is worth about 10 s here (the slope above)


def test_the_paper_grid_and_a_held_finish_have_no_band_and_say_why() -> None:
    flat = plan_course("flat", 4000.0)
    paper = solve(flat, PLAN_RIDER, SUB_14, preset="paper", uncertainties=Uncertainties(cp_w=4))
    assert paper.finish_band_s is None
    assert any("no finish band on the paper's grid" in note for note in paper.notes)
    fastest = solve(flat, PLAN_RIDER, SUB_14).total_time_s
    held = solve(
        flat, PLAN_RIDER, SUB_14, target_time_s=fastest + 20.0, uncertainties=Uncertainties(cp_w=4)
    )
    assert held.finish_band_s is None
    assert any("no finish band: the plan is held" in note for note in held.notes)
