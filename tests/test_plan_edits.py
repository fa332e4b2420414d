"""A coach's edit of a plan, checked and ridden on the solve's problem (`pacinglab.plans.edits`)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.simulate import PowerPlan
from pacinglab.plans import segment_solution
from pacinglab.plans.edits import EDITED_NOTE, EditedSegment, check_edit, edited_plan, ride_edit
from pacinglab.solver.dp import STEADY_TOLERANCE
from pacinglab.solver.solve import solve

from support.plan_courses import PLAN_RIDER, plan_course, plan_problem
from support.subjects import SUB_14

LENGTH_M = 20_000.0


@pytest.fixture(scope="module")
def flat():
    """The flat 20 km course solved and planned for Table II subject 14 (default grid)."""
    course = plan_course("flat", LENGTH_M)
    problem = plan_problem(course, SUB_14)
    solution = solve(course, PLAN_RIDER, SUB_14)
    return problem, solution, segment_solution(solution, problem)


def as_edit(plan, change=lambda n, power: power):
    return [
        EditedSegment(s.start_m, s.end_m, change(n, s.power_w)) for n, s in enumerate(plan.segments)
    ]


def test_the_plan_itself_rides_to_its_own_time(flat) -> None:
    """The automatic plan, written back as an edit, is ridden to the time its cost states:
    the same ride (no freewheel stretch and no limit cut on the flat, so nothing differs)."""
    problem, solution, plan = flat
    assert all(not s.freewheel_m for s in plan.segments) and not plan.cost.limit_cuts
    ride = ride_edit(problem, as_edit(plan), solution.total_time_s)
    assert ride.total_time_s == pytest.approx(plan.cost.total_time_s, rel=1e-9)
    assert ride.cost_s == pytest.approx(plan.cost.cost_s, abs=1e-6)
    assert ride.min_w_j == pytest.approx(plan.cost.min_w_j, abs=1e-6)
    assert ride.min_w_j >= 0.0 and ride.segments == len(plan.segments)


def test_easier_targets_cost_time_and_keep_w_prime(flat) -> None:
    problem, solution, plan = flat
    easier = ride_edit(problem, as_edit(plan, lambda n, p: p - 20.0), solution.total_time_s)
    assert easier.cost_s > plan.cost.cost_s + 1.0
    assert easier.min_w_j > plan.cost.min_w_j


def test_harder_targets_are_refused_where_w_prime_empties(flat) -> None:
    """30 W more everywhere is more than the tank holds: refused at the km where the same plan,
    ridden as written, first falls below 0 J."""
    problem, solution, plan = flat
    edit = as_edit(plan, lambda n, p: p + 30.0)
    edges = np.array([edit[0].start_m] + [s.end_m for s in edit])
    ridden = problem.ride(
        PowerPlan(edges, np.array([s.power_w for s in edit])), enforce_power_limit=False
    )
    first_m = float(ridden.distance_m[np.flatnonzero(ridden.w_j < 0.0)[0]])
    with pytest.raises(InputError, match=re.escape(f"empties W' at km {first_m / 1000:.1f}")):
        ride_edit(problem, edit, solution.total_time_s)


@pytest.mark.parametrize(
    ("segments", "said"),
    [
        ([], "an edited plan has 0 segments; give from 1 to 100"),
        ([(0, 900, 250), (1000, 2000, 250)], "segment 2 starts at km 1.000, not at segment 1's"),
        ([(5, 2000, 250)], "segment 1 starts at km 0.005, not at the plan's start"),
        ([(0, 1000, 250), (1000, 1000, 250), (1000, 2000, 250)], "segment 2 ends at km 1.000"),
        ([(0, 1000, 250), (1000, 1900, 250)], "the last segment ends at km 1.900 but the plan"),
        ([(0, 1000, -5), (1000, 2000, 250)], "segment 1's target is -5 W; give from 0 to 2500"),
        ([(0, 1000, float("nan")), (1000, 2000, 250)], "segment 1 holds a value that is not"),
    ],
)  # fmt: skip
def test_an_edit_that_does_not_tile_the_plan_is_refused_naming_the_segment(segments, said):
    edit = [EditedSegment(float(a), float(b), float(p)) for a, b, p in segments]
    with pytest.raises(InputError, match=re.escape(said)):
        check_edit(edit, 0.0, 2000.0)


def test_an_edit_within_rounding_of_the_ends_is_taken() -> None:
    edit = [EditedSegment(0.3, 1000.0, 250.0), EditedSegment(1000.2, 1999.6, 240.0)]
    assert check_edit(edit, 0.0, 2000.0) == tuple(edit)


def test_the_plan_saved_unchanged_is_the_automatic_plan(flat) -> None:
    """The automatic plan, written back as an edit and made a plan (`edited_plan`), has the
    same segments, targets, kinds, cues, clock and cost: both ride the same power plan on the
    same problem with the limit held."""
    problem, solution, plan = flat
    edit = check_edit(as_edit(plan), *_ends(solution))
    edited = edited_plan(solution, problem, edit)
    assert [(s.start_m, s.end_m, s.power_w) for s in edited.segments] == [
        (s.start_m, s.end_m, s.power_w) for s in plan.segments
    ]
    assert [(s.kind, s.cue) for s in edited.segments] == [(s.kind, s.cue) for s in plan.segments]
    assert edited.segments[0].kind == "start"
    for mine, theirs in zip(edited.segments, plan.segments, strict=True):
        assert mine.end_time_s == pytest.approx(theirs.end_time_s, abs=1e-6)
        assert mine.speed_mps == pytest.approx(theirs.speed_mps, rel=1e-9)
    assert edited.cost.total_time_s == pytest.approx(plan.cost.total_time_s, rel=1e-12)
    assert edited.total_time_s == pytest.approx(plan.total_time_s, abs=1e-6)
    assert edited.notes == (EDITED_NOTE,) and edited.solution_time_s == solution.total_time_s


def test_a_merged_plan_costs_what_its_ride_says(flat) -> None:
    """Two segments merged at the mean of their targets weighted by their times: one segment
    fewer, and the plan's cost is its own ride's (the preview's) finish, limit held."""
    problem, solution, plan = flat
    first, second = plan.segments[1], plan.segments[2]
    t1 = first.end_time_s - plan.segments[0].end_time_s
    t2 = second.end_time_s - first.end_time_s
    merged = EditedSegment(
        first.start_m, second.end_m, (first.power_w * t1 + second.power_w * t2) / (t1 + t2)
    )
    edit = check_edit([as_edit(plan)[0], merged, *as_edit(plan)[3:]], *_ends(solution))
    edited = edited_plan(solution, problem, edit)
    assert len(edited.segments) == len(plan.segments) - 1
    preview = ride_edit(problem, edit, solution.total_time_s)
    assert not edited.cost.limit_cuts
    assert edited.cost.total_time_s == pytest.approx(preview.total_time_s, rel=1e-12)
    # not under the optimum, by more than half the DP's own tolerance (as a replay is held to)
    assert edited.cost.cost_s >= -STEADY_TOLERANCE / 2 * solution.total_time_s


def test_a_stored_edit_reads_back_as_it_was_saved() -> None:
    segment = EditedSegment(100.0, 2500.0, 251.5, ((900.0, 1000.0), (1500.0, 1620.5)))
    assert EditedSegment.from_dict(segment.to_dict()) == segment
    assert EditedSegment.from_dict({"start_m": 0, "end_m": 10, "power_w": 5}).freewheel_m == ()


@pytest.mark.parametrize(
    ("freewheel", "said"),
    [
        (((1100.0, 1200.0),), "segment 1's freewheel stretch km 1.100–1.200 is not inside"),
        (((500.0, 400.0),), "segment 1's freewheel stretch km 0.500–0.400 is not inside"),
        (((500.0, 600.0), (550.0, 700.0)), "freewheel stretch km 0.550–0.700 is not inside"),
        (((500.0, float("inf")),), "segment 1 has a freewheel stretch that is not finite"),
    ],
)
def test_a_freewheel_stretch_outside_its_segment_is_refused(freewheel, said) -> None:
    edit = [EditedSegment(0.0, 1000.0, 250.0, freewheel), EditedSegment(1000.0, 2000.0, 250.0)]
    with pytest.raises(InputError, match=re.escape(said)):
        check_edit(edit, 0.0, 2000.0)


def test_the_monaco_nice_plan_edited_keeps_its_bends(shared_data) -> None:
    """On the technical descent to Nice, the default plan written back as an edit keeps its
    freewheel stretches and rides to the automatic plan's time; the same edit without them
    pedals through the bends, where the caps brake it, and empties W' (refused, naming the km)."""
    from pacinglab.athlete_profile import AthleteProfile
    from pacinglab.io.courses import read_course
    from pacinglab.seed import SUBJECT_14_PROFILE
    from pacinglab.solver.request import SolveRequest

    path = shared_data / "courses" / "tdf2024_stage21_ITT_Monaco_Nice.geojson"
    request = SolveRequest.from_options(
        read_course(path), AthleteProfile(**SUBJECT_14_PROFILE), {}
    ).validate()
    solution = request.solve()
    plan = segment_solution(solution, request.problem)
    edit = [EditedSegment(s.start_m, s.end_m, s.power_w, s.freewheel_m) for s in plan.segments]
    assert any(segment.freewheel_m for segment in edit)
    edited = edited_plan(solution, request.problem, check_edit(edit, *_ends(solution)))
    assert edited.cost.total_time_s == pytest.approx(plan.cost.total_time_s, rel=1e-12)
    assert [s.freewheel_m for s in edited.segments] == [s.freewheel_m for s in plan.segments]
    assert any("freewheel into the bends at km" in s.cue for s in edited.segments)
    pedalled = [EditedSegment(s.start_m, s.end_m, s.power_w) for s in plan.segments]
    with pytest.raises(InputError, match=r"empties W' at km \d+\.\d"):
        edited_plan(solution, request.problem, check_edit(pedalled, *_ends(solution)))


def _ends(solution) -> tuple[float, float]:
    return float(solution.distance_m[0]), float(solution.distance_m[-1])
