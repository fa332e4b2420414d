"""A coach's edit of a plan, ridden on the solve's problem before it is kept.

A coach merges two segments, splits one at a distance or sets a segment's target; what comes
back is the whole edited plan, one (start, end, target power) per segment, tiling the plan's
stretch of the course, each with the stretches inside it where the rider freewheels into a
bend at 0 W (the automatic plan's cues, `pacinglab.plans.segments`; a merge keeps both
segments', a split gives each side its own). `check_edit` says what is wrong with an edit
in the coach's words; `ride_edit` rides it on the solve's problem (`PacingProblem.ride`: the
course, rider, day, corner caps and start state the solve had, in the accurate simulator,
Eq. 8–10) as written, the power limit of Eq. (5) not held, so that the ride is the plan the
rider would follow:

- the finish time against the full solution's (the edit's cost, which may be negative by no
  more than the solver's stated accuracy);
- the lowest W' balance (Eq. 10) and where it comes;
- refused (InputError) where the edit empties W' (the balance falls below 0: the rider cannot
  hold the targets from there), naming the km where it first does, or where it stalls.

`edited_plan` makes of a checked edit a plan like the automatic one (`SegmentPlan`), for every
plan file: ridden once more with the power limit held (the simulator's default), which gives
its segments' expected speeds and times and its cost (`PlanCost`, with every step where the
limit cut a target the rider could not hold there).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.dynamics import power_limits_w
from pacinglab.physics.parameters import Physiology
from pacinglab.physics.simulate import SimulationResult, segment_power_plan
from pacinglab.plans.segments import (
    MAX_PLAN_SEGMENTS,
    SegmentPlan,
    _start_steps,
    lowest_in_spans,
    plan_cost,
    segment_rows,
)
from pacinglab.ranges import RANGES
from pacinglab.solver.problem import PacingProblem
from pacinglab.solver.result import PacingSolution

MAX_TARGET_W = RANGES["power_w"][1]
"""No target of an edit is above this (W): the plan files' own bound (`pacinglab.io.plans`)."""

EDGE_SLACK_M = 0.5
"""An edit's first start and last end may miss the plan's by this much (m): rounding."""


EDITED_NOTE = "the plan as a coach edited it"
"""What an edited plan's notes say of it."""


@dataclass(frozen=True)
class EditedSegment:
    """One segment of an edited plan: from `start_m` to `end_m` (course distance) at `power_w`,
    0 W on its `freewheel_m` stretches (start, end course distance, in order, inside it)."""

    start_m: float
    end_m: float
    power_w: float
    freewheel_m: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "start_m": self.start_m,
            "end_m": self.end_m,
            "power_w": self.power_w,
            "freewheel_m": [list(stretch) for stretch in self.freewheel_m],
        }

    @classmethod
    def from_dict(cls, row: dict[str, Any]) -> EditedSegment:
        """The segment of `to_dict` (a stored edit); KeyError, TypeError or ValueError for a
        row that is not one."""
        return cls(
            float(row["start_m"]),
            float(row["end_m"]),
            float(row["power_w"]),
            tuple((float(a), float(b)) for a, b in row.get("freewheel_m") or ()),
        )


@dataclass(frozen=True)
class EditedRide:
    """The edited plan ridden on the solve's problem (module docstring)."""

    total_time_s: float
    solution_time_s: float
    cost_s: float
    cost_percent: float
    min_w_j: float
    min_w_at_m: float
    segments: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "total_time_s": self.total_time_s,
            "solution_time_s": self.solution_time_s,
            "cost_s": self.cost_s,
            "cost_percent": self.cost_percent,
            "min_w_j": self.min_w_j,
            "min_w_at_m": self.min_w_at_m,
            "segments": self.segments,
        }


def check_edit(
    segments: Sequence[EditedSegment], start_m: float, end_m: float
) -> tuple[EditedSegment, ...]:
    """The edit, its segments tiling [start_m, end_m] with targets from 0 to MAX_TARGET_W;
    InputError naming the first segment that does not (numbered from 1)."""
    if not 1 <= len(segments) <= MAX_PLAN_SEGMENTS:
        raise InputError(
            f"an edited plan has {len(segments)} segments; give from 1 to {MAX_PLAN_SEGMENTS}"
        )
    at_m = start_m
    for n, segment in enumerate(segments, start=1):
        values = (segment.start_m, segment.end_m, segment.power_w)
        if not all(math.isfinite(value) for value in values):
            raise InputError(f"segment {n} holds a value that is not a finite number")
        if abs(segment.start_m - at_m) > EDGE_SLACK_M:
            where = "the plan's start" if n == 1 else f"segment {n - 1}'s end"
            raise InputError(
                f"segment {n} starts at km {segment.start_m / 1000:.3f}, not at {where} (km "
                f"{at_m / 1000:.3f}): the segments must follow one another with no gap"
            )
        if segment.end_m <= segment.start_m:
            raise InputError(
                f"segment {n} ends at km {segment.end_m / 1000:.3f}, not after its start (km "
                f"{segment.start_m / 1000:.3f})"
            )
        if not 0.0 <= segment.power_w <= MAX_TARGET_W:
            raise InputError(
                f"segment {n}'s target is {segment.power_w:g} W; give from 0 to "
                f"{MAX_TARGET_W:.0f} W"
            )
        _check_freewheel(n, segment)
        at_m = segment.end_m
    if abs(at_m - end_m) > EDGE_SLACK_M:
        raise InputError(
            f"the last segment ends at km {at_m / 1000:.3f} but the plan ends at km "
            f"{end_m / 1000:.3f}: the segments must reach the finish"
        )
    return tuple(segments)


def _check_freewheel(n: int, segment: EditedSegment) -> None:
    """InputError unless segment `n`'s freewheel stretches are in order inside it."""
    at_m = segment.start_m
    for start_m, end_m in segment.freewheel_m:
        if not (math.isfinite(start_m) and math.isfinite(end_m)):
            raise InputError(f"segment {n} has a freewheel stretch that is not finite numbers")
        if (
            start_m < at_m - EDGE_SLACK_M
            or end_m <= start_m
            or end_m > segment.end_m + EDGE_SLACK_M
        ):
            raise InputError(
                f"segment {n}'s freewheel stretch km {start_m / 1000:.3f}–{end_m / 1000:.3f} is "
                f"not inside the segment (km {segment.start_m / 1000:.3f}–"
                f"{segment.end_m / 1000:.3f}) after the one before it: give each stretch's "
                "start and end in order, within its segment"
            )
        at_m = end_m


def _edges_and_plan(
    problem: PacingProblem, segments: Sequence[EditedSegment]
) -> tuple[np.ndarray, np.ndarray, Any]:
    """The edit's edges (its first and last stretched to the course's ends, within rounding),
    targets and simulator plan, 0 W on the freewheel stretches."""
    edges_m = np.array([segments[0].start_m] + [segment.end_m for segment in segments])
    edges_m[0] = min(edges_m[0], float(problem.course.distance_m[0]))
    edges_m[-1] = max(edges_m[-1], float(problem.course.distance_m[-1]))
    power_w = np.array([segment.power_w for segment in segments])
    freewheel = tuple(stretch for segment in segments for stretch in segment.freewheel_m)
    return edges_m, power_w, segment_power_plan(edges_m, power_w, freewheel)


def ride_edit(
    problem: PacingProblem, segments: Sequence[EditedSegment], solution_time_s: float
) -> EditedRide:
    """The edit ridden as written on `problem` (module docstring); InputError where it empties
    W' or stalls."""
    return _ride_as_written(problem, segments, solution_time_s)[0]


def _ride_as_written(
    problem: PacingProblem, segments: Sequence[EditedSegment], solution_time_s: float
) -> tuple[EditedRide, SimulationResult]:
    """`ride_edit` with the ride itself."""
    edges_m, _, plan = _edges_and_plan(problem, segments)
    result = problem.ride(plan, enforce_power_limit=False)
    if not result.finished:
        raise InputError(
            f"the edited plan stalls at km {result.stalled_at_m / 1000:.1f}: raise the target "
            "of the segment there"
        )
    below = np.flatnonzero(result.w_j < 0.0)
    if below.size:
        at_m = float(result.distance_m[below[0]])
        segment = 1 + int(np.searchsorted(edges_m[1:-1], at_m, side="right"))
        raise InputError(
            f"the edited plan empties W' at km {at_m / 1000:.1f} (segment {segment}): the "
            "rider cannot hold its targets from there; lower a target at or before it"
        )
    cost_s = result.total_time_s - solution_time_s
    ride = EditedRide(
        total_time_s=float(result.total_time_s),
        solution_time_s=float(solution_time_s),
        cost_s=float(cost_s),
        cost_percent=float(100.0 * cost_s / solution_time_s),
        min_w_j=float(result.min_w_j),
        min_w_at_m=float(result.min_w_at_m),
        segments=len(segments),
    )
    return ride, result


def edited_plan(
    solution: PacingSolution,
    problem: PacingProblem,
    segments: Sequence[EditedSegment],
    *,
    name: str | None = None,
) -> SegmentPlan:
    """A checked edit (`check_edit`) as a plan for the plan files (module docstring): ridden
    as written (InputError where it empties W' or stalls, as `ride_edit`), then with the power
    limit held for its times and cost. A segment is the start when it ends where the
    solution's start does (the first steps at the limit of Eq. 5); its kind and cue follow the
    course's grade as the automatic plan's do."""
    return edited_plan_and_ride(solution, problem, segments, name=name)[0]


def edited_plan_and_ride(
    solution: PacingSolution,
    problem: PacingProblem,
    segments: Sequence[EditedSegment],
    *,
    name: str | None = None,
) -> tuple[SegmentPlan, EditedRide]:
    """`edited_plan` and the ride as written that it checked (`ride_edit`'s), from one ride
    of each kind."""
    ride, _ = _ride_as_written(problem, segments, solution.total_time_s)
    edges_m, power_w, plan = _edges_and_plan(problem, segments)
    held = problem.ride(plan)
    if not held.finished:
        raise InputError(
            f"the edited plan stalls at km {held.stalled_at_m / 1000:.1f} once its targets are "
            "held within the power limit: raise the target of the segment there"
        )
    time_at_m = np.interp(edges_m, held.distance_m, held.time_s)
    physiology = problem.physiology
    limits_w = _limits_on(held, physiology, edges_m)
    start_steps = _start_steps(solution)
    first_is_start = (
        start_steps > 0
        and abs(float(solution.distance_m[start_steps]) - float(edges_m[1])) <= EDGE_SLACK_M
    )
    rows = segment_rows(
        edges_m,
        power_w,
        time_at_m,
        tuple(segment.freewheel_m for segment in segments),
        limits_w=limits_w,
        cp_w=physiology.cp_w,
        course=problem.course,
        first_is_start=first_is_start,
    )
    cost = plan_cost(solution, held)
    notes = [EDITED_NOTE]
    if cost.limit_cuts:
        notes.append(
            f"the power limit cuts the targets on {len(cost.limit_cuts)} steps of the ride: "
            "the rider cannot hold them there"
        )
    segment_plan = SegmentPlan(
        segments=rows,
        critical_power_w=float(physiology.cp_w),
        total_time_s=float(time_at_m[-1]),
        name=problem.name if name is None else name,
        cost=cost,
        notes=tuple(notes),
        solution_time_s=float(solution.total_time_s),
        elapsed_s=float(solution.start.get("elapsed_s", 0.0)),
    )
    return segment_plan, ride


def _limits_on(result: SimulationResult, physiology: Physiology, edges_m: np.ndarray) -> np.ndarray:
    """The lowest power limit of Eq. (5) over each segment, on the ride's own W' balance (inf
    for a segment holding no point of the ride)."""
    distance_m = result.distance_m
    starts = np.searchsorted(distance_m, edges_m[:-1], side="left")
    stops = np.searchsorted(distance_m, edges_m[1:], side="right")
    return lowest_in_spans(power_limits_w(result.w_j, physiology), starts, stops)
