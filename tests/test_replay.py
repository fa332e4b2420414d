"""Replaying recorded rides: the rider's own power on the ride's own course."""

import pytest

from pacinglab.analysis.replay import replay_ride
from pacinglab.io import read_activity
from pacinglab.physics.course import course_from_track
from pacinglab.physics.parameters import Rider

from support.synthetic_rides import (
    PHYSIOLOGY,
    RIDER,
    SMOOTHING_M,
    recorded,
    simulated_ride,
    with_stop,
)


def test_replay_of_a_ride_recorded_from_the_model_predicts_its_time():
    # The ride was produced by Eq. (9) with these very CdA and Crr, so the replay must find its
    # time again. What separates them: the course is the recorded elevation sampled every 25 m
    # (the 1.1 km wave's grade within 0.1 % between samples), and each second's power becomes a
    # step in distance. Together that is under 0.2 % of the time.
    ride = recorded(*simulated_ride(RIDER, duration_s=1800))
    course = course_from_track(
        elevation_m=ride.altitude_m,
        latitude_deg=ride.latitude_deg,
        longitude_deg=ride.longitude_deg,
        smoothing_m=SMOOTHING_M,
    )
    report = replay_ride(ride, course, RIDER, PHYSIOLOGY)
    assert report.actual_moving_time_s == 1800.0
    assert report.predicted_time_s == pytest.approx(1800.0, rel=0.002)
    assert len(report.stretches) == 1 and report.stalled == 0


def test_fitted_cda_and_crr_are_those_of_the_ride():
    # Replaying with a wrong CdA (0.40) after fitting must use the ride's own (0.30, 0.005).
    ride = recorded(*simulated_ride(RIDER, duration_s=1800, seed=3))
    course = course_from_track(
        elevation_m=ride.altitude_m,
        latitude_deg=ride.latitude_deg,
        longitude_deg=ride.longitude_deg,
        smoothing_m=SMOOTHING_M,
    )
    wrong = Rider(total_mass_kg=78.0, cda_m2=0.40, crr=0.004)
    unfitted = replay_ride(ride, course, wrong, PHYSIOLOGY)
    fitted = replay_ride(ride, course, wrong, PHYSIOLOGY, fit_cda_crr=True)
    assert fitted.cda_m2 == pytest.approx(0.30, rel=0.01)
    assert abs(fitted.difference_s) < 0.002 * 1800 < abs(unfitted.difference_s)


def test_a_stop_splits_the_ride_and_is_not_counted():
    # the rider stands 3 minutes at a junction after 10 minutes: the samples keep coming, the
    # distance does not grow, and the ride goes on from where it stopped
    ride = recorded(*with_stop(*simulated_ride(RIDER, duration_s=1200)))
    course = course_from_track(
        elevation_m=ride.altitude_m,
        latitude_deg=ride.latitude_deg,
        longitude_deg=ride.longitude_deg,
        smoothing_m=SMOOTHING_M,
    )
    report = replay_ride(ride, course, RIDER, PHYSIOLOGY)
    # the two stretches between the stop's edges; the stop itself is neither ridden nor timed
    assert len(report.stretches) == 2
    assert report.actual_moving_time_s == pytest.approx(1200.0, abs=2.0)
    assert report.predicted_time_s == pytest.approx(report.actual_moving_time_s, rel=0.002)


def test_the_ardennes_ride_replays(shared_data):
    # A real hilly ride (57.6 km, 139 min): the replay runs end to end between its stops; its
    # prediction error depends on braking, wind and the athlete's real mass, which the file does
    # not hold, so it is reported, not asserted tight. A model off by more than 25 % would point
    # at a broken replay rather than at CdA.
    path = shared_data / "rides" / "sweatpy-ardennes-4078723797.fit"
    series = read_activity(path)
    from pacinglab.io.courses import read_course

    course = read_course(path)
    rider = Rider(total_mass_kg=78.0, cda_m2=0.32, crr=0.004)
    report = replay_ride(series, course, rider, PHYSIOLOGY, fit_cda_crr=True)
    assert report.compared_distance_m > 0.9 * course.length_m
    assert abs(report.difference_s) < 0.25 * report.actual_moving_time_s
    assert report.fit is not None and 0.15 < report.cda_m2 < 0.7
