"""`GET /solves/{id}/compare` gives the paper's Fig. 10 numbers, and compares a trainer ride
(its positions virtual) with a plan solved for the trainer by the trainer's own distance."""

from __future__ import annotations

from pathlib import Path

import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import SUBJECT_14, add_athlete, add_winding_course, make_person, solve_done
from support.course_rides import COURSE, recorded_ride, ride_distance_m
from support.writers import write_csv

API = "/api/v1"


def test_fig10_numbers_and_a_trainer_ride_mapped_by_its_distance(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    athlete_id = add_athlete(client, coach)
    course_id = add_winding_course(client, coach, tmp_path)
    road = solve_done(client, coach, athlete_id, course_id, {"preset": "paper"})
    trainer = solve_done(client, coach, athlete_id, course_id, {"preset": "paper", "trainer": True})

    # the ride of the course at 250 W, its positions 50 km north (a virtual world's), with the
    # distance the trainer counted
    moved = recorded_ride(COURSE, north_m=50_000.0)
    ride_file = write_csv(
        tmp_path / "trainer.csv",
        moved.time_s,
        moved.power_w,
        distance_m=ride_distance_m(moved),
        latitude_deg=moved.latitude_deg,
        longitude_deg=moved.longitude_deg,
    )
    ride = client.post(
        f"{API}/athletes/{athlete_id}/tests",
        files={"file": ("trainer.csv", ride_file.read_bytes(), "text/csv")},
        data={"kind": "ride"},
        headers=headers,
    )
    assert ride.status_code == 202, ride.text

    def compare(solve: dict):
        return client.get(
            f"{API}/solves/{solve['id']}/compare?ride_test_id={ride.json()['id']}",
            headers=headers,
        )

    # on the road its positions decide, and they are 50 km away
    assert compare(road).status_code == 422
    on_trainer = compare(trainer)
    assert on_trainer.status_code == 200, on_trainer.text
    document = on_trainer.json()
    assert document["mode"] == "trainer"
    assert any("trainer mode" in note for note in document["notes"])
    # an even 250 W ride: CV 0 and VI 1 (every 100 m and every 30 s at 250 W; round-off)
    assert abs(document["power_cv"][1]) < 1e-9
    assert abs(document["variability_index"][1] - 1.0) < 1e-9
    # the optimum spends its W' (within 10 % of AWC on the paper's coarse grid); 250 W is 8 W
    # above Sub 14's CP, which drains the tank at exactly 8 W for the whole ride (Eq. 10)
    awc_j = SUBJECT_14["awc_j"]
    plan_left, ride_left = document["w_left_j"]
    assert plan_left < 0.1 * awc_j
    assert ride_left == pytest.approx(awc_j - 8.0 * document["other_time_s"], rel=1e-3)
    kms = len(document["time_lost_per_km_s"])
    assert abs(document["mean_time_lost_per_km_s"] * COURSE.length_m / 1000.0
               - document["time_difference_s"]) < 1e-6 * kms  # fmt: skip
