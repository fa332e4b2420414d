"""The paper's Fig. 10 numbers for a ride on its own course (`pacinglab compare --course RIDE
--ride RIDE`): time lost per km against the optimum, power variability, W' left at the finish,
on the road and in trainer mode."""

import json

import numpy as np
import pytest

from pacinglab.analysis.traces import RideTrace
from pacinglab.errors import InputError

from support.course_rides import COURSE, SUB_14, recorded_ride, ride_distance_m
from support.synthetic_rides import RIDER, simulated_ride, write_ride_fit
from support.writers import write_fit


def _ride_file(tmp_path):
    """20 minutes of the model's own ride (30 s steps of 180-400 W) on rolling waves."""
    ride = simulated_ride(RIDER, duration_s=1200)
    return write_ride_fit(tmp_path / "ride.fit", *ride), ride[1]


STRONG = {"cp_w": 300.0, "awc_j": 20_000.0, "mass_kg": 70.0, "bike_mass_kg": 8.0,
          "cda_m2": 0.30, "crr": 0.005}  # fmt: skip
"""The ride's own rider (78 kg, CdA 0.30, Crr 0.005), strong enough that its uneven 290 W
average is below what the optimum of CP 300 W and 20 kJ of W' rides."""


@pytest.mark.parametrize("trainer", [False, True])
def test_a_ride_on_its_own_course_gives_the_fig10_numbers(cli, tmp_path, trainer):
    path, power_w = _ride_file(tmp_path)
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps(STRONG))
    flags = ["--trainer"] if trainer else []
    code, out, err = cli(
        "compare", "--course", path, "--athlete", athlete, "--ride", path, "--preset", "paper",
        "--json", *flags,
    )  # fmt: skip
    assert code == 0, err
    self_paced = json.loads(out)["comparisons"]["self-paced"]
    assert self_paced["mode"] == ("trainer" if trainer else "road")
    # the optimum is faster, by the mean loss per km times the km
    km = (self_paced["end_m"] - self_paced["start_m"]) / 1000.0
    assert self_paced["time_difference_s"] > 0
    assert self_paced["mean_time_lost_per_km_s"] * km == pytest.approx(
        self_paced["time_difference_s"]
    )
    # the ride's power steps every 30 s between 180 and 400 W: its VI is above 1 and at most
    # that of the steps themselves without the 30 s rolling mean, (mean P⁴)^¼ / mean P
    steps = power_w[1:]
    bound = float(np.mean(steps**4) ** 0.25 / steps.mean())
    assert 1.0 < self_paced["variability_index"][1] <= bound + 1e-9
    # 100 m means of the power vary less than the power itself (the law of total variance):
    # 0 < CV ≤ SD/mean of the 1 s powers
    assert 0.0 < self_paced["power_cv"][1] <= float(steps.std() / steps.mean()) + 1e-9
    # the optimum ends within 10 % of empty (paper grid)
    assert self_paced["w_left_j"][0] < 0.1 * STRONG["awc_j"]
    code, out, err = cli(
        "compare", "--course", path, "--athlete", athlete, "--ride", path, "--preset", "paper",
        *flags,
    )  # fmt: skip
    assert code == 0, err
    assert "s per km; power CV" in out and "W' left at the finish" in out
    # on the paper grid the solution coasts over crests that the accurate ride cannot
    # freewheel over (it stalled at 3.10 km on the road, 0.27 km on the trainer): the plan
    # pedals there instead, so the ride is compared with it segment by segment
    document = json.loads(
        cli("compare", "--course", path, "--athlete", athlete, "--ride", path, "--preset",
            "paper", "--json", *flags)[1]
    )  # fmt: skip
    splits = document["segments"]
    assert splits and document["notes"] == [], document["notes"]
    assert [s["start_m"] for s in splits[1:]] == [s["end_m"] for s in splits[:-1]]
    assert splits[-1]["end_m"] == pytest.approx(self_paced["end_m"])


def test_trainer_mode_maps_a_ride_with_virtual_positions_by_its_distance():
    # 5 km north of the course: on the road the positions refuse it, on a trainer its own
    # distance maps it, and its time is the ride's
    moved = recorded_ride(COURSE, north_m=5_000.0)
    with_distance = type(moved)(**{**moved.__dict__, "distance_m": ride_distance_m(moved)})
    with pytest.raises(InputError, match="does not follow the course"):
        RideTrace.from_recording(with_distance, COURSE, physiology=SUB_14)
    trace = RideTrace.from_recording(with_distance, COURSE, physiology=SUB_14, trainer=True)
    assert trace.warnings == ()
    assert any("trainer mode" in note for note in trace.notes)
    assert trace.total_time_s == pytest.approx(moved.time_s[-1], abs=1.0)


def test_a_self_paced_trainer_ride_has_the_shape_of_the_paper_s_fig10(cli, tmp_path, athlete):
    # The paper's CompuTrainer ride (34:08 against 27:41): an uneven ride that went out hard,
    # rode below CP after, and finished with W' refilled, where the optimum finishes empty.
    # Here: Sub 14 (CP 242 W) at 300 W for the first km, 225 W after, on the trainer (the
    # simulator in trainer mode), recorded at 1 Hz with the trainer's distance, no positions.
    from pacinglab.physics.parameters import Conditions, Rider
    from pacinglab.physics.simulate import PowerPlan, simulate

    from support.course_rides import write_course

    rider = Rider(total_mass_kg=70.0, cda_m2=0.32, crr=0.004)  # the athlete fixture's 62 + 8 kg
    plan = PowerPlan(distance_m=np.array([0.0, 1000.0, COURSE.length_m]),
                     power_w=np.array([300.0, 225.0]))  # fmt: skip
    ridden = simulate(COURSE, rider, SUB_14, plan, conditions=Conditions(trainer=True))
    time_s = np.arange(0.0, np.floor(ridden.total_time_s) + 1.0)
    time_s = np.append(time_s, ridden.total_time_s) if time_s[-1] < ridden.total_time_s else time_s
    distance_m = np.interp(time_s, ridden.time_s, ridden.distance_m)
    middle = np.concatenate(([0.0], 0.5 * (distance_m[1:] + distance_m[:-1])))
    ride = write_fit(
        tmp_path / "trainer.fit",
        time_s,
        np.where(middle < 1000.0, 300.0, 225.0),
        distance_m=distance_m,
        speed_mps=np.interp(time_s, ridden.time_s, ridden.speed_mps),
    )
    course = write_course(tmp_path / "winding.geojson")
    code, out, err = cli(
        "compare", "--course", course, "--athlete", athlete, "--ride", ride, "--trainer",
        "--preset", "paper", "--json",
    )  # fmt: skip
    assert code == 0, err
    fig10 = json.loads(out)["comparisons"]["self-paced"]
    assert fig10["mode"] == "trainer"
    awc_j = SUB_14.awc_j
    plan_left, ride_left = fig10["w_left_j"]
    # the optimum finishes (nearly) empty; the ride drained at 300 − CP for the first km and
    # refilled at CP − (a·225 + b) after (Eq. 10 with Sub 14's recovery model): to within the
    # one recording step that straddles 1 km (75 W·1 s)
    first_s = float(np.interp(1000.0, ridden.distance_m, ridden.time_s))
    refill_w = SUB_14.cp_w - (SUB_14.recovery_a * 225.0 + SUB_14.recovery_b_w)
    expected_j = awc_j - (300.0 - SUB_14.cp_w) * first_s
    expected_j = min(awc_j, expected_j + refill_w * (ridden.total_time_s - first_s))
    assert plan_left < 0.1 * awc_j < expected_j
    assert ride_left == pytest.approx(expected_j, abs=100.0)
    # slower overall, and the time goes after the first km, where the ride is below CP
    lost = np.array(fig10["time_lost_per_km_s"])
    assert fig10["time_difference_s"] > 0 and lost[1:].sum() > lost[0]
    # two powers: its 100 m means vary (CV > 0) and its VI is above 1
    assert fig10["power_cv"][1] > 0.05 and fig10["variability_index"][1] > 1.0
