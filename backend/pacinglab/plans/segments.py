"""A pacing solution merged into a few segments an athlete can ride.

A solution holds one power per DP step (every 25–100 m); a rider holds one target for a climb,
a descent or a stretch of flat. `segment_solution` merges the K steps into at most N segments of
constant power.

The breakpoints are chosen by an exact dynamic programme over the step edges
(`best_breakpoints`). A segment [a, b) ridden at one power P instead of the steps' powers p_k
loses time in proportion, to second order, to the squared power error weighted by how long it is
held; the cost of a candidate segment is therefore estimated from the solution itself as

    C(a, b) = Σ_{a ≤ k < b} Δt_k (p_k − P̄)²,   P̄ = Σ Δt_k p_k / Σ Δt_k,

P̄ the power that does the same work in the same time (Δt_k the step's duration in the
solution). With prefix sums of Δt, Δt·p and Δt·p² every C(a, b) costs O(1), and the programme

    D_n(b) = min_{a < b} D_{n−1}(a) + C(a, b),   D_0(0) = 0,

gives the best n segments of the first b steps for every n ≤ N in O(N K²). A forced
breakpoint (the end of the start) forbids every segment that straddles it.

The segments are sized for a rider. None is shorter than `MIN_SEGMENT_S` of riding (C = ∞ for
a shorter [a, b), the start excepted); a default plan has at most one segment per
`SEGMENT_LENGTH_M` of course (`default_segment_count`), and of those counts n the fewest whose
D_n(K) is within T·`DEFAULT_RMS_W`² of the lowest (T the pedalled time): a steady road gets
few. A step the solution freewheels (below `FREEWHEEL_FRACTION` of CP: braking into a bend, a
steep descent) has weight 0 in C and P̄, so it joins the segment around it as a cue ("descend:
up to 241 W, freewheel into the bends at km 14.1, 15.0, 15.6") and is ridden at 0 W there; the
corner caps of the problem brake the ride where the solve braked.

The start is its own segment: the first steps at the power limit of Eq. (5) (mode `max`), the
seconds above CP that take a standing or rolling start up to speed.

The targets stay feasible. Each is at most the power limit min(CP + alpha·w, max_power)
(Eq. 5) anywhere along the segment, less `LIMIT_MARGIN_W`, with w the solution's W' balance;
given the solve's problem (`pacinglab.solver.problem.PacingProblem`: its course, rider, day,
corner caps and start state), the plan is then ridden on that problem in the accurate simulator
(`PacingProblem.ride`) as given, and every segment where it would ask more than the limit is
lowered to the limit there, until the ride is within the limit everywhere (W' ≥ 0). The plan
is then ridden once more with the limit held (the simulator's default): that ride gives the
segments' expected speeds and times and the plan's cost, its finish time against the full
solution's (`PlanCost`), on the same road, with every step where the limit cut the plan (none
for a plan within it), so that no plan beats the optimum it simplifies by more than the
solver's stated accuracy.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import power_limits_w
from pacinglab.physics.parameters import Physiology
from pacinglab.physics.simulate import PowerPlan, SimulationResult, segment_power_plan
from pacinglab.solver.problem import PacingProblem
from pacinglab.solver.result import PacingSolution
from pacinglab.text import clock_text

SEGMENT_LENGTH_M = 1600.0
"""The default plan has at most one segment per this distance of course (25 on 40 km)."""

MAX_SEGMENTS = 60
"""No default plan has more segments than this (a head unit's workout holds ~100 steps)."""

MIN_SEGMENT_S = 30.0
"""No segment of a plan is shorter than this much riding (the start excepted): a target a
rider holds for less is a cue, not a segment."""

SEGMENT_MARGIN_S = 2.0
"""The programme asks this much more than `MIN_SEGMENT_S` of the solution's times, so that the
ride of the plan, a little faster or slower than the solution, keeps every segment that long."""

FREEWHEEL_FRACTION = 0.5
"""A step of the solution below this share of CP is freewheeling (into a bend, down a steep
descent): a cue inside its segment, ridden at 0 W, not a target of its own."""

DEFAULT_RMS_W = 1.0
"""The default plan has the fewest segments whose targets are within this root-mean-square
power of the best plan of `default_segment_count` segments (the programme's cost, W)."""

COST_CURVE_COUNTS = (5, 8, 10, 12, 15, 20, 25)
"""The segment counts of a plan's cost curve (those a course allows), with the default's."""

MAX_PLAN_SEGMENTS = 100
"""No plan asked for has more segments than this: a head unit's workout holds ~100 steps."""

LIMIT_MARGIN_W = 2.0
"""Targets stay this far below the power limit of Eq. (5)."""

RANGE_FRACTION = 0.03
"""A segment's range is its target ± this fraction (at least ± `RANGE_MIN_W`)."""

RANGE_MIN_W = 5.0

MAX_TOP_UP_W = 40.0
"""The most the targets are raised to spend the W' a segmented plan leaves unspent."""

TOP_UP_RESOLUTION_W = 0.05

MAX_FEASIBILITY_PASSES = 12
"""Rides of the plan in the simulator to bring every target within the limit."""

SEGMENT_COLUMNS = (
    "start_m",
    "end_m",
    "power_w",
    "power_low_w",
    "power_high_w",
    "speed_mps",
    "end_time_s",
    "cue",
)

CLIMB_GRADE = 0.025
"""A segment steeper than this on average is a climb in its cue."""

TOP_GRADE = 0.005
"""A climb ends "to the top" when the next segment rises less than this, or none follows."""

DESCENT_GRADE = -0.02
"""A segment falling more than this on average is a descent in its cue."""


@dataclass(frozen=True)
class Segment:
    """One stretch of constant target power, from `start_m` to `end_m` (course distance).

    `power_w` is the target, `power_low_w`-`power_high_w` the range around it, `speed_mps` the
    expected mean speed, `end_time_s` the time at its end (from the plan's start) and `cue`
    what to tell the rider. `kind` is start, climb, descent, push, steady, recover or
    coast. `freewheel_m` lists the stretches (start, end course distance) inside it where the
    rider freewheels at 0 W, as the solution did: a cue of the segment, not a segment.
    """

    start_m: float
    end_m: float
    power_w: float
    power_low_w: float
    power_high_w: float
    speed_mps: float
    end_time_s: float
    cue: str
    kind: str
    freewheel_m: tuple[tuple[float, float], ...] = ()

    @property
    def length_m(self) -> float:
        return self.end_m - self.start_m

    def to_dict(self) -> dict[str, Any]:
        """The row of the segment table (`SEGMENT_COLUMNS`)."""
        return {name: getattr(self, name) for name in SEGMENT_COLUMNS}


@dataclass(frozen=True)
class PlanCost:
    """The segmented plan ridden in the accurate simulator against the full solution.

    The ride is on the solve's problem (its corner caps, wind and start state) with the power
    limit of Eq. (5) held, the simulator's default. `cost_s` = plan − solution finish time,
    `cost_percent` its share of the solution's time; `min_w_j` the lowest W' balance of the
    ride; `over_limit` the stretches where the targets still ask more than the limit (empty
    for a feasible plan); `limit_cuts` every step of the ride where the limit cut the plan:
    `start_m`, `end_m`, `planned_w`, `ridden_w` and `cut_w` (empty for a feasible plan).
    """

    total_time_s: float
    solution_time_s: float
    cost_s: float
    cost_percent: float
    min_w_j: float
    over_limit: tuple[dict[str, float], ...] = ()
    limit_cuts: tuple[dict[str, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "total_time_s": self.total_time_s,
            "solution_time_s": self.solution_time_s,
            "cost_s": self.cost_s,
            "cost_percent": self.cost_percent,
            "min_w_j": self.min_w_j,
            "over_limit": [dict(stretch) for stretch in self.over_limit],
            "limit_cuts": [dict(cut) for cut in self.limit_cuts],
        }


@dataclass(frozen=True)
class SegmentPlan:
    """A plan of segments, with what the exports write about it.

    `critical_power_w` is the athlete's CP, which the trainer formats (ZWO, MRC) take as FTP;
    `total_time_s` the predicted time of the whole plan (from its start); `solution_time_s` the
    full solution's; `cost` present when it was ridden on the solve's problem. `elapsed_s` is the
    time already ridden to the plan's start (a re-plan's), which puts its clock on the course's.
    `cost_curve` (when asked for) is the seconds lost against the full solution by the plans of
    other segment counts: {"segments", "seconds_lost"} by count.
    """

    segments: tuple[Segment, ...]
    critical_power_w: float
    total_time_s: float
    name: str = ""
    cost: PlanCost | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    solution_time_s: float | None = None
    elapsed_s: float = 0.0
    cost_curve: tuple[dict[str, float], ...] = ()

    @property
    def start_m(self) -> float:
        return self.segments[0].start_m

    @property
    def end_m(self) -> float:
        return self.segments[-1].end_m

    @property
    def length_m(self) -> float:
        """What the plan covers (m): the course from its start to the finish."""
        return self.end_m - self.start_m

    @property
    def is_replan(self) -> bool:
        """True when the plan starts after the course start (a re-plan's remainder)."""
        return self.elapsed_s > 0.0 or self.start_m > 0.0

    def finish_statement(self) -> str:
        """Both finishes, named by their clocks, and their difference: what every plan file
        says of its time, e.g. "0:46:10 riding this plan, 0:46:04 the full solution
        (+6.2 s, +0.22 %)"; a re-plan adds where it starts and the course clock."""
        where = ""
        if self.is_replan:
            where = (
                f" from km {self.start_m / 1000:.1f} (finish "
                f"{clock_text(self.elapsed_s + self.total_time_s)} from the course start)"
            )
        if self.cost is None:
            return (
                f"{clock_text(self.total_time_s)}{where}: the full solution's times at the "
                "segments' edges (the plan was not ridden: give the course to ride it)"
            )
        text = f"{clock_text(self.total_time_s)} riding this plan{where}"
        if self.solution_time_s is not None:
            gap_s = self.total_time_s - self.solution_time_s
            text += (
                f", {clock_text(self.solution_time_s)} the full solution ({gap_s:+.1f} s, "
                f"{100.0 * gap_s / self.solution_time_s:+.2f} %)"
            )
        return text

    def power_plan(self) -> PowerPlan:
        """The targets as a simulator plan, 0 W on the segments' freewheel stretches."""
        return segment_power_plan(
            np.array([s.start_m for s in self.segments] + [self.end_m]),
            np.array([s.power_w for s in self.segments]),
            tuple(stretch for s in self.segments for stretch in s.freewheel_m),
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the segment rows under `segments`, the freewheel cues of all of
        them as [start, end] course distances under `freewheel_m`."""
        return {
            "name": self.name,
            "critical_power_w": self.critical_power_w,
            "total_time_s": self.total_time_s,
            "segments": [segment.to_dict() for segment in self.segments],
            "cost": None if self.cost is None else self.cost.to_dict(),
            "notes": list(self.notes),
            "solution_time_s": self.solution_time_s,
            "start_m": self.start_m,
            "end_m": self.end_m,
            "elapsed_s": self.elapsed_s,
            "finish": self.finish_statement(),
            "cost_curve": [dict(point) for point in self.cost_curve],
            "freewheel_m": [list(stretch) for s in self.segments for stretch in s.freewheel_m],
        }


def default_segment_count(length_m: float) -> int:
    """The most segments a default plan of a course `length_m` long has: one per
    `SEGMENT_LENGTH_M` (22 on Monaco–Nice's 35.2 km), at least 2, at most `MAX_SEGMENTS`."""
    return int(min(MAX_SEGMENTS, max(2, math.floor(length_m / SEGMENT_LENGTH_M))))


def segment_cost_table(
    duration_s: np.ndarray,
    power_w: np.ndarray,
    *,
    weight_s: np.ndarray | None = None,
    min_duration_s: float = 0.0,
    exempt_end: int = 0,
) -> np.ndarray:
    """C[a, b] of the module docstring for every 0 ≤ a < b ≤ K (∞ elsewhere), W²·s.

    `weight_s` (default `duration_s`) weighs each step in the mean and the squares: 0 for a
    freewheeling step, which costs nothing in any segment. A segment of less than
    `min_duration_s` (Σ `duration_s`) is ∞, except the start [0, `exempt_end`).
    """
    duration_s = np.asarray(duration_s, float)
    weight_s = duration_s if weight_s is None else np.asarray(weight_s, float)
    weight = np.concatenate(([0.0], np.cumsum(weight_s)))
    first = np.concatenate(([0.0], np.cumsum(weight_s * power_w)))
    second = np.concatenate(([0.0], np.cumsum(weight_s * power_w**2)))
    total_s = weight[None, :] - weight[:, None]
    work_j = first[None, :] - first[:, None]
    squares = second[None, :] - second[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        cost = squares - np.where(total_s > 0, work_j**2 / total_s, 0.0)
    cost = np.maximum(cost, 0.0)
    upper = np.triu(np.ones_like(cost, dtype=bool), k=1)
    if min_duration_s > 0.0:
        clock = np.concatenate(([0.0], np.cumsum(duration_s)))
        short = (clock[None, :] - clock[:, None]) < min_duration_s
        if 0 < exempt_end < clock.size:
            short[0, exempt_end] = False
        upper &= ~short
    return np.where(upper, cost, np.inf)


def _forbid_straddling(cost: np.ndarray, forced: tuple[int, ...]) -> list[int]:
    """Forbid (∞) every segment across a forced edge; the inner forced edges, sorted."""
    steps = cost.shape[0] - 1
    index = np.arange(steps + 1)
    for edge in forced:
        if 0 < edge < steps:
            cost[(index[:, None] < edge) & (index[None, :] > edge)] = np.inf
    return sorted({edge for edge in forced if 0 < edge < steps})


def _programme(cost: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """D_n(K) for n = 0…`count` (∞ for n = 0) and the choices to trace each plan back."""
    steps = cost.shape[0] - 1
    index = np.arange(steps + 1)
    best = np.full(steps + 1, np.inf)
    best[0] = 0.0
    choices = np.zeros((count + 1, steps + 1), dtype=np.int64)
    finish = np.full(count + 1, np.inf)
    for n in range(1, count + 1):
        totals = best[:, None] + cost
        choices[n] = np.argmin(totals, axis=0)
        best = totals[choices[n], index]
        finish[n] = best[steps]
    return finish, choices


def _trace(choices: np.ndarray, segments: int) -> tuple[int, ...]:
    steps = choices.shape[1] - 1
    edges = [steps]
    for n in range(segments, 0, -1):
        edges.append(int(choices[n, edges[-1]]))
    return tuple(reversed(edges))


def _fewest_at_lowest(finish: np.ndarray) -> int:
    """The fewest segments of the lowest cost (of equal costs the plan with fewer wins)."""
    lowest = float(np.min(finish))
    return int(np.flatnonzero(finish <= lowest * (1.0 + 1e-12) + 1e-9)[0])


def best_breakpoints(
    duration_s: np.ndarray,
    power_w: np.ndarray,
    count: int,
    *,
    forced: tuple[int, ...] = (),
    weight_s: np.ndarray | None = None,
    min_duration_s: float = 0.0,
) -> tuple[int, ...]:
    """The step edges 0 = e_0 < … < e_n = K (n ≤ `count`) that minimise Σ C(e_j, e_{j+1}).

    The exact programme of the module docstring; each edge in `forced` (0 < f < K) is one of
    the breakpoints, and no segment is shorter than `min_duration_s` but the one before the
    first forced edge (the start). `weight_s` as in `segment_cost_table`. Of equal costs the
    plan with fewer segments wins. InputError when no plan keeps the shortest duration.
    """
    steps = int(np.size(power_w))
    if count < 1:
        raise InputError(f"a plan needs at least 1 segment, not {count}")
    inner_forced = sorted({edge for edge in forced if 0 < edge < steps})
    cost = segment_cost_table(
        np.asarray(duration_s, float),
        np.asarray(power_w, float),
        weight_s=weight_s,
        min_duration_s=min_duration_s,
        exempt_end=inner_forced[0] if inner_forced else 0,
    )
    inner = _forbid_straddling(cost, forced)
    if count < len(inner) + 1:
        raise InputError(
            f"{len(inner)} forced breakpoints need at least {len(inner) + 1} segments, not {count}"
        )
    finish, choices = _programme(cost, min(count, steps))
    if not np.isfinite(finish).any():
        raise InputError(
            f"no plan of at most {count} segments keeps every segment {min_duration_s:.0f} s long"
        )
    return _trace(choices, _fewest_at_lowest(finish))


def segment_solution(
    solution: PacingSolution,
    problem: PacingProblem | Physiology,
    *,
    segments: int | None = None,
    name: str | None = None,
    cost_curve: bool = False,
) -> SegmentPlan:
    """The solution merged into segments a rider can hold: at most `segments` (default: the
    fewest within `DEFAULT_RMS_W` of the best of `default_segment_count`), none shorter than
    `MIN_SEGMENT_S` but the start.

    Breakpoints by the programme of the module docstring, the start its own segment, the
    solution's freewheeling steps cues of their segments (`FREEWHEEL_FRACTION`), targets within
    the power limit. Given the solve's `problem` (a `PacingProblem`), the plan is ridden on it
    in the simulator: targets are lowered where it would go over the limit, and the speeds,
    times and `cost` come from that ride; `cost_curve` True adds the cost of the plans of
    `COST_CURVE_COUNTS` segments. Given only the athlete's `Physiology` (no course at hand),
    speeds and times are the solution's at the segments' edges. `name` (default: the
    problem's) is what the files call the plan. InputError when the solution does not start
    where the problem does.
    """
    ride = problem if isinstance(problem, PacingProblem) else None
    physiology = problem.physiology if ride is not None else problem
    if ride is not None:
        _check_same_start(solution, ride)
    if name is None:
        name = ride.name if ride is not None else ""
    edges_m = np.asarray(solution.distance_m, dtype=np.float64)
    steps = int(solution.power_w.size)
    if steps < 1:
        raise InputError("the solution has no steps to make a plan of")
    if segments is not None:
        if isinstance(segments, bool) or not isinstance(segments, int | np.integer) or segments < 1:
            raise InputError(f"the number of segments is {segments!r}; give a whole number ≥ 1")
        if segments > MAX_PLAN_SEGMENTS:
            raise InputError(
                f"the number of segments is {segments}; a plan has at most {MAX_PLAN_SEGMENTS} "
                "(a head unit's workout holds about 100 steps)"
            )
    cut_array, free = _breakpoints_of(solution, physiology, segments)
    cut_m = edges_m[cut_array]
    duration_s = np.diff(solution.time_s)
    limit_w = _limits_along(solution, physiology, cut_array) - LIMIT_MARGIN_W

    def targets(free: np.ndarray) -> tuple[np.ndarray, list, tuple]:
        """The segments' targets (each the mean power of its pedalled steps, within the
        limit) and their freewheel stretches, by segment and all together."""
        weight_s = np.where(free, 0.0, duration_s)
        power = np.maximum(
            np.minimum(_mean_powers(weight_s, solution.power_w, cut_array), limit_w), 0.0
        )
        freewheel = freewheel_stretches(edges_m, free, cut_m)
        return power, freewheel, tuple(stretch for inside in freewheel for stretch in inside)

    power, freewheel, ridden_freewheel = targets(free)
    notes: list[str] = []
    cost = None
    curve: tuple[dict[str, float], ...] = ()
    if ride is None:
        time_at_m = np.interp(cut_m, edges_m, solution.time_s)
    else:
        try:
            power, result = _feasible_powers(
                solution, physiology, ride, cut_m, power, ridden_freewheel
            )
        except PlanStalls as stall:
            # The solution coasts over a crest the accurate ride cannot freewheel over (its
            # grid steps are coarser than the simulator's): pedal those stretches instead.
            if not ridden_freewheel:
                raise
            power, freewheel, ridden_freewheel = targets(np.zeros_like(free))
            power, result = _feasible_powers(
                solution, physiology, ride, cut_m, power, ridden_freewheel
            )
            notes.append(
                f"freewheeling where the solution coasts stalled the ride ({stall}); the plan "
                "pedals there instead"
            )
        time_at_m = np.interp(cut_m, result.distance_m, result.time_s)
        cost = plan_cost(solution, result)
        if cost.over_limit:
            notes.append(
                f"the targets still ask more than the power limit on {len(cost.over_limit)} "
                "stretches"
            )
        if cost_curve:
            curve = _cost_curve(solution, ride, len(cut_array) - 1, cost.cost_s)
    limits = _limits_along(solution, physiology, cut_array)
    start_steps = _start_steps(solution)
    rows = segment_rows(
        cut_m,
        power,
        time_at_m,
        freewheel,
        limits_w=limits,
        cp_w=physiology.cp_w,
        course=ride.course if ride else None,
        first_is_start=0 < start_steps == int(cut_array[1]),
    )
    return SegmentPlan(
        segments=rows,
        critical_power_w=float(physiology.cp_w),
        total_time_s=float(time_at_m[-1]),
        name=name,
        cost=cost,
        notes=tuple(notes),
        solution_time_s=float(solution.total_time_s),
        elapsed_s=float(solution.start.get("elapsed_s", 0.0)),
        cost_curve=curve,
    )


def segment_rows(
    cut_m: np.ndarray,
    power_w: np.ndarray,
    time_at_m: np.ndarray,
    freewheel: tuple[tuple[tuple[float, float], ...], ...],
    *,
    limits_w: np.ndarray,
    cp_w: float,
    course: Course | None,
    first_is_start: bool,
) -> tuple[Segment, ...]:
    """The rows of a plan with edges `cut_m`, targets `power_w`, the clock `time_at_m` at the
    edges and the freewheel stretches of each segment: each row's range (±`RANGE_FRACTION`,
    at least `RANGE_MIN_W`, at most the lowest power limit `limits_w` over it less the margin),
    expected speed, kind (from the course's grade where known) and cue. `first_is_start`
    makes the first segment the start."""
    grades = _grades(course, cut_m)
    rows = []
    for j in range(cut_m.size - 1):
        seconds = max(float(time_at_m[j + 1] - time_at_m[j]), 1e-9)
        target = float(power_w[j])
        spread = max(RANGE_MIN_W, RANGE_FRACTION * target)
        kind = _kind(j == 0 and first_is_start, target, grades[j], cp_w)
        cues = () if kind == "coast" else freewheel[j]
        rows.append(
            Segment(
                start_m=float(cut_m[j]),
                end_m=float(cut_m[j + 1]),
                power_w=target,
                power_low_w=max(0.0, target - spread),
                power_high_w=max(target, min(target + spread, float(limits_w[j]) - LIMIT_MARGIN_W)),
                speed_mps=float(cut_m[j + 1] - cut_m[j]) / seconds,
                end_time_s=float(time_at_m[j + 1]),
                cue=cue_text(
                    kind,
                    target,
                    float(cut_m[j + 1]),
                    seconds,
                    to_top=j + 1 == grades.size or not grades[j + 1] > TOP_GRADE,
                    freewheel_km=tuple(a / 1000 for a, _ in cues),
                ),
                kind=kind,
                freewheel_m=freewheel[j],
            )
        )
    return tuple(rows)


def _breakpoints_of(
    solution: PacingSolution, physiology: Physiology, segments: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """The plan's step edges and which steps freewheel.

    At most `segments` (default: `default_segment_count` of the solution's length), none of
    less than `MIN_SEGMENT_S` (+ `SEGMENT_MARGIN_S`) of the solution's time but the start (or
    any length when no plan keeps that, on a course of a minute or two). Without `segments`
    the plan has the fewest segments n whose cost D_n is within T·`DEFAULT_RMS_W`² of the
    lowest (T the pedalled time): the segments a steady road does not need are left out.
    """
    edges_m = np.asarray(solution.distance_m, dtype=np.float64)
    steps = int(solution.power_w.size)
    duration_s = np.diff(solution.time_s)
    start_steps = _start_steps(solution)
    free = solution.power_w < FREEWHEEL_FRACTION * physiology.cp_w
    free[:start_steps] = False
    weight_s = np.where(free, 0.0, duration_s)
    most = segments or default_segment_count(float(edges_m[-1] - edges_m[0]))
    forced = (start_steps,) if 0 < start_steps < steps and most > 1 else ()
    most = min(most, steps)
    for shortest_s in (MIN_SEGMENT_S + SEGMENT_MARGIN_S, 0.0):
        cost = segment_cost_table(
            duration_s,
            solution.power_w,
            weight_s=weight_s,
            min_duration_s=shortest_s,
            exempt_end=forced[0] if forced else 0,
        )
        _forbid_straddling(cost, forced)
        finish, choices = _programme(cost, most)
        if np.isfinite(finish).any():
            break
    if segments is not None:
        count = _fewest_at_lowest(finish)
    else:
        allowed = float(np.min(finish)) + float(np.sum(weight_s)) * DEFAULT_RMS_W**2
        count = int(np.flatnonzero(finish <= allowed)[0])
    return np.asarray(_trace(choices, count)), free


def freewheel_stretches(
    edges_m: np.ndarray, free: np.ndarray, cut_m: np.ndarray
) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The runs of freewheeling steps as (start, end) course distances, for each segment the
    parts inside it (a run across a segment's edge is split there)."""
    padded = np.concatenate(([False], free, [False])).astype(np.int8)
    change = np.flatnonzero(np.diff(padded))
    runs = [
        (float(edges_m[a]), float(edges_m[b]))
        for a, b in zip(change[::2], change[1::2], strict=True)
    ]
    return tuple(
        tuple((max(a, float(low)), min(b, float(high))) for a, b in runs if a < high and b > low)
        for low, high in itertools.pairwise(cut_m)
    )


def plan_cost(solution: PacingSolution, result: SimulationResult) -> PlanCost:
    """The ride's finish against the solution's, with where the held limit cut the plan."""
    planned = result.planned_power_w
    ridden = result.power_w
    cut_at = np.flatnonzero(planned - ridden > 0.01)
    cuts = tuple(
        {
            "start_m": float(result.distance_m[k]),
            "end_m": float(result.distance_m[k + 1]),
            "planned_w": float(planned[k]),
            "ridden_w": float(ridden[k]),
            "cut_w": float(planned[k] - ridden[k]),
        }
        for k in cut_at
    )
    total_s = float(result.total_time_s)
    return PlanCost(
        total_time_s=total_s,
        solution_time_s=float(solution.total_time_s),
        cost_s=total_s - float(solution.total_time_s),
        cost_percent=100.0 * (total_s - solution.total_time_s) / solution.total_time_s,
        min_w_j=float(result.min_w_j),
        over_limit=tuple(stretch.to_dict() for stretch in result.violations),
        limit_cuts=cuts,
    )


def _cost_curve(
    solution: PacingSolution, ride: PacingProblem, used: int, used_cost_s: float
) -> tuple[dict[str, float], ...]:
    """Seconds lost by the plans of `COST_CURVE_COUNTS` segments below `default_segment_count`,
    of that many, and of this plan (`used` segments), by the segments each has."""
    most = default_segment_count(ride.length_m)
    lost = {used: used_cost_s}
    for count in sorted({*(n for n in COST_CURVE_COUNTS if n < most), most}):
        plan = segment_solution(solution, ride, segments=count)
        lost.setdefault(len(plan.segments), plan.cost.cost_s)
    return tuple({"segments": n, "seconds_lost": lost[n]} for n in sorted(lost))


def _check_same_start(solution: PacingSolution, problem: PacingProblem) -> None:
    """InputError unless the solution starts where the problem does (a plan is ridden on the
    problem that was solved, from its start)."""
    start = solution.start
    solved_m = float(start["distance_m"])
    if abs(solved_m - problem.start.distance_m) > 0.5:
        raise InputError(
            f"the solution starts at {solved_m / 1000:.2f} km and the problem to ride its plan "
            f"on at {problem.start.distance_m / 1000:.2f} km; give the course and options the "
            "solve was made with"
        )


def cue_text(
    kind: str,
    power_w: float,
    end_m: float,
    seconds: float,
    *,
    to_top: bool = True,
    freewheel_km: tuple[float, ...] = (),
) -> str:
    """What to tell the rider for a segment, e.g. "seated, hold 265 W to the top, km 7.4";
    a climb that goes on after the segment (`to_top` False) says "climb at 265 W to km 7.4".
    A segment with freewheel stretches (`freewheel_km`, where each starts) names them: a
    descent "descend: up to 241 W, freewheel into the bends at km 14.1, 15.0, 15.6; to km
    16.2", any other "steady 242 W to km 9.0; freewheel at km 8.4"."""
    watts = f"{power_w:.0f} W"
    km = f"km {end_m / 1000:.1f}"
    if freewheel_km:
        bends = ", ".join(f"{at:.1f}" for at in freewheel_km)
        if kind == "descent":
            return f"descend: up to {watts}, freewheel into the bends at km {bends}; to {km}"
        return f"{cue_text(kind, power_w, end_m, seconds, to_top=to_top)}; freewheel at km {bends}"
    climb = f"seated, hold {watts} to the top, {km}" if to_top else f"climb at {watts} to {km}"
    return {
        "start": f"start hard: {watts} for {seconds:.0f} s, to {km}",
        "climb": climb,
        "descent": f"descend at {watts}, tuck, to {km}",
        "push": f"push {watts} to {km}",
        "steady": f"steady {watts} to {km}",
        "recover": f"ease to {watts} to {km}",
        "coast": f"freewheel, tuck, to {km}",
    }[kind]


def _start_steps(solution: PacingSolution) -> int:
    """How many steps the start takes: the first steps at the power limit (mode `max`)."""
    count = 0
    while count < len(solution.mode) and solution.mode[count] == "max":
        count += 1
    return count


def _mean_powers(duration_s: np.ndarray, power_w: np.ndarray, cut: np.ndarray) -> np.ndarray:
    """P̄ of each segment: the power doing the steps' work in their time (`duration_s` 0 for
    a freewheeling step: the mean of the pedalled ones; 0 W when none is)."""
    work_j = np.add.reduceat(duration_s * power_w, cut[:-1])
    seconds = np.add.reduceat(duration_s, cut[:-1])
    return work_j / np.maximum(seconds, 1e-12)


def _limits_along(solution: PacingSolution, physiology: Physiology, cut: np.ndarray) -> np.ndarray:
    """The lowest power limit of Eq. (5) over each segment, on the solution's W' balance at
    its steps' edges, those at both ends included."""
    at_edges = power_limits_w(solution.w_j, physiology)
    return lowest_in_spans(at_edges, cut[:-1], cut[1:] + 1)


def lowest_in_spans(values: np.ndarray, starts: np.ndarray, stops: np.ndarray) -> np.ndarray:
    """min(values[starts[k]:stops[k]]) for every k, ∞ for an empty span, in one pass."""
    starts, stops = np.asarray(starts, dtype=np.intp), np.asarray(stops, dtype=np.intp)
    lows = np.full(starts.shape, math.inf)
    some = stops > starts
    if some.any():
        padded = np.append(np.asarray(values, dtype=float), math.inf)
        ends = np.column_stack((starts[some], stops[some])).ravel()
        lows[some] = np.minimum.reduceat(padded, ends)[::2]
    return lows


def _ride(ride: PacingProblem, plan: PowerPlan) -> SimulationResult:
    """The plan ridden as given on the solve's problem, from its start state."""
    return ride.ride(plan, enforce_power_limit=False)


class PlanStalls(InputError):
    """The segmented plan, ridden on the solve's problem, stops short of the finish."""


def _feasible_powers(
    solution: PacingSolution,
    physiology: Physiology,
    ride: PacingProblem,
    cut_m: np.ndarray,
    power_w: np.ndarray,
    freewheel: tuple[tuple[float, float], ...],
) -> tuple[np.ndarray, SimulationResult]:
    """The targets brought within the limit (`_within_limit`), then raised by the top-up δ
    that rides fastest (`_spend_what_is_left`); with the ride of the plan on the problem with
    the limit held (the plan's cost)."""
    power, result = _within_limit(ride, cut_m, power_w, freewheel)
    power, result = _spend_what_is_left(physiology, ride, cut_m, power, result, freewheel)
    if not result.finished:
        raise PlanStalls(
            f"the segmented plan stalls at {result.stalled_at_m / 1000:.2f} km; "
            "ask for more segments"
        )
    held = ride.ride(segment_power_plan(cut_m, power, freewheel))
    if not held.finished:
        raise PlanStalls(
            f"the segmented plan stalls at {held.stalled_at_m / 1000:.2f} km; ask for more segments"
        )
    return power, held


def _within_limit(
    ride: PacingProblem,
    cut_m: np.ndarray,
    power_w: np.ndarray,
    freewheel: tuple[tuple[float, float], ...],
) -> tuple[np.ndarray, SimulationResult]:
    """Lower each segment the simulated ride takes over the limit to the limit there, less the
    margin, until none does (at most `MAX_FEASIBILITY_PASSES` rides)."""
    power = power_w.copy()
    result = _ride(ride, segment_power_plan(cut_m, power, freewheel))
    for _ in range(MAX_FEASIBILITY_PASSES):
        if not result.violations and result.finished:
            break
        for stretch in result.violations:
            first = int(np.searchsorted(cut_m, stretch.start_m, side="right")) - 1
            last = int(np.searchsorted(cut_m, stretch.end_m, side="left")) - 1
            for j in range(max(first, 0), min(last, power.size - 1) + 1):
                power[j] = max(0.0, min(power[j], stretch.worst_available_w - LIMIT_MARGIN_W))
        result = _ride(ride, segment_power_plan(cut_m, power, freewheel))
    return power, result


def _spend_what_is_left(
    physiology: Physiology,
    ride: PacingProblem,
    cut_m: np.ndarray,
    power_w: np.ndarray,
    result: SimulationResult,
    freewheel: tuple[tuple[float, float], ...],
) -> tuple[np.ndarray, SimulationResult]:
    """Raise every pedalled segment by the δ ∈ [0, `MAX_TOP_UP_W`] whose plan, brought within
    the limit again (`_within_limit`), finishes first (golden-section search to
    `TOP_UP_RESOLUTION_W`): the W' that constant targets leave unspent is spent evenly.

    Lowering targets to the limit, and riding constant power where the solution varied it,
    leaves W' in the tank at the finish.
    """
    pedalled = power_w >= 0.05 * physiology.cp_w
    if not pedalled.any() or result.violations or not result.finished:
        return power_w, result
    tried: dict[float, tuple[np.ndarray, SimulationResult]] = {0.0: (power_w, result)}

    def finish_s(delta_w: float) -> float:
        if delta_w not in tried:
            raised = np.where(pedalled, power_w + delta_w, power_w)
            tried[delta_w] = _within_limit(ride, cut_m, raised, freewheel)
        _, ridden = tried[delta_w]
        feasible = ridden.finished and not ridden.violations
        return ridden.total_time_s if feasible else math.inf

    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    low, high = 0.0, MAX_TOP_UP_W
    left, right = high - ratio * (high - low), low + ratio * (high - low)
    while high - low > TOP_UP_RESOLUTION_W:
        if finish_s(left) <= finish_s(right):
            high, right = right, left
            left = high - ratio * (high - low)
        else:
            low, left = left, right
            right = low + ratio * (high - low)
    best = min(tried, key=finish_s)
    return tried[best]


def _grades(course: Course | None, cut_m: np.ndarray) -> np.ndarray:
    """Mean grade of each segment (NaN without the course)."""
    if course is None:
        return np.full(cut_m.size - 1, math.nan)
    elevation = np.interp(cut_m, course.distance_m, course.elevation_m)
    return np.diff(elevation) / np.diff(cut_m)


def _kind(is_start: bool, power_w: float, grade: float, cp_w: float) -> str:
    """The segment's kind for its cue: the start, the terrain where known, else the effort."""
    if is_start:
        return "start"
    if power_w < 0.05 * cp_w:
        return "coast"
    if grade > CLIMB_GRADE:
        return "climb"
    if grade < DESCENT_GRADE:
        return "descent"
    if power_w > 1.03 * cp_w:
        return "push"
    if power_w < 0.9 * cp_w:
        return "recover"
    return "steady"
