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

The start is its own segment: the first steps at the power limit of Eq. (5) (mode `max`), the
seconds above CP that take a standing or rolling start up to speed.

The targets stay feasible. Each is at most the power limit min(CP + alpha·w, max_power)
(Eq. 5) anywhere along the segment, less `LIMIT_MARGIN_W`, with w the solution's W' balance;
given the solve's problem (`pacinglab.solver.problem.PacingProblem`: its course, rider, day,
corner caps and start state), the plan is then ridden on that problem in the accurate simulator
(`PacingProblem.ride`) as given, and every segment where it would ask more than the limit is
lowered to the limit there, until the ride is within the limit everywhere (W' ≥ 0). That ride
gives the segments' expected speeds and times and the plan's cost: its finish time against the
full solution's (`PlanCost`), on the same road, so that no plan beats the optimum it simplifies
by more than the solver's stated accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import power_limit_w
from pacinglab.physics.parameters import Physiology
from pacinglab.physics.simulate import PowerPlan, SimulationResult
from pacinglab.solver.problem import PacingProblem
from pacinglab.solver.result import PacingSolution
from pacinglab.text import clock_text

SEGMENT_LENGTH_M = 600.0
"""The default plan has about one segment per this distance."""

MAX_SEGMENTS = 60
"""No default plan has more segments than this (a head unit's workout holds ~100 steps)."""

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
    coast.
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

    @property
    def length_m(self) -> float:
        return self.end_m - self.start_m

    def to_dict(self) -> dict[str, Any]:
        """The row of the segment table (`SEGMENT_COLUMNS`)."""
        return {name: getattr(self, name) for name in SEGMENT_COLUMNS}


@dataclass(frozen=True)
class PlanCost:
    """The segmented plan ridden in the accurate simulator against the full solution.

    `cost_s` = plan − solution finish time, `cost_percent` its share of the solution's time;
    `min_w_j` the lowest W' balance of the ride; `over_limit` the stretches where the targets
    still ask more than the limit (empty for a feasible plan).
    """

    total_time_s: float
    solution_time_s: float
    cost_s: float
    cost_percent: float
    min_w_j: float
    over_limit: tuple[dict[str, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "total_time_s": self.total_time_s,
            "solution_time_s": self.solution_time_s,
            "cost_s": self.cost_s,
            "cost_percent": self.cost_percent,
            "min_w_j": self.min_w_j,
            "over_limit": [dict(stretch) for stretch in self.over_limit],
        }


@dataclass(frozen=True)
class SegmentPlan:
    """A plan of segments, with what the exports write about it.

    `critical_power_w` is the athlete's CP, which the trainer formats (ZWO, MRC) take as FTP;
    `total_time_s` the predicted time of the whole plan (from its start); `solution_time_s` the
    full solution's; `cost` present when it was ridden on the solve's problem. `elapsed_s` is the
    time already ridden to the plan's start (a re-plan's), which puts its clock on the course's.
    """

    segments: tuple[Segment, ...]
    critical_power_w: float
    total_time_s: float
    name: str = ""
    cost: PlanCost | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    solution_time_s: float | None = None
    elapsed_s: float = 0.0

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
        """The targets as a simulator plan."""
        return _power_plan(
            np.array([s.start_m for s in self.segments] + [self.end_m]),
            np.array([s.power_w for s in self.segments]),
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the segment rows under `segments`."""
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
        }


def default_segment_count(length_m: float) -> int:
    """About one segment per `SEGMENT_LENGTH_M` of course, at least 2, at most `MAX_SEGMENTS`."""
    return int(min(MAX_SEGMENTS, max(2, round(length_m / SEGMENT_LENGTH_M))))


def segment_cost_table(duration_s: np.ndarray, power_w: np.ndarray) -> np.ndarray:
    """C[a, b] of the module docstring for every 0 ≤ a < b ≤ K (∞ elsewhere), W²·s."""
    weight = np.concatenate(([0.0], np.cumsum(duration_s)))
    first = np.concatenate(([0.0], np.cumsum(duration_s * power_w)))
    second = np.concatenate(([0.0], np.cumsum(duration_s * power_w**2)))
    total_s = weight[None, :] - weight[:, None]
    work_j = first[None, :] - first[:, None]
    squares = second[None, :] - second[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        cost = squares - np.where(total_s > 0, work_j**2 / total_s, 0.0)
    cost = np.maximum(cost, 0.0)
    upper = np.triu(np.ones_like(cost, dtype=bool), k=1)
    return np.where(upper, cost, np.inf)


def best_breakpoints(
    duration_s: np.ndarray,
    power_w: np.ndarray,
    count: int,
    *,
    forced: tuple[int, ...] = (),
) -> tuple[int, ...]:
    """The step edges 0 = e_0 < … < e_n = K (n ≤ `count`) that minimise Σ C(e_j, e_{j+1}).

    The exact programme of the module docstring; each edge in `forced` (0 < f < K) is one of
    the breakpoints. Of equal costs the plan with fewer segments wins.
    """
    steps = int(np.size(power_w))
    if count < 1:
        raise InputError(f"a plan needs at least 1 segment, not {count}")
    cost = segment_cost_table(np.asarray(duration_s, float), np.asarray(power_w, float))
    index = np.arange(steps + 1)
    for edge in forced:
        if 0 < edge < steps:
            cost[(index[:, None] < edge) & (index[None, :] > edge)] = np.inf
    inner = sorted({edge for edge in forced if 0 < edge < steps})
    if count < len(inner) + 1:
        raise InputError(
            f"{len(inner)} forced breakpoints need at least {len(inner) + 1} segments, not {count}"
        )
    count = min(count, steps)
    best = np.full(steps + 1, np.inf)
    best[0] = 0.0
    choices = np.zeros((count + 1, steps + 1), dtype=np.int64)
    finish = np.full(count + 1, np.inf)
    for n in range(1, count + 1):
        totals = best[:, None] + cost
        choices[n] = np.argmin(totals, axis=0)
        best = totals[choices[n], index]
        finish[n] = best[steps]
    lowest = float(np.min(finish))
    segments = int(np.flatnonzero(finish <= lowest * (1.0 + 1e-12) + 1e-9)[0])
    edges = [steps]
    for n in range(segments, 0, -1):
        edges.append(int(choices[n, edges[-1]]))
    return tuple(reversed(edges))


def segment_solution(
    solution: PacingSolution,
    problem: PacingProblem | Physiology,
    *,
    segments: int | None = None,
    name: str | None = None,
) -> SegmentPlan:
    """The solution merged into at most `segments` segments (default: `default_segment_count`).

    Breakpoints by `best_breakpoints`, the start its own segment, targets within the power
    limit (module docstring). Given the solve's `problem` (a `PacingProblem`), the plan is
    ridden on it in the simulator: targets are lowered where it would go over the limit, and
    the speeds, times and `cost` come from that ride. Given only the athlete's `Physiology`
    (no course at hand), speeds and times are the solution's at the segments' edges. `name`
    (default: the problem's) is what the files call the plan. InputError when the solution does
    not start where the problem does.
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
    if segments is None:
        segments = default_segment_count(float(edges_m[-1] - edges_m[0]))
    if isinstance(segments, bool) or not isinstance(segments, int | np.integer) or segments < 1:
        raise InputError(f"the number of segments is {segments!r}; give a whole number ≥ 1")
    if segments > MAX_PLAN_SEGMENTS:
        raise InputError(
            f"the number of segments is {segments}; a plan has at most {MAX_PLAN_SEGMENTS} "
            "(a head unit's workout holds about 100 steps)"
        )
    duration_s = np.diff(solution.time_s)
    start_steps = _start_steps(solution)
    forced = (start_steps,) if 0 < start_steps < steps and segments > 1 else ()
    cut = best_breakpoints(duration_s, solution.power_w, int(segments), forced=forced)
    cut_array = np.asarray(cut)
    cut_m = edges_m[cut_array]
    power = _mean_powers(duration_s, solution.power_w, cut_array)
    power = np.minimum(power, _limits_along(solution, physiology, cut_array) - LIMIT_MARGIN_W)
    power = np.maximum(power, 0.0)
    notes: list[str] = []
    cost = None
    if ride is None:
        time_at_m = np.interp(cut_m, edges_m, solution.time_s)
    else:
        power, result = _feasible_powers(solution, physiology, ride, cut_m, power)
        time_at_m = np.interp(cut_m, result.distance_m, result.time_s)
        over = tuple(stretch.to_dict() for stretch in result.violations)
        total_s = float(result.total_time_s)
        cost = PlanCost(
            total_time_s=total_s,
            solution_time_s=float(solution.total_time_s),
            cost_s=total_s - float(solution.total_time_s),
            cost_percent=100.0 * (total_s - solution.total_time_s) / solution.total_time_s,
            min_w_j=float(result.min_w_j),
            over_limit=over,
        )
        if over:
            notes.append(
                f"the targets still ask more than the power limit on {len(over)} stretches"
            )
    limits = _limits_along(solution, physiology, cut_array)
    grades = _grades(ride.course if ride else None, cut_m)
    rows = []
    for j in range(cut_array.size - 1):
        seconds = max(float(time_at_m[j + 1] - time_at_m[j]), 1e-9)
        target = float(power[j])
        spread = max(RANGE_MIN_W, RANGE_FRACTION * target)
        kind = _kind(j == 0 and bool(forced), target, grades[j], physiology.cp_w)
        rows.append(
            Segment(
                start_m=float(cut_m[j]),
                end_m=float(cut_m[j + 1]),
                power_w=target,
                power_low_w=max(0.0, target - spread),
                power_high_w=max(target, min(target + spread, float(limits[j]) - LIMIT_MARGIN_W)),
                speed_mps=float(cut_m[j + 1] - cut_m[j]) / seconds,
                end_time_s=float(time_at_m[j + 1]),
                cue=cue_text(
                    kind,
                    target,
                    float(cut_m[j + 1]),
                    seconds,
                    to_top=j + 1 == grades.size or not grades[j + 1] > TOP_GRADE,
                ),
                kind=kind,
            )
        )
    return SegmentPlan(
        segments=tuple(rows),
        critical_power_w=float(physiology.cp_w),
        total_time_s=float(time_at_m[-1]),
        name=name,
        cost=cost,
        notes=tuple(notes),
        solution_time_s=float(solution.total_time_s),
        elapsed_s=float(solution.start.get("elapsed_s", 0.0)),
    )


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
    kind: str, power_w: float, end_m: float, seconds: float, *, to_top: bool = True
) -> str:
    """What to tell the rider for a segment, e.g. "seated, hold 265 W to the top, km 7.4";
    a climb that goes on after the segment (`to_top` False) says "climb at 265 W to km 7.4"."""
    watts = f"{power_w:.0f} W"
    km = f"km {end_m / 1000:.1f}"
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
    """P̄ of each segment: the power doing the steps' work in their time."""
    work_j = np.add.reduceat(duration_s * power_w, cut[:-1])
    seconds = np.add.reduceat(duration_s, cut[:-1])
    return work_j / np.maximum(seconds, 1e-12)


def _limits_along(solution: PacingSolution, physiology: Physiology, cut: np.ndarray) -> np.ndarray:
    """The lowest power limit of Eq. (5) over each segment, on the solution's W' balance."""
    at_edges = np.array([power_limit_w(float(w), physiology) for w in solution.w_j])
    return np.array([float(np.min(at_edges[cut[j] : cut[j + 1] + 1])) for j in range(cut.size - 1)])


def _power_plan(edges_m: np.ndarray, power_w: np.ndarray) -> PowerPlan:
    return PowerPlan(distance_m=edges_m, power_w=power_w)


def _ride(ride: PacingProblem, plan: PowerPlan) -> SimulationResult:
    """The plan ridden as given on the solve's problem, from its start state."""
    return ride.ride(plan, enforce_power_limit=False)


def _feasible_powers(
    solution: PacingSolution,
    physiology: Physiology,
    ride: PacingProblem,
    cut_m: np.ndarray,
    power_w: np.ndarray,
) -> tuple[np.ndarray, SimulationResult]:
    """The targets brought within the limit (`_within_limit`), then raised by the top-up δ
    that rides fastest (`_spend_what_is_left`)."""
    power, result = _within_limit(solution, physiology, ride, cut_m, power_w)
    power, result = _spend_what_is_left(solution, physiology, ride, cut_m, power, result)
    if not result.finished:
        raise InputError(
            f"the segmented plan stalls at {result.stalled_at_m / 1000:.2f} km; "
            "ask for more segments"
        )
    return power, result


def _within_limit(
    solution: PacingSolution,
    physiology: Physiology,
    ride: PacingProblem,
    cut_m: np.ndarray,
    power_w: np.ndarray,
) -> tuple[np.ndarray, SimulationResult]:
    """Lower each segment the simulated ride takes over the limit to the limit there, less the
    margin, until none does (at most `MAX_FEASIBILITY_PASSES` rides)."""
    power = power_w.copy()
    result = _ride(ride, _power_plan(cut_m, power))
    for _ in range(MAX_FEASIBILITY_PASSES):
        if not result.violations and result.finished:
            break
        for stretch in result.violations:
            first = int(np.searchsorted(cut_m, stretch.start_m, side="right")) - 1
            last = int(np.searchsorted(cut_m, stretch.end_m, side="left")) - 1
            for j in range(max(first, 0), min(last, power.size - 1) + 1):
                power[j] = max(0.0, min(power[j], stretch.worst_available_w - LIMIT_MARGIN_W))
        result = _ride(ride, _power_plan(cut_m, power))
    return power, result


def _spend_what_is_left(
    solution: PacingSolution,
    physiology: Physiology,
    ride: PacingProblem,
    cut_m: np.ndarray,
    power_w: np.ndarray,
    result: SimulationResult,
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
            tried[delta_w] = _within_limit(solution, physiology, ride, cut_m, raised)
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
