"""Plans with constraints, each a constraint of the same DP: a finish reserve (terminal cost),
a cap on the average power and a target time (a multiplier μ on the work)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pacinglab.athlete_profile import parse_athlete
from pacinglab.errors import FieldError, InputError
from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import constant_power_plan, simulate
from pacinglab.solver import constraints as constraints_module
from pacinglab.solver import solve as solve_module
from pacinglab.solver.constraints import AVERAGE_POWER_TOLERANCE_W, TARGET_TIME_TOLERANCE_S
from pacinglab.solver.grid import FINISH_RESERVE_MARGIN_J
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.result import PacingSolution
from pacinglab.solver.solve import solve

from support.subjects import TABLE_II

RIDER = Rider(total_mass_kg=70.0, cda_m2=0.3, crr=0.004)
SUB_14 = Physiology(**TABLE_II[14])
W_SPACING_J = SUB_14.awc_j / 32  # the default grid's 33 W' nodes


@pytest.fixture(scope="module")
def course() -> Course:
    """2.5 km of ±4 % hills (25 m sections)."""
    s = (np.arange(100) + 0.5) * 25.0
    grade = 0.04 * np.sin(2 * np.pi * s / 1250.0)
    return Course(np.arange(101) * 25.0, np.r_[0.0, np.cumsum(grade * 25.0)], name="hills")


@pytest.fixture(scope="module")
def fastest(course) -> PacingSolution:
    return solve(course, RIDER, SUB_14)


def work_j(solution: PacingSolution) -> float:
    return float(np.sum(solution.power_w * np.diff(solution.time_s)))


def constant_power_time_s(course: Course, power_w: float) -> float:
    return simulate(course, RIDER, SUB_14, constant_power_plan(course, power_w)).total_time_s


# ---------------------------------------------------------------- the finish reserve


def test_a_zero_reserve_is_the_unconstrained_plan(course, fastest) -> None:
    # R = 0 leaves the terminal cost at 0 everywhere: the very same DP, the very same plan
    plan = solve(course, RIDER, SUB_14, reserve_j=0.0)
    np.testing.assert_array_equal(plan.power_w, fastest.power_w)
    assert plan.total_time_s == fastest.total_time_s
    assert plan.constraint["reserve_j"] == 0.0 and plan.constraint["sweeps"] == 1
    assert fastest.w_j[-1] < 200.0  # the fastest plan empties the tank by the finish


def test_the_reserve_is_kept_and_a_larger_one_never_makes_the_plan_faster(course, fastest):
    times = [fastest.total_time_s]
    for reserve_j in (1500.0, 4000.0):
        plan = solve(course, RIDER, SUB_14, reserve_j=reserve_j)
        # w_N ≥ R in the simulator's replay, and no more than one W' node above it: a larger
        # reserve than asked for would be time given away
        assert reserve_j <= plan.w_j[-1] <= reserve_j + FINISH_RESERVE_MARGIN_J + W_SPACING_J
        assert plan.constraint["reserve_left_j"] == plan.w_j[-1]
        times.append(plan.total_time_s)
    # relaxing a constraint never costs time: t(0) ≤ t(1500) ≤ t(4000)
    assert times == sorted(times)
    assert times[2] > times[0] + 1.0  # 4 kJ less to spend costs seconds on a 2.5 km course


def test_a_reserve_above_the_awc_is_refused(course) -> None:
    with pytest.raises(InputError, match=r"reserve_j = 9000 J is outside 0–7841 J"):
        solve(course, RIDER, SUB_14, reserve_j=9000.0)


# ---------------------------------------------------------------- the average-power cap


def test_a_cap_above_the_fastest_plans_average_changes_nothing(course, fastest) -> None:
    plan = solve(course, RIDER, SUB_14, max_avg_power_w=600.0)
    np.testing.assert_array_equal(plan.power_w, fastest.power_w)
    assert plan.constraint["work_weight_s_per_j"] == 0.0


def test_the_cap_holds_and_the_plan_beats_constant_power_at_the_cap(course, fastest) -> None:
    average_w = work_j(fastest) / fastest.total_time_s
    assert average_w > 250.0
    times = [fastest.total_time_s]
    for cap_w in (240.0, 220.0):
        plan = solve(course, RIDER, SUB_14, max_avg_power_w=cap_w)
        achieved = plan.constraint["average_power_w"]
        assert cap_w - AVERAGE_POWER_TOLERANCE_W <= achieved <= cap_w
        assert achieved == pytest.approx(work_j(plan) / plan.total_time_s, rel=1e-12)
        # riding the cap steadily is one plan of average cap: the optimum can only be faster
        # (to within the DP's 0.1 %)
        assert plan.total_time_s <= constant_power_time_s(course, cap_w) * 1.001
        times.append(plan.total_time_s)
    assert times == sorted(times)  # a lower cap never makes the plan faster


@pytest.mark.parametrize("options", [{"max_avg_power_w": 220.0}, {"target_time_s": 257.0}])
def test_the_coarse_search_starts_the_fine_one_near_its_multiplier(course, options) -> None:
    # μ prices the work in the problem itself, so a coarser grid's plan of the same bound has
    # nearly the same μ: within 10 % (1–6 % on this course). The search for μ runs on that grid
    # first (steps twice as long, 9 speed, 9 W' and 17 power nodes), then on the fine grid from
    # there
    plan = solve(course, RIDER, SUB_14, **options)
    coarse = solve(course, RIDER, SUB_14, step_m=200.0, v_nodes=9, w_nodes=9, u_nodes=17,
                   **options)  # fmt: skip
    fine_mu = plan.constraint["work_weight_s_per_j"]
    assert coarse.constraint["work_weight_s_per_j"] == pytest.approx(fine_mu, rel=0.1)
    assert plan.constraint["coarse_sweeps"] >= 1
    if "max_avg_power_w" in options:
        # 4 sweeps of the fine grid (the fastest plan's among them; 3 on the narrow bands of
        # the search) where the search from the first guess alone took 5
        assert plan.constraint["sweeps"] == 4


def test_a_cap_no_plan_can_keep_to_is_refused_after_both_searches() -> None:
    # 2 km at 8 %: the solver's speeds there start at half the steady speed at CP
    # (`LOW_SPEED_FACTOR`; 242 W holds about 3.9 m/s, so 1.9 m/s), and holding 1.9 m/s takes
    # 1.9 × 70 × 9.81 × (0.08 + 0.004) = 110 W at the wheel: no plan of the DP averages 60 W.
    # The coarse search finds none, the fine one then none either, and the cap is refused
    distance_m = np.arange(0.0, 2001.0, 25.0)
    climb = Course(distance_m, 0.08 * distance_m)
    with pytest.raises(InputError, match="no plan finishes this course at an average of 60 W"):
        solve(climb, RIDER, SUB_14, max_avg_power_w=60.0)


def test_the_paper_grid_searches_on_its_own_grid_alone(course) -> None:
    plan = solve(course, RIDER, SUB_14, preset="paper", max_avg_power_w=240.0)
    assert plan.constraint["coarse_sweeps"] == 0
    achieved = plan.constraint["average_power_w"]
    assert 240.0 - AVERAGE_POWER_TOLERANCE_W <= achieved <= 240.0


# ---------------------------------------------------------------- the target time


def test_the_fastest_time_as_target_is_the_fastest_plan(course, fastest) -> None:
    plan = solve(course, RIDER, SUB_14, target_time_s=fastest.total_time_s)
    assert work_j(plan) == pytest.approx(work_j(fastest), rel=1e-9)
    assert plan.total_time_s == pytest.approx(fastest.total_time_s, abs=1e-9)


def test_a_later_target_finishes_by_then_with_less_work_than_constant_power(course, fastest):
    target_s = round(fastest.total_time_s * 1.04)
    plan = solve(course, RIDER, SUB_14, target_time_s=target_s)
    tolerance_s = max(TARGET_TIME_TOLERANCE_S, 1e-3 * target_s)
    assert target_s - tolerance_s <= plan.total_time_s <= target_s
    assert plan.constraint["finish_time_s"] == plan.total_time_s
    assert plan.constraint["work_j"] < work_j(fastest)
    # the constant power that finishes at exactly T (bisection on the simulator) is one plan
    # within T: the least-work plan does no more work than it (to within the DP's 0.1 %)
    low, high = 100.0, 400.0
    for _ in range(40):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if constant_power_time_s(course, middle) > target_s else (
            low, middle)  # fmt: skip
    assert plan.constraint["work_j"] <= high * target_s * 1.001
    later = solve(course, RIDER, SUB_14, target_time_s=target_s + 15.0)
    assert later.constraint["work_j"] < plan.constraint["work_j"]  # more time, less work


def test_a_target_faster_than_the_optimum_is_refused_saying_the_optimum(course, fastest):
    fastest_s = fastest.total_time_s
    with pytest.raises(InputError, match=rf"faster than the fastest plan.*\({fastest_s:.1f} s\)"):
        solve(course, RIDER, SUB_14, target_time_s=fastest_s - 20.0)


def test_a_cap_and_a_target_together_are_refused(course) -> None:
    with pytest.raises(InputError, match="either a cap on the average power or a target time"):
        solve(course, RIDER, SUB_14, max_avg_power_w=220.0, target_time_s=600.0)


# ---------------------------------------------------------------- the fastest plan of a bound


def steep_climb() -> Course:
    """6 km: 1.5 km flat, 1 km at 12 %, 1 km flat, 700 m down at 8 %, 1.8 km flat; the plan
    surges into the climb and out of it, far from steady riding."""
    distance_m = np.arange(0.0, 6001.0, 25.0)
    grade = np.where((distance_m > 1500) & (distance_m <= 2500), 0.12, 0.0)
    grade = np.where((distance_m > 3500) & (distance_m <= 4200), -0.08, grade)
    return Course(distance_m, np.r_[0.0, np.cumsum(grade[1:] * 25.0)], name="steep")


FASTEST_AGREEMENT = 5e-4
"""The fastest plan of a bound, swept on 10 speed nodes around the coarse grid's path, against
the whole band's: a narrow band changes the cost-to-go only through the nodes at its edges,
more than two nodes from the path, so it may move the plan by a fraction of the DP's own 0.1 %
(`STEADY_TOLERANCE`); half of it is asked for (on these courses the plans are the same)."""


@pytest.mark.parametrize("which", ["hills", "steep"])
def test_a_bounds_fastest_plan_is_swept_on_a_narrow_band_and_is_the_unconstrained_one(
    which, course, fastest, monkeypatch
) -> None:
    if which == "steep":
        course = steep_climb()
        fastest = solve(course, RIDER, SUB_14)
    average_w = work_j(fastest) / fastest.total_time_s
    swept: list[tuple[float, int, int]] = []
    plan_of = solve_module._plan

    def recorded(problem, work_weight, warm_start, *args):
        plan = plan_of(problem, work_weight, warm_start, *args)
        swept.append((work_weight, problem.grid.v_nodes, plan.bands.nodes))
        return plan

    for module in (solve_module, constraints_module):  # the fastest plan, then the search
        monkeypatch.setattr(module, "_plan", recorded)
    cap_w = round(average_w - 10.0)
    plan = solve(course, RIDER, SUB_14, max_avg_power_w=cap_w)
    # μ = 0 on the coarse grid's 9 speed nodes, then on 10 of the default grid's 25: the whole
    # band is never swept
    assert [entry for entry in swept if entry[0] == 0.0] == [(0.0, 9, 9), (0.0, 25, 10)]
    assert all(nodes < 25 for _, grid_nodes, nodes in swept if grid_nodes == 25)
    fastest_s = plan.constraint["fastest_time_s"]
    assert fastest_s == pytest.approx(fastest.total_time_s, rel=FASTEST_AGREEMENT)
    assert cap_w - AVERAGE_POWER_TOLERANCE_W <= plan.constraint["average_power_w"] <= cap_w
    assert plan.total_time_s > fastest.total_time_s  # the cap binds


@pytest.mark.parametrize("which", ["hills", "steep"])
def test_a_target_just_above_the_fastest_time_is_met_and_one_just_below_refused(
    which, course, fastest
) -> None:
    if which == "steep":
        course = steep_climb()
        fastest = solve(course, RIDER, SUB_14)
    fastest_s = fastest.total_time_s
    tolerance_s = max(TARGET_TIME_TOLERANCE_S, 1e-3 * fastest_s)
    # within the tolerance above or below: the fastest plan itself, the unconstrained solve's
    # to within the narrow band's agreement (μ = 0, the same work)
    for target_s in (fastest_s + 0.5 * tolerance_s, fastest_s - 0.5 * tolerance_s):
        plan = solve(course, RIDER, SUB_14, target_time_s=target_s)
        assert plan.constraint["work_weight_s_per_j"] == 0.0
        assert plan.total_time_s == pytest.approx(fastest_s, rel=FASTEST_AGREEMENT)
        assert plan.constraint["fastest_time_s"] == plan.total_time_s
        assert plan.constraint["work_j"] == pytest.approx(work_j(fastest), rel=FASTEST_AGREEMENT)
    # 2 s above: a plan with less work that finishes within it, to the target's own tolerance
    target_s = fastest_s + 2.0
    plan = solve(course, RIDER, SUB_14, target_time_s=target_s)
    assert target_s - max(TARGET_TIME_TOLERANCE_S, 1e-3 * target_s) <= plan.total_time_s <= target_s
    assert plan.constraint["work_j"] < work_j(fastest)
    assert plan.constraint["fastest_time_s"] == pytest.approx(fastest_s, rel=FASTEST_AGREEMENT)
    # twice the tolerance below: refused, naming the fastest time the bound's solve finds
    named_s = plan.constraint["fastest_time_s"]
    with pytest.raises(InputError, match=rf"faster than the fastest plan.*\({named_s:.1f} s\)"):
        solve(course, RIDER, SUB_14, target_time_s=fastest_s - 2.0 * tolerance_s)


# ---------------------------------------------------------------- the request and the document


@pytest.fixture
def profile():
    return parse_athlete({**TABLE_II[14], "mass_kg": 62.0})


@pytest.mark.parametrize(
    ("options", "field", "words"),
    [
        ({"reserve_j": -1.0}, "reserve_j", "reserve_j = -1 J is outside 0–7841 J"),
        ({"reserve_j": 8000.0}, "reserve_j", "reserve_j = 8000 J is outside 0–7841 J"),
        ({"max_avg_power_w": 10.0}, "max_avg_power_w", "max_avg_power_w = 10 is outside 30–2500"),
        ({"target_time_s": -5.0}, "target_time_s", "target_time_s = -5 is outside 10–172800 s"),
        ({"max_avg_power_w": 200.0, "target_time_s": 900.0}, "target_time_s", "do not go together"),
    ],
)
def test_the_request_refuses_bad_constraints(course, profile, options, field, words) -> None:
    with pytest.raises(FieldError, match=words) as raised:
        SolveRequest.from_options(course, profile, options).validate()
    assert raised.value.loc == (field,)


def test_the_solution_document_carries_the_constraint(course, profile) -> None:
    request = SolveRequest.from_options(course, profile, {"reserve_j": 2000.0})
    solution = request.solve()
    document = solution.to_dict()
    assert document["provenance"]["options"]["reserve_j"] == 2000.0
    constraint = document["constraint"]
    assert constraint["reserve_j"] == 2000.0 and constraint["target_time_s"] is None
    assert constraint["reserve_left_j"] >= 2000.0
    assert constraint["finish_time_s"] == document["total_time_s"]
    assert PacingSolution.from_dict(document).constraint == constraint
    assert "constraint" not in solve(course, RIDER, SUB_14, step_m=500.0).to_dict()


def test_solve_cli_prints_what_the_constraint_achieves(cli, tmp_path, athlete) -> None:
    path = tmp_path / "course.csv"
    rows = ["distance_m,elevation_m"] + [f"{d},{0.02 * d:.2f}" for d in range(0, 1501, 25)]
    path.write_text("\n".join(rows) + "\n")
    code, out, err = cli("solve", "--course", path, "--athlete", athlete, "--reserve-j", 1500,
                         "--json")  # fmt: skip
    assert code == 0, err
    document = json.loads(out)
    assert document["constraint"]["reserve_left_j"] >= 1500.0
    code, out, err = cli("solve", "--course", path, "--athlete", athlete, "--reserve-j", 1500)
    assert code == 0, err
    assert "plan held to a W' reserve of 1500 J at the finish" in out
    assert f"W' left {document['constraint']['reserve_left_j']:.0f} J" in out
    code, _, err = cli("solve", "--course", path, "--athlete", athlete,
                       "--max-avg-power-w", 200, "--target-time-s", 400)  # fmt: skip
    assert code == 2 and "not allowed with argument" in err
