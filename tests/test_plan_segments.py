"""Segmented plans: the breakpoint programme against brute force, and the plans' cost when
ridden in the accurate simulator against the full solution.

The sizes a rider can hold: no segment under 30 s of riding but the start, at most one per
1.6 km; the costs: the default plan within 0.5 % of the solution, a 10-segment plan within
1.0 %, both ridden exactly as written without going over the limit of Eq. (5) or below W' = 0.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.io.plans import parse_power_plan
from pacinglab.physics.parameters import Physiology
from pacinglab.physics.simulate import PowerPlan, simulate
from pacinglab.plans import best_breakpoints, default_segment_count, plan_cost, segment_solution
from pacinglab.plans.formats import segments_csv
from pacinglab.plans.segments import MIN_SEGMENT_S
from pacinglab.solver.solve import solve

from support.plan_courses import KINDS, PLAN_RIDER, plan_course, plan_problem
from support.subjects import SUB_14, TABLE_II

LENGTH_M = 20000.0


def reference_cost(duration_s, power_w, edges) -> float:
    """Σ over segments of Σ Δt (p − P̄)², P̄ the time-weighted mean, computed segment by segment."""
    total = 0.0
    for a, b in itertools.pairwise(edges):
        mean = np.average(power_w[a:b], weights=duration_s[a:b])
        total += float(np.sum(duration_s[a:b] * (power_w[a:b] - mean) ** 2))
    return total


def brute_force(duration_s, power_w, count, forced=(), weight_s=None, min_duration_s=0.0):
    """The lowest cost over every choice of at most `count` segments (with the forced edges),
    each `min_duration_s` long but the one before the first forced edge, weighed by
    `weight_s` (default `duration_s`)."""
    steps = power_w.size
    weight_s = duration_s if weight_s is None else weight_s
    best = np.inf
    for n in range(1, count + 1):
        for inner in itertools.combinations(range(1, steps), n - 1):
            if not set(forced) <= set(inner):
                continue
            edges = (0, *inner, steps)
            short = [
                duration_s[a:b].sum() < min_duration_s
                for a, b in itertools.pairwise(edges)
                if not (a == 0 and forced and b == min(forced))
            ]
            if any(short):
                continue
            best = min(best, weighed_cost(weight_s, power_w, edges))
    return best


def weighed_cost(weight_s, power_w, edges) -> float:
    """`reference_cost` with weights that may be 0 (a segment of zero weight costs nothing)."""
    total = 0.0
    for a, b in itertools.pairwise(edges):
        if weight_s[a:b].sum() > 0:
            mean = np.average(power_w[a:b], weights=weight_s[a:b])
            total += float(np.sum(weight_s[a:b] * (power_w[a:b] - mean) ** 2))
    return total


@pytest.mark.parametrize("seed", range(6))
def test_shortest_segments_and_freewheel_weights_match_brute_force(seed):
    # Steps of 5-40 s, a segment at least 45 s (the start, before edge 2, excepted), a third
    # of the steps freewheeling (weight 0): the programme's plan costs what the best plan
    # that keeps those rules costs, found by trying every plan.
    rng = np.random.default_rng(100 + seed)
    duration_s = rng.uniform(5.0, 40.0, 10)
    power_w = rng.uniform(100.0, 500.0, 10)
    weight_s = np.where(rng.uniform(size=10) < 0.33, 0.0, duration_s)
    edges = best_breakpoints(duration_s, power_w, 4, forced=(2,), weight_s=weight_s,
                             min_duration_s=45.0)  # fmt: skip
    assert all(duration_s[a:b].sum() >= 45.0 for a, b in itertools.pairwise(edges[1:]))
    assert weighed_cost(weight_s, power_w, edges) == pytest.approx(
        brute_force(duration_s, power_w, 4, (2,), weight_s, 45.0), rel=1e-9, abs=1e-6
    )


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


# One segment per whole 1.6 km: 25 on 40 km, 22 on Monaco–Nice's 35.2 km, at least 2 (the
# start and the rest), at most 60.
@pytest.mark.parametrize(
    ("length_m", "expected"),
    [(600.0, 2), (20000.0, 12), (35200.0, 22), (40000.0, 25), (180000.0, 60)],
)
def test_a_default_plan_has_at_most_one_segment_per_1_6_km(length_m, expected):
    assert default_segment_count(length_m) == expected


def check_rider_sized(plan, length_m):
    """No segment under 30 s of the ride but the start, at most one per whole 1.6 km."""
    assert len(plan.segments) <= max(2, math.floor(length_m / 1600.0))
    times = [0.0] + [s.end_time_s for s in plan.segments]
    for segment, begin_s, end_s in zip(plan.segments, times[:-1], times[1:], strict=True):
        if segment.kind != "start":
            assert end_s - begin_s >= MIN_SEGMENT_S, segment


def check_rideable(plan, problem):
    """Ridden exactly as written (the limit not held): never over CP + alpha·w, W' ≥ 0, and the
    finish the plan's cost says; and so is its segments CSV as `pacinglab simulate --plan`
    reads it (targets rounded down to 0.1 W, freewheel stretches and edges to 0.1 m), within
    4e-4 of that finish: under 0.1 W less on targets of ~250 W is 0.04 % of the power, and the
    speed is at most proportional to the power (on a climb)."""
    ridden = problem.ride(plan.power_plan(), enforce_power_limit=False)
    assert ridden.finished and not ridden.violations
    assert ridden.min_w_j >= 0.0
    assert ridden.total_time_s == pytest.approx(plan.cost.total_time_s, rel=1e-9)
    assert not plan.cost.limit_cuts and not plan.cost.over_limit
    downloaded = parse_power_plan(segments_csv(plan)).power_plan(problem.end_m)
    ridden = problem.ride(downloaded, enforce_power_limit=False)
    assert ridden.finished and not ridden.violations
    assert ridden.min_w_j >= 0.0
    assert ridden.total_time_s == pytest.approx(plan.cost.total_time_s, rel=4e-4)


@pytest.fixture(scope="module")
def solved():
    """The four 20 km courses solved for Table II subject 14 (default grid)."""
    return {
        kind: (plan_course(kind, LENGTH_M), solve(plan_course(kind, LENGTH_M), PLAN_RIDER, SUB_14))
        for kind in KINDS
    }


# The targets: 0.5 % for the default plan and 1.0 % for 10 segments, on all four kinds.
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("count", "limit_percent"), [(None, 0.5), (10, 1.0)])
def test_segmented_plan_costs_little_and_stays_within_the_limit(solved, kind, count, limit_percent):
    course, solution = solved[kind]
    problem = plan_problem(course, SUB_14)
    plan = segment_solution(solution, problem, segments=count)
    assert len(plan.segments) <= (count or 12)
    assert plan.cost.cost_percent <= limit_percent
    check_rider_sized(plan, LENGTH_M)
    check_rideable(plan, problem)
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
    # A climb segment followed by one rising less than 0.5 % (or by none) ends "to the top";
    # one followed by more climbing says where it ends. Grades from the course's elevations;
    # the hilly course's 2.5 km climbs (5 % at their middle) give both kinds of cue.
    course, solution = solved["hilly"]
    plan = segment_solution(solution, plan_problem(course, SUB_14), segments=12)

    def grade(segment):
        rise_m = np.diff(np.interp([segment.start_m, segment.end_m], course.distance_m,
                                   course.elevation_m))[0]  # fmt: skip
        return rise_m / segment.length_m

    seen = set()
    for j, segment in enumerate(plan.segments):
        if segment.kind != "climb":
            continue
        km = segment.end_m / 1000
        following = plan.segments[j + 1] if j + 1 < len(plan.segments) else None
        if following is None or grade(following) <= 0.005:
            assert segment.cue == f"seated, hold {segment.power_w:.0f} W to the top, km {km:.1f}"
            seen.add("top")
        else:
            assert segment.cue == f"climb at {segment.power_w:.0f} W to km {km:.1f}"
            seen.add("on")
    assert seen == {"top", "on"}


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
    assert len(plan.segments) <= default_segment_count(15000.0) == 9
    assert plan.total_time_s == pytest.approx(plan.cost.total_time_s)
    assert plan.cost.cost_percent <= 0.5
    assert plan.cost.min_w_j >= 0.0 and not plan.cost.over_limit


def test_the_limit_cuts_are_the_steps_the_held_ride_rode_below_the_plan(solved):
    # 400 W on the flat for 20 km empties W' in about a minute: from there the held ride is at
    # CP + alpha·w < 400 W, every step of it listed with its cut; the plan of the solution has
    # none (its ride is the plan as written).
    course, solution = solved["flat"]
    problem = plan_problem(course, SUB_14)
    held = problem.ride(PowerPlan(distance_m=np.array([0.0, LENGTH_M]), power_w=np.array([400.0])))
    cost = plan_cost(solution, held)
    assert cost.total_time_s == held.total_time_s
    cut = held.power_w < 400.0 - 0.01
    assert len(cost.limit_cuts) == int(cut.sum()) > 0
    assert cost.limit_cuts[0]["start_m"] == pytest.approx(held.limited[0].start_m, abs=25.0)
    assert cost.limit_cuts[-1]["end_m"] == LENGTH_M
    for row, ridden_w in zip(cost.limit_cuts, held.power_w[cut], strict=True):
        assert row["planned_w"] == 400.0 and row["ridden_w"] == ridden_w
        assert row["cut_w"] == pytest.approx(400.0 - ridden_w)
    plan = segment_solution(solution, problem)
    assert plan.cost.limit_cuts == () and plan.to_dict()["cost"]["limit_cuts"] == []


def test_the_cost_curve_is_the_cost_of_each_plan(solved):
    # Round trip: each point of the curve is the cost of the plan of that many segments, and
    # the plan's own count is on it with its own cost; 5, 8 and 10 segments and the most a
    # 20 km default has (12).
    course, solution = solved["hilly"]
    problem = plan_problem(course, SUB_14)
    plan = segment_solution(solution, problem, cost_curve=True)
    curve = {point["segments"]: point["seconds_lost"] for point in plan.cost_curve}
    assert {5, 8, 10, 12, len(plan.segments)} == set(curve)
    assert curve[len(plan.segments)] == plan.cost.cost_s
    for count in (5, 10):
        again = segment_solution(solution, problem, segments=count)
        assert curve[count] == pytest.approx(again.cost.cost_s, rel=1e-12)
    assert plan.to_dict()["cost_curve"] == list(plan.cost_curve)
    assert segment_solution(solution, problem).cost_curve == ()


TOUR_COURSES = (
    "tdf2022_stage20_ITT_Lacapelle-Marival_Rocamadour",
    "tdf2023_stage16_ITT_Passy_Combloux",
    "tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin",
    "tdf2024_stage21_ITT_Monaco_Nice",
)


@pytest.mark.parametrize("stem", TOUR_COURSES)
def test_tour_de_france_plans_are_rider_sized_and_cost_little(shared_data, stem):
    # The default preset's solve of each stage (seconds) with its corner caps; the default
    # plan within 0.5 % and 10 segments within 1.0 %, both ridden as written.
    from pacinglab.athlete_profile import AthleteProfile
    from pacinglab.io.courses import read_course
    from pacinglab.seed import SUBJECT_14_PROFILE
    from pacinglab.solver.request import SolveRequest

    course = read_course(shared_data / "courses" / f"{stem}.geojson")
    profile = AthleteProfile(**SUBJECT_14_PROFILE)
    request = SolveRequest.from_options(course, profile, {}).validate()
    solution = request.solve()
    problem = request.problem
    assert problem.speed_limits is not None and problem.speed_limits.capped
    for count, limit_percent in ((None, 0.5), (10, 1.0)):
        plan = segment_solution(solution, problem, segments=count)
        assert plan.cost.cost_percent <= limit_percent, (count, plan.cost.cost_percent)
        check_rider_sized(plan, course.length_m)
        check_rideable(plan, problem)
        # The freewheel cues are ridden at 0 W: the power plan is 0 on each.
        power_plan = plan.power_plan()
        middle = 0.5 * (power_plan.distance_m[:-1] + power_plan.distance_m[1:])
        for segment in plan.segments:
            for start_m, end_m in segment.freewheel_m:
                inside = (middle > start_m) & (middle < end_m)
                assert inside.any() and np.all(power_plan.power_w[inside] == 0.0)
        if count is None and stem.endswith("Monaco_Nice"):
            # Its descent to Nice is one segment, the bends its cues.
            descents = [s for s in plan.segments if s.kind == "descent" and s.freewheel_m]
            assert descents and descents[0].cue.startswith("descend: up to ")
            assert "freewheel into the bends at km" in descents[0].cue


def test_the_monaco_nice_plan_is_rideable_by_pacinglab_simulate(shared_data, cli, tmp_path):
    # The default plan, its freewheel cues at 0 W, written as a simulator plan and ridden by
    # `pacinglab simulate --ignore-power-limit` from the solve's start (1 m/s, a full tank, the
    # default corner grip): never over CP + alpha·w, W' ≥ 0, and the plan's finish to 1e-6.
    import json

    from pacinglab.athlete_profile import AthleteProfile
    from pacinglab.io.courses import read_course
    from pacinglab.seed import SUBJECT_14_PROFILE
    from pacinglab.solver.request import SolveRequest

    path = shared_data / "courses" / "tdf2024_stage21_ITT_Monaco_Nice.geojson"
    request = SolveRequest.from_options(
        read_course(path), AthleteProfile(**SUBJECT_14_PROFILE), {}
    ).validate()
    plan = segment_solution(request.solve(), request.problem)
    power_plan = plan.power_plan()
    rows = zip(power_plan.distance_m[:-1], power_plan.power_w, strict=True)
    plan_csv = tmp_path / "plan.csv"
    plan_csv.write_text("distance_m,power_w\n" + "".join(f"{d:.17g},{p:.17g}\n" for d, p in rows))
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps(SUBJECT_14_PROFILE))
    code, out, err = cli("simulate", "--course", path, "--athlete", athlete, "--plan", plan_csv,
                         "--ignore-power-limit", "--json")  # fmt: skip
    assert code == 0, err
    ridden = json.loads(out)
    assert ridden["finished"] and ridden["violations"] == []
    assert ridden["min_w_j"] >= 0.0
    assert ridden["total_time_s"] == pytest.approx(plan.cost.total_time_s, rel=1e-6)


def test_the_monaco_nice_segments_csv_rides_as_the_plan_was_measured(shared_data, cli, tmp_path):
    # The default plan downloaded as its segments CSV and ridden by `pacinglab simulate --plan
    # --ignore-power-limit` from the solve's start (speed, W', corner grip): the reader gives
    # the plan's own power plan (edges to the file's 0.05 m, powers rounded down to 0.1 W),
    # and the ride never asks more than CP + alpha·w, keeps W' ≥ 0 and finishes when the
    # plan's cost says (to 4e-4: under 0.1 W less on ~240 W targets, 0.04 %). The same file
    # without its freewheel_m column pedals the targets through the descent's bends: W' falls
    # below 0 (about −3.3 kJ) and the targets ask more than the limit.
    import csv
    import io
    import json

    from pacinglab.athlete_profile import AthleteProfile
    from pacinglab.io.courses import read_course
    from pacinglab.seed import SUBJECT_14_PROFILE
    from pacinglab.solver.request import SolveRequest

    path = shared_data / "courses" / "tdf2024_stage21_ITT_Monaco_Nice.geojson"
    course = read_course(path)
    request = SolveRequest.from_options(course, AthleteProfile(**SUBJECT_14_PROFILE), {}).validate()
    problem = request.problem
    plan = segment_solution(request.solve(), problem)
    assert sum(len(s.freewheel_m) for s in plan.segments) >= 3
    text = segments_csv(plan)
    read = parse_power_plan(text).power_plan(course.length_m)
    expected = plan.power_plan()
    np.testing.assert_allclose(read.distance_m, expected.distance_m, atol=0.05)
    assert np.all(
        (read.power_w <= expected.power_w) & (expected.power_w - read.power_w < 0.1 + 1e-9)
    )
    assert np.array_equal(read.power_w == 0.0, expected.power_w == 0.0)

    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0][-1] == "freewheel_m"
    without = io.StringIO()
    csv.writer(without, lineterminator="\n").writerows(row[:-1] for row in rows)
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps(SUBJECT_14_PROFILE))
    grip = problem.speed_limits.lateral_accel_mps2
    rides = {}
    for name, body in (("downloaded", text), ("without", without.getvalue())):
        plan_csv = tmp_path / f"{name}.csv"
        plan_csv.write_text(body)
        code, out, err = cli("simulate", "--course", path, "--athlete", athlete,
                             "--plan", plan_csv, "--ignore-power-limit",
                             "--v0-mps", problem.start.speed_mps, "--w0-j", problem.start.w_j,
                             "--lateral-accel-mps2", grip, "--json")  # fmt: skip
        assert code == 0, err
        rides[name] = json.loads(out)
    ridden = rides["downloaded"]
    assert ridden["finished"] and ridden["violations"] == []
    assert ridden["min_w_j"] >= 0.0
    assert ridden["total_time_s"] == pytest.approx(plan.cost.total_time_s, rel=4e-4)
    assert rides["without"]["min_w_j"] < -1000.0 and rides["without"]["violations"]


def test_steady_roads_get_fewer_segments_than_rolling_ones(solved):
    # The flat 20 km is ridden at one power after the start, the rolling one swings with its
    # rises: the default plan has segments of 2-4 minutes on the rolling road (one per 2-3
    # minutes asked, at most 12 on 20 km) and under half as many on the flat.
    counts = {}
    for kind in ("flat", "rolling"):
        course, solution = solved[kind]
        plan = segment_solution(solution, plan_problem(course, SUB_14))
        counts[kind] = len(plan.segments)
        if kind == "rolling":
            assert 120.0 <= plan.total_time_s / counts[kind] <= 240.0
    assert counts["flat"] < counts["rolling"] / 2


def test_a_freewheel_run_across_a_segment_edge_is_a_cue_of_both_segments():
    # Steps of 100 m, freewheeling from 200 to 500 m; segments edged at 0, 300, 800 m: the run
    # is 200-300 m in the first segment and 300-500 m in the second, nothing lost or doubled.
    from pacinglab.plans.segments import freewheel_stretches

    edges_m = np.arange(9) * 100.0
    free = np.array([False, False, True, True, True, False, False, False])
    stretches = freewheel_stretches(edges_m, free, np.array([0.0, 300.0, 800.0]))
    assert stretches == (((200.0, 300.0),), ((300.0, 500.0),))


def test_the_lowest_in_each_span_is_the_loops_minimum() -> None:
    """`lowest_in_spans` against a Python loop over the spans: overlapping, touching, empty
    and reaching the array's end; ∞ for an empty one."""
    from pacinglab.plans.segments import lowest_in_spans

    rng = np.random.default_rng(7)
    values = rng.normal(300.0, 50.0, 500)
    starts = rng.integers(0, 500, 200)
    stops = np.minimum(starts + rng.integers(-3, 60, 200), 500)
    stops[:3] = (500, 0, starts[2])  # to the end, empty by order, empty by equality
    looped = [
        float(np.min(values[a:b])) if b > a else math.inf
        for a, b in zip(starts, stops, strict=True)
    ]
    assert lowest_in_spans(values, starts, stops).tolist() == looped


@pytest.mark.parametrize("alpha_per_s", [0.0353, None])
def test_the_power_limits_of_an_array_are_each_w_balances_limit(alpha_per_s) -> None:
    """Eq. (5) on an array gives, exactly, `power_limit_w` at each of its W' balances, with
    and without alpha (then the maximum power alone)."""
    from pacinglab.physics.dynamics import power_limit_w, power_limits_w

    p = TABLE_II[14]
    physiology = Physiology(
        cp_w=p["cp_w"], awc_j=p["awc_j"], alpha_per_s=alpha_per_s, max_power_w=900.0
    )
    w_j = np.linspace(-100.0, p["awc_j"], 333)
    assert power_limits_w(w_j, physiology).tolist() == [
        power_limit_w(float(w), physiology) for w in w_j
    ]
