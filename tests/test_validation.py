"""Predicted vs actual (`pacinglab validate`): fit on one part of a ride, replay on the other,
the error taken apart."""

import dataclasses
import json

import numpy as np
import pytest

from pacinglab.analysis.validation import FIT_PARTS, MASS_RANGE_KG, validate_ride
from pacinglab.cli import validate as validate_cli
from pacinglab.errors import InputError
from pacinglab.physics.course import course_from_track
from pacinglab.physics.parameters import GRAVITY_M_S2, Conditions
from pacinglab.physics.simulate import PowerPlan, simulate

from support.synthetic_rides import (
    PHYSIOLOGY,
    RIDER,
    SMOOTHING_M,
    recorded,
    simulated_ride,
    with_stop,
    write_ride_fit,
)
from support.writers import write_fit

WRONG = dataclasses.replace(RIDER, cda_m2=0.40, crr=0.004)

# The ride is integrated with sin θ = dh/ds along the road; the course takes the grade as
# tan θ = Δh/Δs, so its gravity force is smaller by the factor cos θ: 1 − cos(arctan 0.08) =
# 0.32 % on the steepest grade of the waves (±8 %), about a third of that on average (the
# mean of grade²/2). The model is slightly fast on the climbs and the descents do not give it
# all back: 0.1 % of the time. The integration steps add nothing measurable (RK4 at 0.02 s:
# local error ~h⁵; the simulator at rtol 1e-8); each second's power is a step of the plan,
# which is exact because the power steps on whole seconds.
TIME_TOLERANCE = 0.001
KM_TOLERANCE_S = 0.5  # 0.32 % of the slowest synthetic km (about 150 s)


def _course(ride):
    return course_from_track(
        elevation_m=ride.altitude_m,
        latitude_deg=ride.latitude_deg,
        longitude_deg=ride.longitude_deg,
        smoothing_m=SMOOTHING_M,
    )


@pytest.fixture(scope="module")
def synthetic():
    """An hour of the model's own ride: power in 30 s steps of 180-400 W on rolling waves."""
    ride = recorded(*simulated_ride(RIDER, duration_s=3600, seed=1))
    return ride, _course(ride)


@pytest.mark.parametrize("fit_on", FIT_PARTS)
def test_the_fit_on_one_part_recovers_the_true_cda_and_crr(synthetic, fit_on):
    # Half of the ride, from a wrong start (CdA 0.40, Crr 0.004): on the full ride the method
    # finds CdA within 1 % and Crr within 5 % (test_virtual_elevation); half the windows
    # widen that by √2 at most, so 1.5 % and 7 %.
    ride, course = synthetic
    report = validate_ride(ride, course, WRONG, PHYSIOLOGY, fit_on=fit_on)
    assert report.fit.method == "cda-and-crr"
    assert report.cda_m2 == pytest.approx(0.30, rel=0.015)
    assert report.crr == pytest.approx(0.005, rel=0.07)
    # and the check part, which the fit never saw, is predicted to the model's own accuracy
    assert report.check.kms + report.fitted.kms == len(report.kms)
    assert abs(report.check.error_s) < TIME_TOLERANCE * report.check.actual_s


def test_alternate_km_fits_the_odd_kilometres_and_checks_the_even(synthetic):
    ride, course = synthetic
    report = validate_ride(ride, course, RIDER, PHYSIOLOGY)
    assert [km.part for km in report.kms[:4]] == ["fit", "check", "fit", "check"]
    first_half = validate_ride(ride, course, RIDER, PHYSIOLOGY, fit_on="first-half")
    half_m = 0.5 * course.length_m
    assert all(km.part == "fit" for km in first_half.kms if km.end_m <= half_m)
    assert all(km.part == "check" for km in first_half.kms if km.start_m >= half_m)


def test_replay_with_the_true_parameters_gives_the_recorded_time_per_km(synthetic):
    ride, course = synthetic
    report = validate_ride(ride, course, RIDER, PHYSIOLOGY, fit_cda_crr=False)
    assert report.fit is None and report.cda_m2 == 0.30 and report.crr == 0.005
    assert report.check.kms == len(report.kms)  # nothing fitted: every km is checked
    assert report.check.actual_s == pytest.approx(3600.0, abs=1.0)
    assert abs(report.check.error_s) < TIME_TOLERANCE * 3600.0
    assert max(abs(km.error_s) for km in report.kms) < KM_TOLERANCE_S
    # a ride at 180-400 W never coasts: nothing is braking, nothing is stopped
    assert report.check.braking_s == 0.0 and report.check.stops_s == 0.0


def test_a_wrong_cda_held_shows_in_the_check_part():
    # The same ride replayed with CdA 0.40 held (30 % too much drag) must come out slower,
    # by about (0.40/0.30)^(1/3) − 1 ≈ 10 % where drag dominates; at 6-12 m/s on ±8 % grades
    # gravity and rolling take a good part of the power, so at least 4 %.
    ride = recorded(*simulated_ride(RIDER, duration_s=1800, seed=2))
    report = validate_ride(ride, _course(ride), WRONG, PHYSIOLOGY, fit_cda_crr=False)
    assert report.check.error_pct > 4.0


def test_a_stop_is_counted_as_stopped_time_and_explains_the_error():
    # the rider stands 3 minutes at a junction after 10 minutes, recorder running
    ride = recorded(*with_stop(*simulated_ride(RIDER, duration_s=1200)))
    report = validate_ride(ride, _course(ride), RIDER, PHYSIOLOGY, fit_cda_crr=False)
    # 180 s standing plus the step into it (the 601st second moves from 8 m/s to 0)
    assert report.check.stops_s == pytest.approx(-180.0, abs=1.0)
    assert report.check.error_s == pytest.approx(-180.0, abs=2.0)
    assert abs(report.check.unexplained_s) < TIME_TOLERANCE * 1200.0 + 1.0


def _braked_ride():
    """250 W on a 6 km road with a 4 % descent from 2 to 4 km; the rider coasts from 2.9 to
    3.1 km and brakes from 3.00 to 3.03 km with a force of 0.15·m·g (1.5 m/s², as extra
    rolling resistance of those sections): the simulator's ride, as a 1 Hz recorder sees it.
    Returns the recording and the brake's energy (J)."""
    along = np.arange(0.0, 6001.0, 25.0)
    elevation = 100.0 - 0.04 * np.clip(along - 2000.0, 0.0, 2000.0)
    road = course_from_track(elevation_m=elevation, distance_m=along, smoothing_m=0.0)
    middle = 0.5 * (road.distance_m[1:] + road.distance_m[:-1])
    brake = (middle > 3000.0) & (middle < 3030.0)
    road = dataclasses.replace(road, crr=RIDER.crr + 0.15 * brake)
    plan = PowerPlan(
        distance_m=np.array([0, 2900, 3100, 6000.0]), power_w=np.array([250, 0, 250.0])
    )
    ridden = simulate(road, RIDER, PHYSIOLOGY, plan, v0_mps=8.0)
    time_s = np.arange(0.0, np.floor(ridden.total_time_s) + 1.0)
    distance_m = np.interp(time_s, ridden.time_s, ridden.distance_m)
    speed_mps = np.interp(time_s, ridden.time_s, ridden.speed_mps)
    altitude_m = np.interp(distance_m, road.distance_m, road.elevation_m)
    step_middle = np.concatenate(([0.0], 0.5 * (distance_m[1:] + distance_m[:-1])))
    power_w = np.where((step_middle > 2900.0) & (step_middle < 3100.0), 0.0, 250.0)
    energy_j = 0.15 * RIDER.total_mass_kg * GRAVITY_M_S2 * 30.0
    return recorded(time_s, power_w, speed_mps, altitude_m, distance_m), energy_j


def test_braking_on_a_descent_is_found_and_explains_the_error():
    ride, brake_j = _braked_ride()
    report = validate_ride(ride, _course(ride), RIDER, PHYSIOLOGY, fit_cda_crr=False)
    # The brake acts for about 2.5 s: the two recording steps it fills are found whole; the
    # steps it only touches slow by less than BRAKE_MIN_MPS2 on average and are missed, so
    # the energy found is short by up to the share of those (a quarter of it).
    found_j = sum(km.braking_j for km in report.kms)
    assert 0.75 * brake_j < found_j <= 1.02 * brake_j
    # the model without the brake is fast; with the brake found put back, most of that goes
    check = report.check
    assert check.error_s < -1.0
    assert check.braking_s / check.error_s > 0.8
    assert abs(check.unexplained_s) < 0.5


def test_trainer_mode_fits_nothing_and_has_no_wind_or_brakes(synthetic):
    ride, course = synthetic
    report = validate_ride(ride, course, RIDER, PHYSIOLOGY, conditions=Conditions(trainer=True))
    assert report.mode == "trainer" and report.fit is None and report.fitted is None
    assert report.check.braking_s == 0.0 and report.check.wind_s == 0.0
    assert report.wind is None and report.wind_per_mps_s is None


def test_a_ride_along_one_road_cannot_measure_the_wind(synthetic):
    ride, course = synthetic  # due east along the equator
    given = Conditions(wind_speed_mps=5.0, wind_from_deg=90.0)
    report = validate_ride(ride, course, RIDER, PHYSIOLOGY, conditions=given)
    # the wind given is not ridden: the replay is as calm as without it
    calm = validate_ride(ride, course, RIDER, PHYSIOLOGY)
    assert report.check.predicted_s == calm.check.predicted_s
    assert any("wind given is not used" in note for note in report.notes)
    assert report.wind is None
    assert any("one direction" in note for note in report.notes)
    # the sensitivity instead: 1 m/s against the rider at ~8 m/s raises the drag by ~25 %
    assert report.wind_per_mps_s > 0.01 * report.check.actual_s


def test_mass_sensitivity_is_seconds_per_kg_over_the_assumed_range(synthetic):
    ride, course = synthetic
    report = validate_ride(ride, course, RIDER, PHYSIOLOGY, fit_cda_crr=False)
    # heavier is slower on these hills: at 78 kg and 6-12 m/s about 0.2-0.6 % per kg... per km
    # of ~150 s; over the hour at least a second per kg
    assert report.check.mass_s_per_kg > 1.0
    assert report.check.mass_range_kg == MASS_RANGE_KG
    assert report.check.mass_s == pytest.approx(MASS_RANGE_KG * report.check.mass_s_per_kg)


def test_refusals_say_what_is_wrong(synthetic):
    ride, course = synthetic
    with pytest.raises(InputError, match="fit on 'thirds'"):
        validate_ride(ride, course, RIDER, PHYSIOLOGY, fit_on="thirds")
    with pytest.raises(InputError, match="mass range"):
        validate_ride(ride, course, RIDER, PHYSIOLOGY, mass_range_kg=-1.0)
    silent = dataclasses.replace(ride, power_w=np.zeros(ride.time_s.size))
    with pytest.raises(InputError, match="no power"):
        validate_ride(silent, course, RIDER, PHYSIOLOGY)


def test_cli_names_match_the_core():
    assert validate_cli.FIT_PARTS == FIT_PARTS
    assert validate_cli.MASS_RANGE_KG == MASS_RANGE_KG


def _ride_file(tmp_path):
    return write_ride_fit(tmp_path / "ride.fit", *simulated_ride(RIDER, duration_s=900))


def test_cli_validate_prints_the_table_and_json(cli, tmp_path, athlete):
    path = _ride_file(tmp_path)
    code, out, err = cli("validate", path, "--athlete", athlete, "--json")
    assert code == 0, err
    document = json.loads(out)
    assert document["fit_on"] == "alternate-km"
    assert document["check"]["kms"] + document["fit_part"]["kms"] == len(document["kms"])
    assert set(document["check"]["shares_pct"]) == {
        "stops", "braking", "wind", "unexplained", "mass"
    }  # fmt: skip
    code, out, err = cli("validate", path, "--athlete", athlete, "--fit-on", "first-half")
    assert code == 0, err
    assert "check part:" in out and "of which stops" in out and "s/kg" in out


def test_cli_validate_refuses_a_ride_without_power(cli, tmp_path, athlete):
    time_s, _, _, altitude_m, distance_m = simulated_ride(RIDER, duration_s=300)
    path = write_fit(
        tmp_path / "nopower.fit",
        time_s,
        None,
        latitude_deg=np.zeros_like(distance_m),
        longitude_deg=distance_m / 111_319.490793,
        altitude_m=altitude_m,
        distance_m=distance_m,
    )
    code, _, err = cli("validate", path, "--athlete", athlete)
    assert code == 2
    assert "no power" in err and "Traceback" not in err
    code, _, err = cli("validate", path, "--athlete", athlete, "--fit-on", "thirds")
    assert code == 2 and "invalid choice" in err


def test_the_ardennes_ride_validates_and_its_error_is_taken_apart(shared_data):
    # Real hilly ride: the calm replay with a whole-ride fit is −6.8 % (docs/physics.md). On
    # the check part the model must again be fast (a rider brakes, stops and meets wind; the
    # model does none of it), and by less than 25 % (more would point at a broken replay).
    from pacinglab.io import read_activity
    from pacinglab.io.courses import read_course
    from pacinglab.physics.parameters import Rider

    path = shared_data / "rides" / "sweatpy-ardennes-4078723797.fit"
    series, course = read_activity(path), read_course(path)
    report = validate_ride(
        series, course, Rider(total_mass_kg=70.0, cda_m2=0.32, crr=0.004), PHYSIOLOGY
    )
    check = report.check
    assert -25.0 < check.error_pct < 0.0
    assert check.distance_m > 0.4 * course.length_m
    # braking takes energy on its descents, and it costs the model time it otherwise gains
    assert sum(km.braking_j for km in report.kms) > 10_000.0
    assert check.braking_s < 0.0
    # the ride has positions and turns: a wind is fitted, below a gale
    assert report.wind is not None and report.wind.speed_mps < 15.0


def _windy_loop_ride():
    """Two laps of a 1 km-radius circle (12.6 km, rolling ±10 m) in a 3 m/s wind from the west,
    power in 250 m steps of 180-400 W: the simulator's ride as a 1 Hz recorder sees it."""
    from pacinglab.io.series import ActivitySeries

    theta = np.linspace(0.0, 4.0 * np.pi, 2001)
    latitude = 45.0 + 1000.0 / 111_132.0 * np.sin(theta)
    longitude = 5.0 + 1000.0 / (111_320.0 * np.cos(np.radians(45.0))) * np.cos(theta)
    elevation = 200.0 + 10.0 * np.sin(2.0 * np.pi * 1000.0 * theta / 1500.0)
    loop = course_from_track(
        elevation_m=elevation, latitude_deg=latitude, longitude_deg=longitude, smoothing_m=5.0
    )
    edges = np.append(np.arange(0.0, loop.length_m, 250.0), loop.length_m)
    power = np.random.default_rng(4).uniform(180.0, 400.0, edges.size - 1)
    ridden = simulate(
        loop,
        RIDER,
        PHYSIOLOGY,
        PowerPlan(distance_m=edges, power_w=power),
        conditions=Conditions(wind_speed_mps=3.0, wind_from_deg=270.0),
        v0_mps=8.0,
        enforce_power_limit=False,
    )
    time_s = np.arange(0.0, np.floor(ridden.total_time_s) + 1.0)
    distance_m = np.interp(time_s, ridden.time_s, ridden.distance_m)
    middle = np.concatenate(([0.0], 0.5 * (distance_m[1:] + distance_m[:-1])))
    step = np.clip(np.searchsorted(edges, middle, side="right") - 1, 0, power.size - 1)
    return ActivitySeries(
        time_s=time_s,
        power_w=power[step],
        source_format="fit",
        speed_mps=np.interp(time_s, ridden.time_s, ridden.speed_mps),
        distance_m=distance_m,
        latitude_deg=np.interp(distance_m, loop.track_distance_m, loop.track_latitude_deg),
        longitude_deg=np.interp(distance_m, loop.track_distance_m, loop.track_longitude_deg),
        altitude_m=np.interp(distance_m, loop.distance_m, loop.elevation_m),
    )


def test_the_wind_of_a_loop_ride_is_fitted_and_the_calm_fit_reads_it_as_cda():
    # 20 minutes at one mean speed do not separate CdA from Crr: Crr is held, at the true one
    ride = _windy_loop_ride()
    start = dataclasses.replace(RIDER, cda_m2=0.40)
    report = validate_ride(ride, _course(ride), start, PHYSIOLOGY)
    # a steady wind round a circle averages to extra drag: the calm fit takes it as CdA
    assert report.cda_m2 > 0.31
    # the wind fit finds the wind (to a few % in speed and degrees) and the true CdA
    wind = report.wind
    assert wind is not None
    assert wind.speed_mps == pytest.approx(3.0, abs=0.1)
    assert wind.from_deg == pytest.approx(270.0, abs=3.0)
    assert wind.cda_m2 == pytest.approx(0.30, rel=0.01)
    # and with it the check part is explained to the model's accuracy
    assert abs(report.check.unexplained_s) < TIME_TOLERANCE * report.check.actual_s
