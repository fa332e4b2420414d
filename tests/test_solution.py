"""`PacingSolution`: the per-km table of a plan, and its JSON document read back."""

import dataclasses
import json
import re

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.solver.result import PacingSolution

STEP_M = 99.93  # the DP's step on a 2997.9 m course split into 30 equal steps
STEPS = 30


def solution(start_m: float = 0.0) -> PacingSolution:
    """30 steps of 99.93 m lasting 9, 10, 11, 9, 10, 11 … s; 200 W (`cp`) on the first 15
    steps, 300 W (`max`) on the last 15; W' balance falling 100 J a step from 8 kJ."""
    step_s = 9.0 + np.arange(STEPS) % 3
    return PacingSolution(
        distance_m=start_m + STEP_M * np.arange(STEPS + 1),
        power_w=np.where(np.arange(STEPS) < 15, 200.0, 300.0),
        speed_mps=np.full(STEPS + 1, 10.0),
        w_j=8000.0 - 100.0 * np.arange(STEPS + 1),
        time_s=np.concatenate(([0.0], np.cumsum(step_s))),
        mode=("cp",) * 15 + ("max",) * 15,
        total_time_s=300.0,
        dp_time_s=300.0,
        preset="paper",
        grid={},
        start={"distance_m": start_m, "v_mps": 10.0, "w_j": 8000.0},
        solve_time_s=0.0,
    )


def test_splits_fall_at_whole_kilometres_with_interpolated_times():
    splits = solution().km_splits()
    # Rows at 1000 m, 2000 m and the finish 30 × 99.93 = 2997.9 m, not at the edges after
    # them (1099.23 m, 2098.53 m).
    assert [s.distance_m for s in splits] == pytest.approx([1000.0, 2000.0, 2997.9], abs=1e-9)
    # 1000 m lies 0.7 m into step 10 (edges at 999.3 m, 99 s; 1099.23 m, 109 s), 2000 m 1.4 m
    # into step 20 (1998.6 m, 199 s; 2098.53 m, 210 s); times linear in distance on a step.
    at_1km_s = 99.0 + 0.7 / STEP_M * 10.0
    at_2km_s = 199.0 + 1.4 / STEP_M * 11.0
    times_s = [s.time_s for s in splits]
    assert times_s == pytest.approx([at_1km_s, at_2km_s, 300.0], abs=1e-9)
    assert at_1km_s == pytest.approx(99.0700490, abs=1e-7)
    # W' balance is linear in distance here: 8000 − 100 J per 99.93 m
    assert [s.w_j for s in splits] == pytest.approx(
        [8000.0 - 100.0 * 1000.0 / STEP_M, 8000.0 - 100.0 * 2000.0 / STEP_M, 5000.0], abs=1e-9
    )
    # the power steps up at step 15 (1498.95 m, 150 s): the second km's mean power is its work
    # over its time
    second_km_w = (200.0 * (150.0 - at_1km_s) + 300.0 * (at_2km_s - 150.0)) / (at_2km_s - at_1km_s)
    powers_w = [s.mean_power_w for s in splits]
    assert powers_w == pytest.approx([200.0, second_km_w, 300.0], abs=1e-9)
    speeds_mps = [s.mean_speed_mps for s in splits]
    assert speeds_mps == pytest.approx(
        [1000.0 / at_1km_s, 1000.0 / (at_2km_s - at_1km_s), 997.9 / (300.0 - at_2km_s)], abs=1e-9
    )
    assert [s.modes for s in splits] == [("cp",), ("cp", "max"), ("max",)]


def test_a_replan_splits_from_the_next_whole_kilometre():
    # started at 1499 m, the plan ends at 4496.9 m: rows at 2, 3 and 4 km, then the finish
    splits = solution(start_m=1499.0).km_splits()
    distances_m = [s.distance_m for s in splits]
    assert distances_m == pytest.approx([2000.0, 3000.0, 4000.0, 4496.9], abs=1e-9)
    # 2000 m is 501 m in: 5 steps (499.65 m, 9 + 10 + 11 + 9 + 10 = 49 s) and 1.35 m of the
    # 11 s step 5
    assert splits[0].time_s == pytest.approx(49.0 + 1.35 / STEP_M * 11.0, abs=1e-9)
    assert splits[0].mean_speed_mps == pytest.approx(501.0 / splits[0].time_s, abs=1e-9)


def test_a_course_of_whole_kilometres_has_no_empty_last_split():
    # 10 steps of 100.0000001 m: the finish is 1 µm past 1 km, which is the finish itself
    plan = solution()
    short = dataclasses.replace(
        plan,
        distance_m=np.linspace(0.0, 1000.000001, 11),
        power_w=plan.power_w[:10],
        speed_mps=plan.speed_mps[:11],
        w_j=plan.w_j[:11],
        time_s=plan.time_s[:11],
        mode=plan.mode[:10],
    )
    splits = short.km_splits()
    assert [s.distance_m for s in splits] == [1000.000001]
    assert splits[0].time_s == pytest.approx(99.0, abs=1e-9)


def test_a_stored_solution_reads_back_as_it_was_written():
    plan = dataclasses.replace(
        solution(start_m=1499.0),
        grid={"step_m": STEP_M, "v_nodes": 25},
        notes=("a note",),
        provenance={
            "solver_version": "0.1.0",
            "course": {"id": 3, "name": "odd", "length_m": 2997.9, "points": 31, "sha256": "ab"},
            "athlete": {"cp_w": 242.0, "awc_j": 7841.0},
            "options": {"v0_mps": 1.0, "max_power_w": 600.0},
        },
    )
    # through JSON text, as the solve's stored result is
    document = json.loads(json.dumps(plan.to_dict()))
    again = PacingSolution.from_dict(document)
    assert again.to_dict() == plan.to_dict()
    # the arrays come back as float arrays of the same values (the km splits read them)
    assert again.distance_m.dtype == np.float64
    assert again.km_splits() == plan.km_splits()
    assert again.mode == plan.mode and again.notes == ("a note",)
    assert again.provenance["options"]["max_power_w"] == 600.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"format": "pacinglab.athlete"},
            "format 'pacinglab.athlete' version 1; expected",
        ),
        ({"version": 2}, "format 'pacinglab.solution' version 2; expected"),
        ({"time_s": None}, "the solution lacks time_s"),
    ],
)
def test_a_document_of_another_kind_is_refused_by_name(change, message):
    document = solution().to_dict()
    document.update(change)
    document = {key: value for key, value in document.items() if value is not None}
    with pytest.raises(InputError, match=re.escape(message)):
        PacingSolution.from_dict(document)
