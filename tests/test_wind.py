"""The headwind along a course and the "feels like" grade and elevation (pacinglab.physics.wind)."""

import json
import math

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.course import Course, course_from_track
from pacinglab.physics.dynamics import drag_force_n, resistance_from_grade_n
from pacinglab.physics.parameters import GRAVITY_M_S2, Conditions, Rider
from pacinglab.physics.wind import feels_like, feels_like_grade, feels_like_of_plan

RIDER = Rider(total_mass_kg=80.0, cda_m2=0.3, crr=0.004, air_density_kg_m3=1.2)


def _hilly_course(heading_deg=None):
    distance_m = np.arange(0.0, 2001.0, 100.0)
    elevation_m = 50.0 + 20.0 * np.sin(distance_m / 300.0)
    heading = None if heading_deg is None else np.full(distance_m.size - 1, heading_deg)
    return Course(distance_m=distance_m, elevation_m=elevation_m, heading_deg=heading)


def test_zero_wind_feels_like_the_grade_exactly():
    # No wind: the extra drag (v + 0)·|v + 0| − v² is 0, so θ_eq = θ; the value is the grade itself.
    course = _hilly_course(heading_deg=90.0)
    felt = feels_like(course, RIDER, Conditions(), 9.0)
    assert np.array_equal(felt.feels_like_grade, felt.grade)
    assert np.array_equal(felt.headwind_mps, np.zeros(20))
    np.testing.assert_allclose(felt.feels_like_elevation_m, course.elevation_m, atol=1e-9)
    summary = felt.summary()
    assert summary["feels_like_climbing_m"] == pytest.approx(summary["climbing_m"], abs=1e-9)


def test_tailwind_at_the_riders_speed_removes_the_drag():
    # w = −v: no air speed, no drag; on a flat road with Crr = 0 the still-air equivalent must
    # take the drag ½ρCdA·v² away from gravity: sin θ_eq = −½ρCdA·v² / (m·g).
    rider = Rider(total_mass_kg=80.0, cda_m2=0.3, crr=0.0, air_density_kg_m3=1.2)
    v = 10.0
    sin_eq = -0.5 * 1.2 * 0.3 * v**2 / (80.0 * GRAVITY_M_S2)  # −18 N / 784.532 N
    assert sin_eq == pytest.approx(-0.0229436, rel=1e-5)
    expected = math.tan(math.asin(sin_eq))
    assert float(feels_like_grade(0.0, -v, v, rider)) == pytest.approx(expected, rel=1e-12)
    # With rolling resistance and a 3 % grade: S = sin θ + Crr·cos θ − ½ρCdA·v²/(m·g).
    theta = math.atan(0.03)
    s = math.sin(theta) + 0.004 * math.cos(theta) + sin_eq
    phi = math.atan(0.004)
    expected = math.tan(math.asin(s / math.sqrt(1 + 0.004**2)) - phi)
    assert float(feels_like_grade(0.03, -v, v, RIDER)) == pytest.approx(expected, rel=1e-12)


def test_headwind_on_a_flat_road_by_hand():
    # ρ = 1.2, CdA = 0.3, m = 80 kg, Crr = 0, v = 10 m/s into w = 5 m/s:
    # extra drag = 0.18·(15² − 10²) = 22.5 N; sin θ_eq = 22.5 / (80·9.80665) = 0.0286795;
    # grade = tan θ_eq = 0.0286913.
    rider = Rider(total_mass_kg=80.0, cda_m2=0.3, crr=0.0, air_density_kg_m3=1.2)
    sin_eq = 22.5 / (80.0 * 9.80665)
    grade = sin_eq / math.sqrt(1.0 - sin_eq**2)
    assert grade == pytest.approx(0.0286913, rel=1e-5)
    assert float(feels_like_grade(0.0, 5.0, 10.0, rider)) == pytest.approx(grade, rel=1e-12)


def test_the_feels_like_grade_costs_the_same_power_in_still_air():
    # Round trip through Eq. (9)'s own kernels: at the feels-like grade in still air the
    # resistance at speed v equals that of the real grade in the wind (so does the power, F·v).
    grades = np.array([-0.06, -0.02, 0.0, 0.04, 0.1])
    for wind in (-12.0, -4.0, 3.0, 8.0):
        felt = feels_like_grade(grades, wind, 8.0, RIDER)
        for grade, equivalent in zip(grades, felt, strict=True):
            k = 0.5 * 1.2 * 0.3
            windy = resistance_from_grade_n(grade, 80.0, 0.004, False, 0.0) + drag_force_n(
                8.0, k, wind
            )
            still = resistance_from_grade_n(equivalent, 80.0, 0.004, False, 0.0) + drag_force_n(
                8.0, k, 0.0
            )
            assert still == pytest.approx(windy, rel=1e-12, abs=1e-9)


def _eastward_course():
    # Along the equator eastward: every step's forward azimuth is 90°.
    longitude_deg = np.linspace(0.0, 0.03, 31)  # about 3.3 km
    return course_from_track(
        elevation_m=np.full(31, 10.0),
        latitude_deg=np.zeros(31),
        longitude_deg=longitude_deg,
    )


def test_heading_east_into_an_east_wind_is_the_full_headwind():
    course = _eastward_course()
    assert course.heading_deg is not None
    np.testing.assert_allclose(course.heading_deg, 90.0, atol=1e-6)
    east = feels_like(course, RIDER, Conditions(wind_speed_mps=6.0, wind_from_deg=90.0), 10.0)
    np.testing.assert_allclose(east.headwind_mps, 6.0, rtol=1e-12)
    assert np.all(east.feels_like_grade > 0)  # a flat road into the wind feels like a climb
    north = feels_like(course, RIDER, Conditions(wind_speed_mps=6.0, wind_from_deg=0.0), 10.0)
    np.testing.assert_allclose(north.headwind_mps, 0.0, atol=1e-9)  # cos 90° = 0: a crosswind
    np.testing.assert_allclose(north.feels_like_grade, north.grade, atol=1e-12)
    west = feels_like(course, RIDER, Conditions(wind_speed_mps=6.0, wind_from_deg=270.0), 10.0)
    np.testing.assert_allclose(west.headwind_mps, -6.0, rtol=1e-12)


def test_without_positions_the_wind_is_left_out_as_the_solver_does():
    # No headings: the solver cannot resolve the wind (section_forces), and neither does this;
    # the uniform headwind is added everywhere.
    course = _hilly_course()
    felt = feels_like(course, RIDER, Conditions(wind_speed_mps=6.0, wind_from_deg=90.0), 10.0)
    assert felt.wind_ignored and np.array_equal(felt.feels_like_grade, felt.grade)
    uniform = feels_like(course, RIDER, Conditions(headwind_mps=4.0), 10.0)
    np.testing.assert_array_equal(uniform.headwind_mps, np.full(20, 4.0))
    expected = feels_like_grade(uniform.grade, 4.0, 10.0, RIDER)
    np.testing.assert_allclose(uniform.feels_like_grade, expected, rtol=1e-12)


def test_feels_like_elevation_is_the_integral_and_steps_average_their_pieces():
    # Two steps over a course of 20 sections: each step's feels-like grade is the mean of its
    # sections' (equal lengths), and the elevation at the edges is the integral.
    course = _hilly_course(heading_deg=0.0)
    conditions = Conditions(wind_speed_mps=5.0, wind_from_deg=0.0)
    fine = feels_like(course, RIDER, conditions, 9.0)
    coarse = feels_like(course, RIDER, conditions, 9.0, edges_m=np.array([0.0, 1000.0, 2000.0]))
    np.testing.assert_allclose(
        coarse.feels_like_grade,
        [fine.feels_like_grade[:10].mean(), fine.feels_like_grade[10:].mean()],
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        fine.feels_like_elevation_m,
        50.0 + np.concatenate(([0.0], np.cumsum(fine.feels_like_grade * 100.0))),
        rtol=1e-12,
    )
    assert coarse.feels_like_elevation_m[-1] == pytest.approx(fine.feels_like_elevation_m[-1])
    # A plan's step speeds are Δd/Δt: 1000 m in 100 s and in 125 s.
    plan = feels_like_of_plan(
        course, RIDER, conditions, np.array([0.0, 1000.0, 2000.0]), np.array([0.0, 100.0, 225.0])
    )
    np.testing.assert_allclose(plan.speed_mps, [10.0, 8.0])


def test_refuses_a_wind_no_grade_can_match():
    with pytest.raises(InputError, match="m/s, not km/h"):
        feels_like_grade(0.0, 300.0, 10.0, RIDER)


def test_solve_json_carries_the_wind(cli, tmp_path, athlete):
    path = tmp_path / "east.gpx"
    # Due east along the equator, 3.3 km: flat, 20 m up over the middle 1.1 km, flat.
    longitude_deg = np.linspace(0.0, 0.03, 61)
    elevation_m = 10.0 + 20.0 * np.clip((longitude_deg - 0.01) / 0.01, 0.0, 1.0)
    points = "".join(
        f'<trkpt lat="0" lon="{lon:.5f}"><ele>{ele:.2f}</ele></trkpt>'
        for lon, ele in zip(longitude_deg, elevation_m, strict=True)
    )
    path.write_text(
        '<?xml version="1.0"?><gpx version="1.1" creator="t" xmlns="http://www.topografix.com/GPX/1/1">'
        f"<trk><trkseg>{points}</trkseg></trk></gpx>"
    )
    out_path = tmp_path / "plan.json"
    code, out, err = cli(
        "solve", "--course", path, "--athlete", athlete, "--preset", "paper",
        "--wind-speed-mps", "5", "--wind-from-deg", "90", "-o", out_path,
    )  # fmt: skip
    assert code == 0, err
    assert "wind: strongest headwind +5.0 m/s" in out
    document = json.loads(out_path.read_text())
    wind = document["wind"]
    steps = len(document["power_w"])
    assert wind["distance_m"] == document["distance_m"]
    assert len(wind["headwind_mps"]) == len(wind["feels_like_grade"]) == steps
    assert len(wind["feels_like_elevation_m"]) == steps + 1
    np.testing.assert_allclose(wind["headwind_mps"], 5.0, rtol=1e-9)  # due east into an east wind
    summary = wind["summary"]
    assert summary["feels_like_climbing_m"] > summary["climbing_m"] > 0
    code, out, err = cli(
        "solve", "--course", path, "--athlete", athlete, "--preset", "paper", "--json"
    )
    assert code == 0, err
    assert "wind" not in json.loads(out)
