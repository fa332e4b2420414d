"""Segmented plans: the breakpoint programme against brute force, and the plans' cost when
ridden in the accurate simulator against the full solution."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.parameters import Physiology
from pacinglab.physics.simulate import simulate
from pacinglab.plans import best_breakpoints, default_segment_count, segment_solution
from pacinglab.solver.solve import solve

from conftest import TABLE_II
from plan_courses import KINDS, PLAN_RIDER, plan_course, plan_problem

SUB_14 = Physiology(**TABLE_II[14])
LENGTH_M = 20000.0


def reference_cost(duration_s, power_w, edges) -> float:
    """Σ over segments of Σ Δt (p − P̄)², P̄ the time-weighted mean, computed segment by segment."""
    total = 0.0
    for a, b in itertools.pairwise(edges):
        mean = np.average(power_w[a:b], weights=duration_s[a:b])
        total += float(np.sum(duration_s[a:b] * (power_w[a:b] - mean) ** 2))
    return total


def brute_force(duration_s, power_w, count, forced=()):
    """The lowest cost over every choice of at most `count` segments (with the forced edges)."""
    steps = power_w.size
    best = np.inf
    for n in range(1, count + 1):
        for inner in itertools.combinations(range(1, steps), n - 1):
            if not set(forced) <= set(inner):
                continue
            best = min(best, reference_cost(duration_s, power_w, (0, *inner, steps)))
    return best


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("count", [1, 2, 3, 4])
def test_breakpoints_are_the_brute_force_optimum(seed, count):
    rng = np.random.default_rng(seed)
    duration_s = rng.uniform(5.0, 40.0, 9)
    power_w = rng.uniform(0.0, 500.0, 9)
    forced = (3,) if seed % 2 and count > 1 else ()
    edges = best_breakpoints(duration_s, power_w, count, forced=forced)
    assert edges[0] == 0 and edges[-1] == 9 and len(edges) - 1 <= count
    assert set(forced) <= set(edges)
    found = reference_cost(duration_s, power_w, edges)
    assert found == pytest.approx(
        brute_force(duration_s, power_w, count, forced), rel=1e-9, abs=1e-6
    )


def test_a_forced_breakpoint_needs_two_segments():
    with pytest.raises(InputError, match="1 forced breakpoints need at least 2 segments"):
        best_breakpoints(np.ones(4), np.arange(4.0), 1, forced=(2,))


def test_as_many_segments_as_steps_cost_nothing():
    power_w = np.array([300.0, 250.0, 0.0, 400.0])
    edges = best_breakpoints(np.ones(4), power_w, 10)
    assert edges == (0, 1, 2, 3, 4)


def test_equal_powers_merge_into_one_segment():
    # Three steps at one power cost nothing as one segment; fewer segments win a tie.
    assert best_breakpoints(np.ones(3), np.full(3, 250.0), 3) == (0, 3)


@pytest.mark.parametrize(
    ("length_m", "expected"), [(600.0, 2), (20000.0, 33), (40000.0, 60), (180000.0, 60)]
)
def test_default_count_is_one_segment_per_600_m_up_to_60(length_m, expected):
    assert default_segment_count(length_m) == expected


@pytest.fixture(scope="module")
def solved():
    """The four 20 km courses solved for Table II subject 14 (default grid)."""
    return {
        kind: (plan_course(kind, LENGTH_M), solve(plan_course(kind, LENGTH_M), PLAN_RIDER, SUB_14))
        for kind in KINDS
    }


# The targets: 0.2 % at the default count and 0.5 % at half of it, measured here on
# all four kinds (they hold on flat and steep too).
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("share", "limit_percent"), [(1.0, 0.2), (0.5, 0.5)])
def test_segmented_plan_costs_little_and_stays_within_the_limit(solved, kind, share, limit_percent):
    course, solution = solved[kind]
    count = int(default_segment_count(LENGTH_M) * share)
    plan = segment_solution(solution, plan_problem(course, SUB_14), segments=count)
    assert len(plan.segments) <= count
    assert plan.cost.cost_percent <= limit_percent
    # Ridden again, independently, exactly at the targets: never over the limit, W' ≥ 0.
    ridden = simulate(course, PLAN_RIDER, SUB_14, plan.power_plan(), v0_mps=1.0)
    assert ridden.finished and not ridden.violations and not ridden.limited
    assert ridden.min_w_j >= 0.0
    assert ridden.total_time_s == pytest.approx(plan.cost.total_time_s, rel=1e-9)
    assert plan.cost.cost_s == pytest.approx(ridden.total_time_s - solution.total_time_s)
    # The segments tile the course and their times are the ride's.
    starts = [s.start_m for s in plan.segments]
    ends = [s.end_m for s in plan.segments]
    assert starts[0] == 0.0 and ends[-1] == LENGTH_M and starts[1:] == ends[:-1]
    assert plan.segments[-1].end_time_s == pytest.approx(ridden.total_time_s)
    for segment in plan.segments:
        assert segment.power_low_w <= segment.power_w <= segment.power_high_w


def test_the_start_is_its_own_segment(solved):
    _, solution = solved["flat"]
    plan = segment_solution(solution, SUB_14)
    start_steps = next(k for k, mode in enumerate(solution.mode) if mode != "max")
    assert start_steps >= 1
    first = plan.segments[0]
    assert first.kind == "start"
    assert first.end_m == solution.distance_m[start_steps]
    assert first.cue.startswith("start hard:")


def test_without_the_course_times_are_the_solutions(solved):
    _, solution = solved["hilly"]
    plan = segment_solution(solution, SUB_14, segments=10)
    assert plan.cost is None
    for segment in plan.segments:
        assert segment.end_time_s == pytest.approx(
            np.interp(segment.end_m, solution.distance_m, solution.time_s)
        )


def test_targets_never_ask_more_than_the_limit_on_the_solutions_balance(solved):
    _, solution = solved["steep"]
    plan = segment_solution(solution, SUB_14)
    for segment in plan.segments:
        inside = (solution.distance_m >= segment.start_m) & (solution.distance_m <= segment.end_m)
        lowest_limit = np.min(SUB_14.cp_w + SUB_14.alpha_per_s * solution.w_j[inside])
        assert segment.power_w <= lowest_limit - 2.0 + 1e-9


def test_climb_cues_name_the_power_and_the_top(solved):
    course, solution = solved["steep"]
    plan = segment_solution(solution, plan_problem(course, SUB_14))
    # The course climbs 8 % from 0 to 1 km, 3 to 4 km, …: a segment ending at a top says so,
    # one followed by more of the climb says where it ends.
    tops = [s for s in plan.segments if s.kind == "climb" and s.end_m % 3000.0 == 1000.0]
    assert tops
    for segment in tops:
        km = segment.end_m / 1000
        assert segment.cue == f"seated, hold {segment.power_w:.0f} W to the top, km {km:.1f}"
    for segment, following in itertools.pairwise(plan.segments):
        if segment.kind == following.kind == "climb" and segment.end_m % 3000.0 < 1000.0:
            km = segment.end_m / 1000
            assert segment.cue == f"climb at {segment.power_w:.0f} W to km {km:.1f}"


@pytest.mark.parametrize("count", [0, -3, 2.5, True])
def test_a_count_below_one_is_refused(solved, count):
    _, solution = solved["flat"]
    with pytest.raises(InputError, match="whole number ≥ 1"):
        segment_solution(solution, SUB_14, segments=count)


def test_a_replan_from_mid_course_is_segmented_from_its_start(solved):
    # From 5 km at 10 m/s with 4000 J left: the plan covers 5-20 km, its clock starts there.
    course, _ = solved["rolling"]
    solution = solve(course, PLAN_RIDER, SUB_14, from_distance_m=5000.0, v0_mps=10.0,
                     w0_j=4000.0)  # fmt: skip
    problem = plan_problem(course, SUB_14, distance_m=5000.0, speed_mps=10.0, w_j=4000.0)
    plan = segment_solution(solution, problem)
    assert plan.start_m == 5000.0 and plan.end_m == LENGTH_M
    assert len(plan.segments) <= default_segment_count(15000.0) == 25
    assert plan.total_time_s == pytest.approx(plan.cost.total_time_s)
    assert plan.cost.cost_percent <= 0.2
    assert plan.cost.min_w_j >= 0.0 and not plan.cost.over_limit
