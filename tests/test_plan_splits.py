"""A ride against its plan, segment by segment (`pacinglab.analysis.plan_splits`)."""

from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np
import pytest

from pacinglab.analysis.plan_splits import plan_splits
from pacinglab.analysis.traces import RideTrace
from pacinglab.errors import InputError
from pacinglab.plans import segment_solution
from pacinglab.solver.solve import solve

from support.plan_courses import PLAN_RIDER, plan_course, plan_problem
from support.subjects import SUB_14


def segment(start_m, end_m, power_w, end_time_s, kind="steady"):
    return SimpleNamespace(
        start_m=start_m, end_m=end_m, power_w=power_w, end_time_s=end_time_s, cue="", kind=kind
    )


PLAN = [segment(0.0, 3000.0, 250.0, 290.0), segment(3000.0, 7000.0, 260.0, 700.0),
        segment(7000.0, 10_000.0, 240.0, 1010.0)]  # fmt: skip


def even_ride(power_w) -> RideTrace:
    """10 km at 10 m/s, a point every 100 m, the power of each 100 m from `power_w(km)`."""
    distance_m = np.arange(0.0, 10_001.0, 100.0)
    power = np.array([power_w(d / 1000.0) for d in distance_m[:-1]])
    return RideTrace(distance_m=distance_m, time_s=distance_m / 10.0, power_w=power)


def test_times_and_powers_of_an_even_ride_are_read_exactly() -> None:
    """At 10 m/s, 3, 4 and 3 km take 300, 400 and 300 s against the plan's 290, 410 and 310:
    10 s lost, then 10 s and 10 s gained. 200 W to 5 km and 300 W after: the middle segment
    (3–7 km, 200 s at each) averages (200·200 + 300·200) / 400 = 250 W."""
    splits = plan_splits(PLAN, even_ride(lambda km: 200.0 if km < 5.0 else 300.0))
    assert [s.ridden_time_s for s in splits] == pytest.approx([300.0, 400.0, 300.0])
    assert [s.planned_time_s for s in splits] == pytest.approx([290.0, 410.0, 310.0])
    assert [s.time_lost_s for s in splits] == pytest.approx([10.0, -10.0, -10.0])
    assert [s.ridden_power_w for s in splits] == pytest.approx([200.0, 250.0, 300.0])
    assert [s.target_w for s in splits] == [250.0, 260.0, 240.0]
    assert [s.number for s in splits] == [1, 2, 3]
    # the segments add up: the ride's time over the plan, and the plan's predicted time
    assert sum(s.ridden_time_s for s in splits) == pytest.approx(1000.0)
    assert sum(s.planned_time_s for s in splits) == pytest.approx(1010.0)


def test_a_ride_without_power_has_times_only() -> None:
    distance_m = np.arange(0.0, 10_001.0, 100.0)
    ride = RideTrace(distance_m=distance_m, time_s=distance_m / 10.0)
    splits = plan_splits(PLAN, ride)
    assert [s.ridden_power_w for s in splits] == [None, None, None]
    assert splits[1].to_dict()["ridden_time_s"] == pytest.approx(400.0)


def test_a_ride_that_stops_short_of_the_plan_is_refused() -> None:
    distance_m = np.arange(0.0, 8_001.0, 100.0)
    ride = RideTrace(distance_m=distance_m, time_s=distance_m / 10.0)
    said = re.escape("the ride covers 0.00 to 8.00 km but the plan goes from 0.00 to 10.00 km")
    with pytest.raises(InputError, match=said):
        plan_splits(PLAN, ride)


@pytest.mark.parametrize("kind", ["rolling", "hilly"])
def test_the_plans_own_ride_loses_nothing_anywhere(kind: str) -> None:
    """A round trip: the plan ridden on the solve's problem in the simulator, read back as a
    ride, is on time in every segment at every segment's target."""
    course = plan_course(kind, 20_000.0)
    problem = plan_problem(course, SUB_14)
    plan = segment_solution(solve(course, PLAN_RIDER, SUB_14), problem)
    ridden = RideTrace.from_simulation(problem.ride(plan.power_plan()))
    splits = plan_splits(plan.segments, ridden)
    assert len(splits) == len(plan.segments)
    assert max(abs(s.time_lost_s) for s in splits) < 1e-6
    pedalled = [s for s in splits if s.target_w > 0]
    assert [s.ridden_power_w for s in pedalled] == pytest.approx(
        [s.target_w for s in pedalled], abs=1e-6
    )
