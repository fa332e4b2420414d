"""Where watts matter most: the marginal values read from the DP's cost-to-go against finite
differences of re-solves (`pacinglab.solver.insights`).

The re-solves are the reference: `s_per_kj` at a step start against the DP time of re-plans
from the DP's own state there with ±0.5 kJ of W' (one-sided from below at a full tank), and
`s_per_w` of a km against whole-course re-solves with ±5 W more at the pedals over that km
(`solver_reference.dp_time_with_extra_power`). A 3 km course keeps each re-solve near 0.1 s.

Tolerances, from the grid: both sides are differences of the same piecewise-bilinear J, the
DP's over ±Δw = AWC/32 = 245 J (±1 W), the re-solves' over ±500 J (±5 W), so they agree where
J is straight over 1 kJ (10 W) and part where its slope turns within that span: 5 %, the
target. An absolute floor covers the values near zero at the finish: each re-solve's value is
the minimum over a power grid of 33 nodes refined by 4 golden-section steps (±2.5 W at 17 W
spacing), whose error in the time is second order, about 1e-3 s; over 1 kJ (10 W) that is
0.01 s/kJ (1e-4 s/W), and twice that is allowed.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pacinglab.errors import FieldError, InputError
from pacinglab.physics.parameters import Physiology
from pacinglab.solver.insights import km_segments, step_shares
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.result import PacingSolution
from pacinglab.solver.solve import solve

from support.plan_courses import PLAN_RIDER, plan_course
from support.solver_reference import dp_time_with_extra_power
from support.subjects import TABLE_II

SUB_14 = Physiology(**TABLE_II[14])
RELATIVE = 0.05
S_PER_KJ_FLOOR = 0.02
S_PER_W_FLOOR = 2e-4
ENERGY_STEP_J = 500.0
POWER_STEP_W = 5.0


@pytest.fixture(scope="module")
def hilly():
    """3 km of the 5 km-period hill: a 2.5 km climb of up to 5 %, then the start of the
    descent."""
    course = plan_course("hilly", 3000.0)
    return course, solve(course, PLAN_RIDER, SUB_14, insights=True)


def _dp_time_from(course, distance_m, speed_mps, w_j) -> float:
    return solve(
        course, PLAN_RIDER, SUB_14, from_distance_m=distance_m, v0_mps=speed_mps,
        w0_j=w_j,
    ).dp_time_s  # fmt: skip


def test_asking_for_insights_leaves_the_plan_bit_identical(hilly) -> None:
    course, with_insights = hilly
    plain = solve(course, PLAN_RIDER, SUB_14)
    assert plain.insights is None and "insights" not in plain.to_dict()
    for name in ("power_w", "speed_mps", "w_j", "time_s"):
        assert np.array_equal(getattr(plain, name), getattr(with_insights, name)), name
    assert (plain.dp_time_s, plain.total_time_s) == (
        with_insights.dp_time_s,
        with_insights.total_time_s,
    )


def test_the_document_carries_the_four_arrays_aligned(hilly) -> None:
    _, solution = hilly
    document = json.loads(json.dumps(solution.to_dict(), allow_nan=False))
    insights = document["insights"]
    assert set(insights) == {"distance_m", "s_per_kj", "km_start_m", "s_per_w"}
    assert insights["distance_m"] == document["distance_m"][:-1]  # the steps' starts
    assert len(insights["s_per_kj"]) == len(document["power_w"])
    assert insights["km_start_m"] == [0.0, 1000.0, 2000.0]
    assert len(insights["s_per_w"]) == 3
    back = PacingSolution.from_dict(document).insights
    assert np.array_equal(back.s_per_kj, solution.insights.s_per_kj)
    assert back.km_end_m.tolist() == [1000.0, 2000.0, 3000.0]


@pytest.mark.parametrize("step", [0, 8, 16, 24])
def test_s_per_kj_is_the_slope_of_re_solves_in_w(hilly, step) -> None:
    course, solution = hilly
    insights = solution.insights
    at_m, speed, w = (
        insights.distance_m[step],
        insights.dp_speed_mps[step],
        insights.dp_w_j[step],
    )
    top = w + ENERGY_STEP_J
    if top > SUB_14.awc_j:  # a full tank: one-sided from below
        top = w
    bottom = max(w - ENERGY_STEP_J, 0.0)
    finite = (
        _dp_time_from(course, at_m, speed, bottom) - _dp_time_from(course, at_m, speed, top)
    ) / ((top - bottom) / 1000.0)
    assert finite > 0.0  # more W' is never slower
    assert insights.s_per_kj[step] == pytest.approx(finite, rel=RELATIVE, abs=S_PER_KJ_FLOOR), (
        at_m,
        w,
    )


def test_s_per_w_is_the_time_re_solves_save_with_five_watts_over_the_km(hilly) -> None:
    course, solution = hilly
    insights = solution.insights
    for start_m, end_m, saved in zip(
        insights.km_start_m, insights.km_end_m, insights.s_per_w, strict=True
    ):
        more, less = (
            dp_time_with_extra_power(
                course, PLAN_RIDER, SUB_14, extra_w=sign * POWER_STEP_W, from_m=start_m, to_m=end_m
            )
            for sign in (1.0, -1.0)
        )
        finite = (less - more) / (2.0 * POWER_STEP_W)
        assert finite > 0.0
        assert saved == pytest.approx(finite, rel=RELATIVE, abs=S_PER_W_FLOOR), start_m


def test_a_watt_on_the_climb_saves_more_than_on_the_descent() -> None:
    # 1 km at 8 % then 2 km at −3 %: the climb takes about three times as long per km, and at a
    # third of the speed a watt pushes with three times the force (F = η·P/v, Eq. 9), so the
    # climb's kilometre is where an extra watt buys the most time.
    course = plan_course("steep", 3000.0)
    insights = solve(course, PLAN_RIDER, SUB_14, insights=True).insights
    climb, first_descent, second_descent = insights.s_per_w
    assert climb > 3.0 * max(first_descent, second_descent) > 0.0


def test_kilometres_follow_the_per_km_table_and_steps_share_a_cut() -> None:
    starts, ends = km_segments(np.array([1499.0, 1600.0, 2100.0, 2600.0, 3100.0]))
    assert starts.tolist() == [1499.0, 2000.0, 3000.0]
    assert ends.tolist() == [2000.0, 3000.0, 3100.0]
    # the step 1600-2100 m lies 400 m before 2 km and 100 m after it
    edges = np.array([1499.0, 1600.0, 2100.0, 2600.0, 3100.0])
    assert step_shares(edges, 2000.0, 3000.0) == pytest.approx([0.0, 0.2, 1.0, 0.8])


def test_the_option_is_true_or_false(hilly) -> None:
    from pacinglab.athlete_profile import parse_athlete

    course, _ = hilly
    athlete = parse_athlete({**TABLE_II[14], "mass_kg": 70.0})
    with pytest.raises(FieldError, match="insights = 'yes' is not true or false"):
        SolveRequest.from_options(course, athlete, {"insights": "yes"}).validate()
    request = SolveRequest.from_options(course, athlete, {"insights": True}).validate()
    assert request.options()["insights"] is True
    # the paper's nearest-node grid has a cost-to-go with steps in W', no slope to read
    with pytest.raises(FieldError, match="insights = true with preset = 'paper'") as refused:
        SolveRequest.from_options(course, athlete, {"insights": True, "preset": "paper"}).validate()
    assert refused.value.loc == ("insights",)
    with pytest.raises(InputError, match="insights need the default or fine preset"):
        solve(course, PLAN_RIDER, SUB_14, preset="paper", insights=True)
