"""The one solve request of the CLI and the API: its option names, what `validate()` refuses
(naming the field, value, range and unit) and the solver inputs it builds."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import pacinglab
from pacinglab.athlete_profile import parse_athlete
from pacinglab.errors import FieldError, InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import air_density_kg_m3
from pacinglab.physics.parameters import TRAINER_RESISTANCE_N
from pacinglab.solver.request import OPTION_NAMES, SolveRequest, course_fingerprint
from pacinglab.solver.solve import PRESETS
from pacinglab.solves.schemas import SolveOptions

from support.subjects import TABLE_II

COURSE_M = 2_000.0
AWC_J = TABLE_II[14]["awc_j"]


@pytest.fixture
def course() -> Course:
    """2 km at 300 m altitude with one 10 m hill (20 m points)."""
    distance_m = np.arange(0.0, COURSE_M + 1.0, 20.0)
    return Course(distance_m, 300.0 + 10.0 * np.sin(np.pi * distance_m / COURSE_M))


@pytest.fixture
def profile():
    return parse_athlete({**TABLE_II[14], "mass_kg": 62.0})


def request_of(course, profile, **options) -> SolveRequest:
    return SolveRequest.from_options(course, profile, options)


def test_the_option_names_are_the_cli_flags_and_the_api_keys() -> None:
    # the names every caller uses, in this order: `pacinglab solve --temperature-c …` and
    # POST /solves {"options": {"temperature_c": …}}
    assert OPTION_NAMES == (
        "temperature_c", "wind_speed_mps", "wind_from_deg", "max_power_w",
        "wheel_inertia_kg_m2", "trainer", "trainer_resistance_n", "preset", "step_m",
        "v_nodes", "w_nodes", "u_nodes", "v0_mps", "w0_j", "from_distance_m", "elapsed_s",
        "reserve_j", "max_avg_power_w", "target_time_s", "insights", "lateral_accel_mps2",
        "spin_out_mps", "cda_sd_pct", "mass_sd_kg", "crr_sd_pct",
    )  # fmt: skip
    assert tuple(SolveOptions.model_fields) == OPTION_NAMES


def test_defaults_are_a_rolling_start_with_a_full_tank(course, profile) -> None:
    request = request_of(course, profile).validate()
    start = request.problem.start
    assert (start.speed_mps, start.w_j, start.distance_m) == (1.0, AWC_J, 0.0)
    assert request.preset == "default" and request.grid_overrides() == {}
    assert request.conditions.trainer_resistance_n == TRAINER_RESISTANCE_N
    # None means not given, as the API's null and an absent CLI flag
    assert request_of(course, profile, v0_mps=None, w0_j=None).options() == request.options()


def test_the_day_and_the_rider_on_the_day(course, profile) -> None:
    request = request_of(
        course, profile, temperature_c=30.0, max_power_w=900.0, wheel_inertia_kg_m2=0.14,
        wind_speed_mps=4.0, wind_from_deg=270.0, trainer=True, trainer_resistance_n=20.0,
        v_nodes=31, step_m=50.0,
    ).validate()  # fmt: skip
    rider = request.rider
    # the ISA density at the course's mean altitude and 30 °C, not the file's 1.225 kg/m³
    expected = air_density_kg_m3(float(np.mean(course.elevation_m)), 30.0)
    assert rider.air_density_kg_m3 == pytest.approx(expected, rel=1e-12)
    assert 1.10 < expected < 1.15  # warm air at 300 m is about 8 % lighter than 1.225
    assert rider.wheel_inertia_kg_m2 == 0.14
    assert rider.total_mass_kg == 62.0 + 8.0  # rider + the default bike
    assert request.physiology.max_power_w == 900.0
    assert request.physiology.cp_w == TABLE_II[14]["cp_w"]
    conditions = request.conditions
    assert (conditions.wind_speed_mps, conditions.wind_from_deg) == (4.0, 270.0)
    assert (conditions.trainer, conditions.trainer_resistance_n) == (True, 20.0)
    assert request.grid_overrides() == {"step_m": 50.0, "v_nodes": 31}


@pytest.mark.parametrize(
    ("options", "field", "message"),
    [
        ({"v0_mps": 0.0}, "v0_mps", "v0_mps = 0 is outside 0.1–30.0 m/s; 0.1 m/s is a standing"),
        ({"v0_mps": 1e-320}, "v0_mps", "v0_mps = 1e-320 is outside 0.1–30.0 m/s; 0.1 m/s is"),
        ({"v0_mps": float("nan")}, "v0_mps", "v0_mps = nan is not a number; give 0.1–30.0 m/s"),
        ({"w0_j": AWC_J + 1}, "w0_j", "w0_j = 7842 J is outside 0–7841 J (0 up to the athlete"),
        ({"w0_j": -1.0}, "w0_j", "w0_j = -1 J is outside 0–7841 J"),
        ({"from_distance_m": 5e3}, "from_distance_m", "(2000 m); a re-plan starts at 0–1999 m"),
        ({"from_distance_m": -5.0}, "from_distance_m", "= -5 m is not on the course"),
        ({"wind_speed_mps": 40.0}, "wind_speed_mps", "wind_speed_mps = 40 is outside 0–30 m/s"),
        ({"temperature_c": 80.0}, "temperature_c", "temperature_c = 80 is outside -30–50 °C"),
        ({"max_power_w": 0.0}, "max_power_w", "max_power_w = 0 is outside 50–2500 W"),
        ({"wheel_inertia_kg_m2": 14.0}, "wheel_inertia_kg_m2", "did you mean 0.14?"),
        ({"trainer_resistance_n": -1.0}, "trainer_resistance_n", "outside 0–200 N"),
        ({"trainer": "yes"}, "trainer", "trainer = 'yes' is not true or false"),
        ({"preset": "huge"}, "preset", "preset = 'huge' is not one of paper, default, fine"),
        ({"step_m": 0.5}, "step_m", "step_m = 0.5 is outside 1–5000 m"),
        ({"v_nodes": 1}, "v_nodes", "v_nodes = 1 is outside 2–2000"),
        ({"u_nodes": 2.5}, "u_nodes", "u_nodes = 2.5 is not a whole number of nodes"),
        ({"elapsed_s": -1.0, "from_distance_m": 1e3}, "elapsed_s", "= -1 is outside 0–86400 s"),
        ({"elapsed_s": 60.0}, "elapsed_s", "elapsed_s = 60 s at the course start"),
        # 1500 m in 30 s is 50 m/s: minutes typed for seconds
        ({"elapsed_s": 30.0, "from_distance_m": 1500.0}, "elapsed_s", "is 50 m/s on average"),
    ],
)  # fmt: skip
def test_validate_names_the_field_its_value_and_its_range(
    course, profile, options, field, message
) -> None:
    with pytest.raises(FieldError) as raised:
        request_of(course, profile, **options).validate()
    assert raised.value.loc == (field,)
    assert message in str(raised.value)


def test_an_unknown_option_is_refused_with_the_closest_name(course, profile) -> None:
    with pytest.raises(FieldError, match="unknown solve option 'wind_mps'; did you mean wind_"):
        request_of(course, profile, wind_mps=3.0)


def test_presets_are_the_solvers_table(course, profile) -> None:
    for preset in PRESETS:
        assert request_of(course, profile, preset=preset).validate().preset == preset


def test_a_replan_records_the_time_already_ridden(course, profile) -> None:
    request = request_of(
        course, profile, from_distance_m=1_000.0, elapsed_s=150.0, v0_mps=9.0, w0_j=4_000.0
    )
    solution = request.solve()
    # the solution stays relative to the re-plan's start, which records the time ridden
    assert solution.start == {"distance_m": 1000.0, "v_mps": 9.0, "w_j": 4000.0, "elapsed_s": 150.0}
    assert solution.time_s[0] == 0.0 and solution.distance_m[0] == 1000.0
    # the same request without the time ridden solves the same problem
    again = dataclasses.replace(request, elapsed_s=0.0).solve()
    assert again.total_time_s == solution.total_time_s


def test_a_solution_records_what_it_solved_and_solves_again_from_it(course, profile) -> None:
    request = request_of(course, profile, temperature_c=25.0, max_power_w=700.0, v0_mps=2.0)
    document = json.loads(json.dumps(request.solve().to_dict()))
    provenance = document["provenance"]
    assert provenance["solver_version"] == pacinglab.__version__
    assert provenance["athlete"] == profile.to_dict()
    assert provenance["options"] == request.options()
    assert provenance["course"] == {
        "id": None,
        "name": "",
        "length_m": COURSE_M,
        "points": 101,
        "sha256": course_fingerprint(course),
    }
    again = SolveRequest.from_provenance(course, provenance).solve()
    # the same problem on the same deterministic solver: the same finish to the last bit
    assert again.total_time_s == document["total_time_s"]
    assert again.to_dict()["provenance"] == provenance


def test_a_recorded_solve_refuses_another_course(course, profile) -> None:
    provenance = request_of(course, profile).provenance()
    steeper = Course(course.distance_m, 2.0 * course.elevation_m)
    with pytest.raises(InputError, match="the course is not the one solved"):
        SolveRequest.from_provenance(steeper, provenance)


METRES_PER_DEGREE = 111_319.490793  # of latitude, and of longitude on the equator


@pytest.fixture
def bent_course(course) -> Course:
    """The same 2 km with positions on the equator: 1 km east, then a right-angle bend north."""
    along_m = course.distance_m
    east_m, north_m = np.minimum(along_m, 1_000.0), np.maximum(along_m - 1_000.0, 0.0)
    return dataclasses.replace(
        course,
        latitude_deg=north_m / METRES_PER_DEGREE,
        longitude_deg=east_m / METRES_PER_DEGREE,
        heading_deg=np.where(along_m[1:] <= 1_000.0, 90.0, 0.0),
    )


def test_only_the_options_given_are_given(course, profile) -> None:
    # None is "not given" (the default), except lateral_accel_mps2, whose None turns it off
    request = request_of(course, profile, wind_speed_mps=2.0, v0_mps=None, lateral_accel_mps2=None)
    assert request.given_options == {"wind_speed_mps", "lateral_accel_mps2"}
    assert request_of(course, profile).given_options == frozenset()


def test_an_option_with_no_effect_here_says_so(course, bent_course, profile) -> None:
    # subject 14's power limit (Eq. 5) is at most CP + alpha·AWC = 242 + 0.0441·7841 = 588 W
    cases = [
        # (course, options, the start of each note, in order)
        (course, {"lateral_accel_mps2": 4.0}, ["lateral_accel_mps2 = 4 m/s² has no effect: the "
                                               "course has no positions"]),
        (course, {"trainer_resistance_n": 20.0}, ["trainer_resistance_n = 20 N has no effect "
                                                  "without trainer = true"]),
        (course, {"wind_from_deg": 90.0}, ["wind_from_deg = 90° has no effect: wind_speed_mps "
                                           "is 0"]),
        (bent_course, {"trainer": True, "wind_speed_mps": 3.0, "wind_from_deg": 0.0,
                       "temperature_c": 30.0, "cda_sd_pct": 5.0},
         ["wind_speed_mps = 3 m/s has no effect on a trainer",
          "wind_from_deg = 0° has no effect on a trainer",
          "temperature_c = 30 °C has no effect on a trainer",
          "cda_sd_pct = 5 % has no effect on a trainer"]),
        (course, {"max_power_w": 600.0}, ["max_power_w = 600 W has no effect: the athlete's "
                                          "power limit (Eq. 5, CP + alpha·AWC) is at most 588 W"]),
    ]  # fmt: skip
    for on, options, starts in cases:
        notes = request_of(on, profile, **options).validate().ineffective_option_notes()
        assert len(notes) == len(starts), (options, notes)
        for note, start in zip(notes, starts, strict=True):
            assert note.startswith(start), (options, note)


def test_options_that_change_the_problem_give_no_note(course, bent_course, profile) -> None:
    effective = [
        (course, {}),  # nothing given
        (course, {"lateral_accel_mps2": None}),  # off on a course without corners: as asked
        (bent_course, {"lateral_accel_mps2": 4.0}),  # the bend is capped
        (course, {"trainer": True, "trainer_resistance_n": 20.0, "wind_speed_mps": 0.0}),
        (course, {"wind_speed_mps": 3.0, "wind_from_deg": 90.0}),  # the solver's own note
        (bent_course, {"wind_speed_mps": 3.0, "wind_from_deg": 90.0, "temperature_c": 30.0}),
        (course, {"max_power_w": 500.0}),  # below 588 W: it binds at a full tank
        (course, {"from_distance_m": 500.0, "elapsed_s": 60.0}),
        # the finish band's rider uncertainties widen the band on the road
        (course, {"cda_sd_pct": 5.0, "mass_sd_kg": 2.0, "crr_sd_pct": 20.0}),
        # on a trainer the mass and the Crr still enter the resistance
        (course, {"trainer": True, "mass_sd_kg": 2.0, "crr_sd_pct": 20.0}),
    ]
    for on, options in effective:
        assert request_of(on, profile, **options).validate().ineffective_option_notes() == (), (
            options
        )
    # without an alpha there is no Eq. (5) limit, so any cap binds
    unlimited = parse_athlete({**TABLE_II[14], "alpha_per_s": None})
    assert request_of(course, unlimited, max_power_w=2_000.0).ineffective_option_notes() == ()
