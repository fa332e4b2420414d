"""Eq. (9) and (10) against closed forms, the ISA table and an independent cubic solver."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import (
    acceleration_mps2,
    air_density_kg_m3,
    energy_rate_w,
    physiology_numbers,
    power_limit_w,
    recovery_coefficients,
    rider_numbers,
    section_forces,
    steady_speed_from_forces_mps,
    steady_speed_mps,
    terminal_speed_mps,
)
from pacinglab.physics.parameters import (
    GRAVITY_M_S2,
    TRAINER_RESISTANCE_N,
    Conditions,
    Physiology,
    Rider,
)
from pacinglab.physiology.energy import energy_rates_from_power_w

from support.subjects import TABLE_II

RIDER = Rider(total_mass_kg=80.0, cda_m2=0.32, crr=0.004)
STILL = Conditions()
DRAG_KG_M = 0.5 * RIDER.air_density_kg_m3 * RIDER.cda_m2


def slope_force_n(grade: float, rider: Rider = RIDER) -> float:
    theta = math.atan(grade)
    return rider.total_mass_kg * GRAVITY_M_S2 * (math.sin(theta) + rider.crr * math.cos(theta))


# ---------------------------------------------------------------- air density


@pytest.mark.parametrize(
    ("altitude_m", "table_kg_m3"),
    # U.S. Standard Atmosphere 1976 table at geometric altitude, densities to 4 digits.
    [(0.0, 1.2250), (1000.0, 1.1117), (2000.0, 1.0066), (3000.0, 0.9093)],
)
def test_air_density_matches_the_isa_table(altitude_m: float, table_kg_m3: float) -> None:
    # The table is rounded to 4 significant digits: half a unit in the last place is < 5e-5.
    assert air_density_kg_m3(altitude_m) == pytest.approx(table_kg_m3, abs=5e-5)


def test_air_density_at_a_given_temperature_follows_the_ideal_gas_law() -> None:
    # Same pressure (sea level), 30 °C instead of 15 °C: ρ scales with 288.15 / 303.15.
    expected = air_density_kg_m3(0.0) * 288.15 / 303.15
    assert air_density_kg_m3(0.0, temperature_c=30.0) == pytest.approx(expected, rel=1e-14)


def test_air_density_refuses_altitudes_outside_the_troposphere() -> None:
    with pytest.raises(InputError, match="troposphere"):
        air_density_kg_m3(12000.0)


# ---------------------------------------------------------------- Eq. (9)


def test_acceleration_is_the_papers_eq_9_with_unit_efficiency_and_no_inertia() -> None:
    u, v, grade = 300.0, 9.0, 0.03
    theta = math.atan(grade)
    m = RIDER.total_mass_kg
    paper = (
        u / (m * v)
        - GRAVITY_M_S2 * (math.sin(theta) + RIDER.crr * math.cos(theta))
        - RIDER.cda_m2 * RIDER.air_density_kg_m3 * v**2 / (2 * m)
    )
    assert acceleration_mps2(u, v, grade, RIDER) == pytest.approx(paper, rel=1e-14)


def test_efficiency_and_wheel_inertia_scale_power_and_mass() -> None:
    rider = Rider(
        total_mass_kg=80.0,
        cda_m2=0.32,
        crr=0.004,
        drivetrain_efficiency=0.97,
        wheel_inertia_kg_m2=0.14,
    )
    u, v = 250.0, 10.0
    net_n = 0.97 * u / v - slope_force_n(0.0, rider) - DRAG_KG_M * v**2
    expected = net_n / (80.0 + 0.14 / 0.335**2)
    assert acceleration_mps2(u, v, 0.0, rider) == pytest.approx(expected, rel=1e-14)


def test_headwind_equal_to_the_speed_doubles_the_air_speed() -> None:
    v = 10.0
    still = acceleration_mps2(0.0, v, 0.0, RIDER)
    wind = Conditions(wind_speed_mps=v, wind_from_deg=90.0)
    # Riding east (heading 90°) into a wind from the east: drag ½ρCdA(2v)² = 4× the still drag.
    headwind = acceleration_mps2(0.0, v, 0.0, RIDER, wind, heading_deg=90.0)
    assert (still - headwind) * RIDER.total_mass_kg == pytest.approx(
        3 * DRAG_KG_M * v**2, rel=1e-13
    )
    # Riding west with the same wind behind: air speed 0, no drag at all.
    tailwind = acceleration_mps2(0.0, v, 0.0, RIDER, wind, heading_deg=270.0)
    assert tailwind * RIDER.total_mass_kg == pytest.approx(-slope_force_n(0.0), rel=1e-13)
    # A crosswind (from the north while riding east) has no component along the road.
    cross = Conditions(wind_speed_mps=v, wind_from_deg=0.0)
    assert acceleration_mps2(0.0, v, 0.0, RIDER, cross, heading_deg=90.0) == pytest.approx(
        still, rel=1e-13
    )


def test_a_tailwind_stronger_than_the_rider_pushes() -> None:
    v = 5.0
    wind = Conditions(wind_speed_mps=2 * v, wind_from_deg=180.0)
    # Heading north, wind from the south at 2v: air speed −v, drag −½ρCdA·v² (a push).
    a = acceleration_mps2(0.0, v, 0.0, RIDER, wind, heading_deg=0.0)
    assert a * RIDER.total_mass_kg == pytest.approx(
        DRAG_KG_M * v**2 - slope_force_n(0.0), rel=1e-13
    )


def test_trainer_has_no_drag_no_downhill_push_and_the_calibrated_resistance() -> None:
    trainer = Conditions(trainer=True)
    v, u = 8.0, 200.0
    # Downhill −5 %: gravity is dropped, rolling resistance stays, 15.5 N is added (footnote 2).
    theta = math.atan(-0.05)
    rolling_n = RIDER.total_mass_kg * GRAVITY_M_S2 * RIDER.crr * math.cos(theta)
    expected = (u / v - rolling_n - TRAINER_RESISTANCE_N) / RIDER.total_mass_kg
    assert acceleration_mps2(u, v, -0.05, RIDER, trainer) == pytest.approx(expected, rel=1e-14)


# ---------------------------------------------------------------- steady and terminal speed


@pytest.mark.parametrize("grade", [-0.08, -0.02, 0.0, 0.01, 0.05, 0.12, 0.25])
@pytest.mark.parametrize("power_w", [20.0, 150.0, 300.0, 600.0])
def test_steady_speed_is_the_positive_root_of_the_cubic(grade: float, power_w: float) -> None:
    # η·u = F·v + ½ρCdA·v³: numpy's companion-matrix roots are accurate to ~1e-14 relative.
    roots = np.roots([DRAG_KG_M, 0.0, slope_force_n(grade), -power_w])
    positive = roots[(np.abs(roots.imag) < 1e-9) & (roots.real > 0)].real
    assert positive.size == 1
    assert steady_speed_mps(power_w, grade, RIDER) == pytest.approx(positive[0], rel=1e-12)


@pytest.mark.parametrize("wind_from_deg", [0.0, 45.0, 180.0, 300.0])
def test_steady_speed_in_wind_balances_the_forces(wind_from_deg: float) -> None:
    wind = Conditions(wind_speed_mps=6.0, wind_from_deg=wind_from_deg)
    v = steady_speed_mps(250.0, 0.01, RIDER, wind, heading_deg=20.0)
    # dv/dt = 0 at the root: |a| is round-off, ~1e-15 of the force terms (~30 N / 80 kg).
    assert abs(acceleration_mps2(250.0, v, 0.01, RIDER, wind, heading_deg=20.0)) < 1e-12


def test_a_headwind_slows_and_a_tailwind_speeds_the_steady_rider() -> None:
    still = steady_speed_mps(250.0, 0.0, RIDER)
    head = steady_speed_mps(250.0, 0.0, RIDER, Conditions(5.0, 0.0), heading_deg=0.0)
    tail = steady_speed_mps(250.0, 0.0, RIDER, Conditions(5.0, 180.0), heading_deg=0.0)
    assert head < still < tail


def test_wind_is_left_out_without_a_heading() -> None:
    windy = Conditions(wind_speed_mps=8.0)
    assert steady_speed_mps(250.0, 0.0, RIDER, windy) == steady_speed_mps(250.0, 0.0, RIDER)


def test_trainer_steady_speed_is_power_over_the_constant_resistance() -> None:
    trainer = Conditions(trainer=True)
    rider = Rider(total_mass_kg=75.0, cda_m2=0.3, crr=0.005, drivetrain_efficiency=0.97)
    for grade in (-0.06, 0.0, 0.04):
        theta = math.atan(grade)
        force = (
            75.0 * GRAVITY_M_S2 * (max(math.sin(theta), 0.0) + 0.005 * math.cos(theta))
            + TRAINER_RESISTANCE_N
        )
        # No drag, so the balance is linear in v: η·u / F, exact up to round-off.
        assert steady_speed_mps(200.0, grade, rider, trainer) == pytest.approx(
            0.97 * 200.0 / force, rel=1e-15
        )


def test_terminal_speed_downhill_is_the_drag_balance() -> None:
    grade = -0.06
    expected = math.sqrt(-slope_force_n(grade) / DRAG_KG_M)
    assert terminal_speed_mps(grade, RIDER) == pytest.approx(expected, rel=1e-15)
    # Uphill or on a trainer, nothing keeps a coasting rider going.
    assert terminal_speed_mps(0.03, RIDER) == 0.0
    assert terminal_speed_mps(grade, RIDER, Conditions(trainer=True)) == 0.0


def test_terminal_speed_in_a_tailwind_exceeds_the_wind() -> None:
    # Flat, tailwind 12 m/s: air speed −√(F/½ρCdA), so v = 12 − √(F/½ρCdA).
    wind = Conditions(wind_speed_mps=12.0, wind_from_deg=180.0)
    expected = 12.0 - math.sqrt(slope_force_n(0.0) / DRAG_KG_M)
    assert terminal_speed_mps(0.0, RIDER, wind, heading_deg=0.0) == pytest.approx(
        expected, rel=1e-14
    )


def test_section_forces_use_the_course_rolling_resistance_and_heading() -> None:
    course = Course(
        distance_m=np.array([0.0, 100.0, 300.0]),
        elevation_m=np.array([0.0, 2.0, 2.0]),
        heading_deg=np.array([0.0, 180.0]),
        crr=np.array([0.004, 0.012]),
    )
    forces = section_forces(course, RIDER, Conditions(wind_speed_mps=3.0, wind_from_deg=0.0))
    theta = math.atan(0.02)
    expected_0 = RIDER.total_mass_kg * GRAVITY_M_S2 * (math.sin(theta) + 0.004 * math.cos(theta))
    assert forces.resistance_n == pytest.approx(
        [expected_0, RIDER.total_mass_kg * GRAVITY_M_S2 * 0.012]
    )
    assert forces.headwind_mps == pytest.approx([3.0, -3.0])
    # ½·rho·CdA = 0.5 · 1.225 · 0.32 = 0.196 kg/m on every section
    assert forces.drag_factor_kg_m == pytest.approx([0.196, 0.196], rel=1e-12)
    assert forces.wind_ignored is False
    bare = Course(distance_m=course.distance_m, elevation_m=course.elevation_m)
    assert section_forces(bare, RIDER, Conditions(wind_speed_mps=3.0)).wind_ignored


def test_bad_rider_numbers_are_refused() -> None:
    with pytest.raises(InputError, match="mass"):
        steady_speed_mps(200.0, 0.0, Rider(total_mass_kg=0.0, cda_m2=0.3, crr=0.004))
    with pytest.raises(InputError, match="efficiency"):
        steady_speed_mps(
            200.0, 0.0, Rider(total_mass_kg=80.0, cda_m2=0.3, crr=0.004, drivetrain_efficiency=1.2)
        )
    with pytest.raises(InputError, match="power"):
        steady_speed_mps(-1.0, 0.0, RIDER)


# ---------------------------------------------------------------- Eq. (10) and Eq. (5)

SUB_6 = Physiology(**TABLE_II[6])


def test_energy_rate_above_cp_is_the_excess_power() -> None:
    assert energy_rate_w(400.0, 5000.0, SUB_6) == pytest.approx(-(400.0 - 269.0), abs=1e-12)
    assert energy_rate_w(269.0, 5000.0, SUB_6) == 0.0


def test_energy_rate_below_cp_uses_the_adjusted_power() -> None:
    # Sub 6: CP − (a·u + b) = 269 − (0.1072·100 + 237.5) = 20.78 W at 100 W.
    assert energy_rate_w(100.0, 5000.0, SUB_6) == pytest.approx(20.78, abs=1e-12)
    symmetric = Physiology(cp_w=269.0, awc_j=12030.0)
    assert energy_rate_w(100.0, 5000.0, symmetric) == pytest.approx(169.0, abs=1e-12)


def test_a_full_tank_does_not_refill_but_still_drains() -> None:
    assert energy_rate_w(100.0, SUB_6.awc_j, SUB_6) == 0.0
    assert energy_rate_w(300.0, SUB_6.awc_j, SUB_6) == pytest.approx(-31.0, abs=1e-12)


def test_power_limit_is_cp_plus_alpha_w_and_the_peak() -> None:
    # Eq. (5), Sub 6: 269 + 0.037·12030 = 714.11 W with a full tank.
    assert power_limit_w(12030.0, SUB_6) == pytest.approx(714.11, abs=1e-9)
    capped = Physiology(**TABLE_II[6], max_power_w=650.0)
    assert power_limit_w(12030.0, capped) == 650.0
    assert power_limit_w(0.0, capped) == 269.0
    assert power_limit_w(100.0, Physiology(cp_w=269.0, awc_j=12030.0)) == math.inf


def test_one_energy_balance_for_arrays_and_the_kernels_named_numbers():
    # Eq. (10) for Table II subject 14 (CP 242 W, a 0.0772, b 222.5 W): 300 W spends 58 J/s;
    # 100 W recovers 242 − (7.72 + 222.5) = 11.78 J/s; at CP the rate is 0.
    rates = energy_rates_from_power_w(np.array([300.0, 100.0, 242.0]), 242.0, 0.0772, 222.5)
    np.testing.assert_allclose(rates, [-58.0, 11.78, 0.0], atol=1e-12)
    numbers = physiology_numbers(Physiology(cp_w=242.0, awc_j=7841.0))
    assert math.isnan(numbers.alpha_per_s) and numbers.max_power_w == math.inf
    assert (numbers.recovery_a, numbers.recovery_b_w) == (1.0, 0.0)
    assert (numbers.limit_margin_w, numbers.reserve_j) == (0.0, 0.0)
    bike = rider_numbers(
        Rider(total_mass_kg=78.0, cda_m2=0.3, crr=0.004, drivetrain_efficiency=0.97)
    )
    assert bike.efficiency == 0.97 and bike.effective_mass_kg == 78.0


def test_a_full_tank_does_not_refill_even_slowly() -> None:
    # Sub 14 at 240 W recovers CP − (a·240 + b) = 242 − 241.03 = 0.97 W: none of it with a full
    # tank, all of it with 1 J missing.
    sub_14 = Physiology(**TABLE_II[14])
    assert energy_rate_w(240.0, sub_14.awc_j, sub_14) == 0.0
    assert energy_rate_w(240.0, sub_14.awc_j - 1.0, sub_14) == pytest.approx(0.9720, abs=1e-12)


@pytest.mark.parametrize(
    ("altitude_m", "temperature_c", "pressure_pa"),
    [(-500.0, -60.0, 80000.0), (11000.0, 60.0, 110000.0)],
)
def test_air_density_accepts_the_ends_of_its_ranges(altitude_m, temperature_c, pressure_pa):
    # ρ = p·M/(R·T) at the given temperature: the ends of the documented ranges are usable.
    expected = (
        air_density_kg_m3(altitude_m, sea_level_pressure_pa=pressure_pa)
        * (288.15 - 0.0065 * 6356766.0 * altitude_m / (6356766.0 + altitude_m))
        / (temperature_c + 273.15)
    )
    density = air_density_kg_m3(altitude_m, temperature_c, pressure_pa)
    assert density == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ((-501.0,), "altitude -501.0 m is outside"),
        ((0.0, None, 79999.0), r"sea-level pressure 79999.0 Pa is implausible; give it in Pa"),
        ((0.0, None, 110001.0), "sea-level pressure 110001.0 Pa"),
        ((0.0, None, math.nan), "sea-level pressure nan Pa"),
        ((0.0, 60.5), "air temperature 60.5 °C is implausible; give it in °C"),
        ((0.0, -60.5), "air temperature -60.5 °C"),
        ((0.0, math.inf), "air temperature inf °C"),
    ],
)
def test_air_density_refuses_implausible_weather(arguments, message) -> None:
    with pytest.raises(InputError, match=message):
        air_density_kg_m3(*arguments)


def test_acceleration_needs_a_positive_speed() -> None:
    # At 0.5 m/s Eq. (9) is finite (η·u/v = 600 N at 300 W); at 0 m/s it has no value.
    assert math.isfinite(acceleration_mps2(300.0, 0.5, 0.0, RIDER))
    with pytest.raises(InputError, match=r"speed is 0.0 m/s; Eq. \(9\) needs a positive speed"):
        acceleration_mps2(300.0, 0.0, 0.0, RIDER)


def test_a_rolling_resistance_given_replaces_the_riders() -> None:
    # A course's own Crr (a gravel section) is used in place of the rider's in Eq. (9).
    gravel = Rider(total_mass_kg=RIDER.total_mass_kg, cda_m2=RIDER.cda_m2, crr=0.012)
    assert acceleration_mps2(300.0, 8.0, 0.02, RIDER, crr=0.012) == pytest.approx(
        acceleration_mps2(300.0, 8.0, 0.02, gravel), rel=1e-14
    )
    assert steady_speed_mps(300.0, 0.02, RIDER, crr=0.012) == pytest.approx(
        steady_speed_mps(300.0, 0.02, gravel), rel=1e-14
    )
    assert terminal_speed_mps(-0.05, RIDER, crr=0.012) == pytest.approx(
        terminal_speed_mps(-0.05, gravel), rel=1e-14
    )
    assert terminal_speed_mps(-0.05, RIDER, crr=0.012) < terminal_speed_mps(-0.05, RIDER)


def test_steady_speed_without_drag_or_at_a_trickle_of_power() -> None:
    # No drag: η·u / R (200 W against 0.5 N is 400 m/s), ∞ against nothing. At 0.5 W the rider
    # still creeps forward at the cubic's positive root (not the 0 m/s of coasting).
    assert steady_speed_from_forces_mps(200.0, 1.0, 0.5, 0.0, 0.0) == pytest.approx(400.0)
    assert steady_speed_from_forces_mps(200.0, 1.0, 0.0, 0.0, 0.0) == math.inf
    roots = np.roots([DRAG_KG_M, 0.0, slope_force_n(0.0), -0.5])
    creep = roots[(np.abs(roots.imag) < 1e-9) & (roots.real > 0)].real[0]
    assert steady_speed_mps(0.5, 0.0, RIDER) == pytest.approx(creep, rel=1e-12)


def test_section_forces_on_a_trainer() -> None:
    # Footnote 2: no drag and no wind; gravity counts uphill only, plus the 15.5 N constant.
    course = Course(
        distance_m=np.array([0.0, 100.0, 200.0]),
        elevation_m=np.array([0.0, 3.0, 0.0]),
        crr=np.array([0.004, 0.006]),
    )
    forces = section_forces(course, RIDER, Conditions(trainer=True, wind_speed_mps=5.0))
    theta = math.atan(0.03)
    gravity_n = RIDER.total_mass_kg * GRAVITY_M_S2
    expected_n = [
        gravity_n * (math.sin(theta) + 0.004 * math.cos(theta)) + TRAINER_RESISTANCE_N,
        gravity_n * 0.006 * math.cos(theta) + TRAINER_RESISTANCE_N,
    ]
    assert forces.resistance_n == pytest.approx(expected_n, rel=1e-12)
    np.testing.assert_array_equal(forces.drag_factor_kg_m, [0.0, 0.0])
    np.testing.assert_array_equal(forces.headwind_mps, [0.0, 0.0])
    assert forces.wind_ignored is False  # a trainer has no wind to ignore


def test_a_course_with_the_wrong_number_of_values_is_refused() -> None:
    distance_m, elevation_m = np.array([0.0, 100.0, 200.0]), np.zeros(3)
    with pytest.raises(InputError, match="course has 2 sections but 3 rolling-resistance values"):
        section_forces(
            Course(distance_m=distance_m, elevation_m=elevation_m, crr=np.full(3, 0.004)),
            RIDER,
            STILL,
        )
    with pytest.raises(InputError, match="course has 2 sections but 1 headings"):
        section_forces(
            Course(distance_m=distance_m, elevation_m=elevation_m, heading_deg=np.zeros(1)),
            RIDER,
            Conditions(wind_speed_mps=1.0),
        )


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"cda_m2": -0.1}, r"CdA is -0.1 m²; give a drag area ≥ 0 \(about 0.2-0.4 m²\)"),
        ({"cda_m2": math.nan}, "CdA is nan m²"),
        ({"crr": -0.001}, r"rolling resistance Crr is -0.001; give Crr ≥ 0 \(about 0.004\)"),
        ({"crr": math.inf}, "rolling resistance Crr is inf"),
        ({"drivetrain_efficiency": 0.0}, r"drivetrain efficiency is 0.0; give a value in \(0, 1\]"),
        ({"air_density_kg_m3": 0.0}, "air density is 0.0 kg/m³; give a positive one"),
        ({"air_density_kg_m3": math.nan}, "air density is nan kg/m³"),
        ({"wheel_radius_m": 0.0}, "wheel inertia must be ≥ 0 kg·m² and the wheel radius positive"),
        ({"wheel_inertia_kg_m2": -0.1}, "wheel inertia must be ≥ 0 kg·m²"),
    ],
)
def test_each_unusable_rider_number_is_named(changes, message) -> None:
    rider = Rider(**{"total_mass_kg": 80.0, "cda_m2": 0.32, "crr": 0.004, **changes})
    with pytest.raises(InputError, match=message):
        section_forces(
            Course(distance_m=np.array([0.0, 100.0]), elevation_m=np.zeros(2)), rider, STILL
        )


def test_zero_drag_and_rolling_resistance_are_usable() -> None:
    # CdA = 0 and Crr = 0 are the ends of their ranges (a vacuum, a perfect tyre): on the flat
    # the only force left is drag or rolling resistance alone.
    flat = Course(distance_m=np.array([0.0, 100.0]), elevation_m=np.zeros(2))
    no_drag = Rider(total_mass_kg=80.0, cda_m2=0.0, crr=0.004)
    assert section_forces(flat, no_drag, STILL).drag_factor_kg_m[0] == 0.0
    no_rolling = Rider(total_mass_kg=80.0, cda_m2=0.32, crr=0.0)
    assert section_forces(flat, no_rolling, STILL).resistance_n[0] == 0.0


def test_a_rider_of_half_a_kilogram_in_air_of_half_the_density_is_usable() -> None:
    """Mass and air density need only be positive (0 is refused above): 0.5 kg and 0.5 kg/m³
    pass, and drag is ½·0.5·0.32 = 0.08 kg/m."""
    rider = Rider(total_mass_kg=0.5, cda_m2=0.32, crr=0.004, air_density_kg_m3=0.5)
    flat = Course(distance_m=np.array([0.0, 100.0]), elevation_m=np.zeros(2))
    forces = section_forces(flat, rider, STILL)
    assert forces.drag_factor_kg_m[0] == pytest.approx(0.08, rel=1e-12)
    assert forces.resistance_n[0] == pytest.approx(0.5 * GRAVITY_M_S2 * 0.004, rel=1e-12)


@pytest.mark.parametrize(
    ("a", "b_w", "expected"),
    [(0.5, None, (1.0, 0.0)), (None, 100.0, (1.0, 0.0)), (0.5, 100.0, (0.5, 100.0))],
)
def test_half_a_recovery_model_is_no_recovery_model(a, b_w, expected) -> None:
    """Eq. (4) needs both a and b; with either missing recovery is the symmetric P_adj = P."""
    physiology = Physiology(cp_w=242.0, awc_j=7841.0, recovery_a=a, recovery_b_w=b_w)
    assert recovery_coefficients(physiology) == expected
