"""Two rides of one course side by side: where the time went, kilometre by kilometre.

The paper's Greenville test (Section VIII-B, Fig. 10) compares Sub 14's self-paced ride on the
CompuTrainer (34 min 8 s) with the optimal plan of the dynamic programme (27 min 41 s): 6 min
27 s, lost because her power was less even (its standard deviation 7.2 W above the plan's) and
because she rode below CP in the second half and finished with her W' refilled, where the
optimum finishes empty. This module makes that comparison for any two rides: each is a
`RideTrace` (elapsed time, and power, speed and W' balance where known, at points along the
course), and `compare_rides` returns

- the total time difference, and the time lost per kilometre: the gap in time-at-distance
  (linear in distance between a ride's points) at every kilometre mark, differenced, so the
  kilometres add up to the total exactly;
- the kilometre where most time was lost, and for each kilometre a reason read off the data:
  coasting where the other pedals, the power difference on the climb, flat or descent where it
  is largest, an empty tank, the W' carried into what follows or left unspent at the finish;
- both rides on a common 100 m grid (time, speed and W' at the grid points, mean power over
  each 100 m cell, and the course's elevation) for the plots of Fig. 10.

Compare like with like: a CompuTrainer ride (footnote 2) against a plan solved with
`Conditions(trainer=True)`, a road ride against a plan for the road.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pacinglab.errors import InputError
from pacinglab.io.series import ActivitySeries
from pacinglab.physics.course import Course, geodesic_steps
from pacinglab.physics.dynamics import recovery_coefficients
from pacinglab.physics.parameters import Physiology
from pacinglab.physics.replay import PAUSE_S, distance_along
from pacinglab.physics.simulate import SimulationResult
from pacinglab.text import clock_text

KM_M = 1000.0
"""The splits of the comparison (m)."""

GRID_M = 100.0
"""Spacing of the common grid for the plots (m), the paper's Δs (Section VII)."""

COVERAGE_TOLERANCE = 0.03
"""A recorded ride whose own length differs from the course's by more than this fraction is
not a ride of the whole course (a GPS track of the same road measures within about 1 %)."""

COVER_SLACK_M = 1.0
"""A ride may start or end this much short of the compared range and still cover it (m)."""

COAST_W = 20.0
"""Below this mean power (W) over 100 m the rider is coasting."""

COAST_REASON_M = 200.0
"""Coasting (or pedalling) where the other ride does not, over at least this much of a
kilometre (m), is the reason given for it."""

POWER_GAP_W = 5.0
"""A power difference smaller than this (W) is riding the same power."""

W_GAP_J = 500.0
"""A W' difference smaller than this (J) is not worth a coach's attention."""

EMPTY_FRACTION = 0.05
"""A tank below this fraction of the fuller of the two rides' tanks is empty."""

CLIMB_GRADE = 0.02
"""A 100 m cell steeper than this (fraction) is a climb, below its negative a descent."""

EVEN_S = 0.05
"""A kilometre lost or gained by less than this (s) is ridden level."""


@dataclass(frozen=True)
class RideTrace:
    """One ride at points along the course: n points, n − 1 intervals between them.

    `distance_m` (strictly increasing, from the course start) and `time_s` (elapsed, never
    decreasing) at the points; `speed_mps` and `w_j` (W' balance, Eq. 10) at the points and
    `power_w` (mean pedal power over each interval) where known, else None. `source` says where
    the trace came from (simulation, solution or recording).
    """

    distance_m: np.ndarray
    time_s: np.ndarray
    power_w: np.ndarray | None = None
    speed_mps: np.ndarray | None = None
    w_j: np.ndarray | None = None
    source: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        distance = np.asarray(self.distance_m, dtype=np.float64)
        time = np.asarray(self.time_s, dtype=np.float64)
        n = distance.size
        if distance.ndim != 1 or n < 2:
            raise InputError("a ride needs at least two points along the course")
        if time.shape != (n,):
            raise InputError(f"a ride with {n} distances needs {n} times, got {time.size}")
        if not (np.all(np.isfinite(distance)) and np.all(np.isfinite(time))):
            raise InputError("a ride's distances and times must be finite numbers")
        if np.any(np.diff(distance) <= 0):
            raise InputError("a ride's distances must strictly increase")
        if np.any(np.diff(time) < 0):
            raise InputError("a ride's elapsed time must never decrease")
        object.__setattr__(self, "distance_m", distance)
        object.__setattr__(self, "time_s", time)
        for name, size in (("power_w", n - 1), ("speed_mps", n), ("w_j", n)):
            values = getattr(self, name)
            if values is None:
                continue
            values = np.asarray(values, dtype=np.float64)
            if values.shape != (size,) or not np.all(np.isfinite(values)):
                raise InputError(f"a ride with {n} points needs {size} finite values of {name}")
            object.__setattr__(self, name, values)

    @property
    def total_time_s(self) -> float:
        """Elapsed time from the first point to the last."""
        return float(self.time_s[-1] - self.time_s[0])

    @classmethod
    def from_simulation(cls, result: SimulationResult) -> RideTrace:
        """A simulated ride (`pacinglab.physics.simulate`) at its breakpoints.

        A ride that stalled ends at the stall: it does not cover the course, and is refused.
        """
        if not result.finished:
            raise InputError(
                f"the simulated ride stalled at {result.stalled_at_m / 1000:.2f} km: it does not "
                "finish the course, so there is no ride to compare"
            )
        return cls(
            distance_m=result.distance_m,
            time_s=result.time_s,
            power_w=result.power_w,
            speed_mps=result.speed_mps,
            w_j=result.w_j,
            source="simulation",
        )

    @classmethod
    def from_solution(cls, solution: Any) -> RideTrace:
        """A pacing solution at its step edges: any object with the `PacingSolution` fields
        `distance_m` (N + 1), `time_s`, `speed_mps`, `w_j` (N + 1) and `power_w` (N)."""
        return cls(
            distance_m=solution.distance_m,
            time_s=solution.time_s,
            power_w=solution.power_w,
            speed_mps=solution.speed_mps,
            w_j=solution.w_j,
            source="solution",
            notes=tuple(getattr(solution, "notes", ())),
        )

    @classmethod
    def from_recording(
        cls,
        series: ActivitySeries,
        course: Course,
        *,
        physiology: Physiology | None = None,
        w0_j: float | None = None,
    ) -> RideTrace:
        """A recorded ride of `course`, mapped onto it by distance.

        Each sample's distance along the course comes from its positions (or the device's
        distance channel without them), scaled to the course length, as in the replay of a
        recorded ride (`pacinglab.physics.replay`). A ride whose own length differs from the
        course's by more than `COVERAGE_TOLERANCE` is refused: it does not cover the course (or
        covers more, with a warm-up). Elapsed time leaves out pauses, recording steps longer
        than `PAUSE_S` (5 s, the recorder stopped); a stop with the recorder running counts,
        as it does in a race. The clock starts when the rider leaves the start and stops on
        arrival. Power over each recording step is the power recorded at its end (missing
        samples 0 W). With `physiology`, the W' balance follows the paper's Eq. (10) exactly
        for that piecewise-constant power, from `w0_j` (AWC when None), capped at AWC and not
        clipped at 0 (a negative balance means the ride held more than the model allows); a
        pause refills it at the 0 W rate, CP − b.
        """
        _check_coverage(series, course)
        start_m = float(course.distance_m[0])
        along_m = start_m + distance_along(series, course.length_m)
        step_s = np.diff(np.asarray(series.time_s, dtype=np.float64))
        paused = step_s > PAUSE_S
        clock_s = np.concatenate(([0.0], np.cumsum(np.where(paused, 0.0, step_s))))
        power = None
        if series.power_w is not None:
            power = np.nan_to_num(np.asarray(series.power_w[1:], dtype=np.float64), nan=0.0)
            power = np.maximum(np.where(paused, 0.0, power), 0.0)
        w_j = None
        notes = []
        if physiology is not None and power is None:
            notes.append("the ride has no power, so its W' balance is unknown")
        elif physiology is not None:
            w_j = _paper_balance(step_s, power, physiology, w0_j)

        # the points that move on: the last sample of every stop, from departure to arrival
        departed = int(np.flatnonzero(along_m == along_m[0])[-1])
        arrived = int(np.flatnonzero(along_m >= along_m[-1])[0])
        if arrived <= departed:
            raise InputError("the ride does not move along the course")
        index = np.arange(departed, arrived + 1)
        moves_on = np.append(along_m[index[:-1] + 1] > along_m[index[:-1]], True)
        index = index[moves_on]
        work_j = None
        if power is not None:
            work_j = np.concatenate(([0.0], np.cumsum(power * np.where(paused, 0.0, step_s))))
        time_s = clock_s[index] - clock_s[departed]
        distance_m = along_m[index]
        mean_power = None
        if work_j is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                mean_power = np.diff(work_j[index]) / np.diff(time_s)
            mean_power = np.where(np.isfinite(mean_power), mean_power, 0.0)
        speed = _recorded_speed(series, index, distance_m, time_s)
        if paused.any():
            notes.append(
                f"left out the recorder's pauses longer than {PAUSE_S:g} s: "
                f"{int(paused.sum())}, {float(step_s[paused].sum()):.0f} s in all"
            )
        return cls(
            distance_m=distance_m,
            time_s=time_s,
            power_w=mean_power,
            speed_mps=speed,
            w_j=None if w_j is None else w_j[index],
            source="recording",
            notes=tuple(notes),
        )


@dataclass(frozen=True)
class KmSplit:
    """One kilometre (the last may be shorter) of the comparison.

    `time_lost_s` is the other ride's time over it minus the reference's (positive: the other
    ride is slower there). Mean powers are time-weighted (work over time), W' balances at the
    kilometre's end; None where a ride does not know them. `terrain` is the course's mean grade
    over the kilometre in words (climb, descent, flat; None without the course). `reason` says
    in a coach's words what the data show.
    """

    start_m: float
    end_m: float
    reference_time_s: float
    other_time_s: float
    time_lost_s: float
    reference_power_w: float | None
    other_power_w: float | None
    reference_w_j: float | None
    other_w_j: float | None
    mean_grade: float | None
    terrain: str | None
    reason: str

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "start_m": self.start_m,
            "end_m": self.end_m,
            "reference_time_s": self.reference_time_s,
            "other_time_s": self.other_time_s,
            "time_lost_s": self.time_lost_s,
            "reference_power_w": _number(self.reference_power_w),
            "other_power_w": _number(self.other_power_w),
            "reference_w_j": _number(self.reference_w_j),
            "other_w_j": _number(self.other_w_j),
            "mean_grade": _number(self.mean_grade),
            "terrain": self.terrain,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class ComparisonGrid:
    """Both rides on one distance grid every `GRID_M` (and the finish): n points, n − 1 cells.

    Time (from the start of the compared range), speed and W' at the points; mean power over
    each cell [distance_m[i], distance_m[i + 1]) (work over time); elevation at the points when
    the course is known. A channel a ride lacks is None.
    """

    distance_m: np.ndarray
    elevation_m: np.ndarray | None
    reference_time_s: np.ndarray
    other_time_s: np.ndarray
    reference_speed_mps: np.ndarray | None
    other_speed_mps: np.ndarray | None
    reference_power_w: np.ndarray | None
    other_power_w: np.ndarray | None
    reference_w_j: np.ndarray | None
    other_w_j: np.ndarray | None

    def to_dict(self) -> dict[str, list[float | None] | None]:
        """JSON-ready form: lists, None for a missing channel or value."""
        return {name: _numbers(getattr(self, name)) for name in self.__dataclass_fields__}


@dataclass(frozen=True)
class RideComparison:
    """How `labels[1]` (the other ride) fared against `labels[0]` (the reference).

    `time_difference_s` is the other ride's total time minus the reference's over the compared
    range (positive: the other ride is slower); the kilometres' `time_lost_s` add up to it.
    `most_lost_km` indexes `kms`. `power_sd_w` is the time-weighted standard deviation of each
    ride's 100 m mean powers (the paper: 7.2 W lower for the optimum than for Sub 14's ride).
    """

    labels: tuple[str, str]
    start_m: float
    end_m: float
    reference_time_s: float
    other_time_s: float
    time_difference_s: float
    kms: tuple[KmSplit, ...]
    most_lost_km: int
    power_sd_w: tuple[float | None, float | None]
    grid: ComparisonGrid
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def time_lost_per_km_s(self) -> np.ndarray:
        """Time lost in each kilometre (s)."""
        return np.array([km.time_lost_s for km in self.kms])

    def summary_lines(self) -> list[str]:
        """The comparison in a few lines of text."""
        reference, other = self.labels
        lines = [
            f"{reference} {clock_text(self.reference_time_s)}, "
            f"{other} {clock_text(self.other_time_s)}: "
            f"{other} {'loses' if self.time_difference_s >= 0 else 'gains'} "
            f"{abs(self.time_difference_s):.1f} s"
        ]
        for number, km in enumerate(self.kms, start=1):
            mark = " (most lost)" if number - 1 == self.most_lost_km else ""
            lines.append(f"km {number}{mark}: {km.reason}")
        return lines

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (no NaN: None)."""
        return {
            "labels": list(self.labels),
            "start_m": self.start_m,
            "end_m": self.end_m,
            "reference_time_s": self.reference_time_s,
            "other_time_s": self.other_time_s,
            "time_difference_s": self.time_difference_s,
            "time_lost_per_km_s": self.time_lost_per_km_s.tolist(),
            "most_lost_km": self.most_lost_km,
            "kms": [km.to_dict() for km in self.kms],
            "power_sd_w": [_number(value) for value in self.power_sd_w],
            "grid": self.grid.to_dict(),
            "notes": list(self.notes),
        }


def compare_rides(
    reference: RideTrace,
    other: RideTrace,
    *,
    labels: Sequence[str] = ("optimal", "self-paced"),
    course: Course | None = None,
) -> RideComparison:
    """Compare two rides of one course over the reference's range (module docstring).

    The other ride must cover the reference's range (within `COVER_SLACK_M`); both clocks are
    taken from the start of that range, and the kilometres are counted from there (a re-plan
    from 12.3 km has its marks at 13.3, 14.3, ... km). `most_lost_km` is the kilometre with the
    largest time lost, the smallest gain when the other ride is faster everywhere. With
    `course`, the grid carries the elevation and the reasons name the terrain (climb, descent
    or flat, by `CLIMB_GRADE`).
    """
    if len(labels) != 2 or not all(isinstance(label, str) and label for label in labels):
        raise InputError("give two labels, one for each ride: (reference, other)")
    label_pair = (str(labels[0]), str(labels[1]))
    start_m = float(reference.distance_m[0])
    end_m = float(reference.distance_m[-1])
    if (
        other.distance_m[0] > start_m + COVER_SLACK_M
        or other.distance_m[-1] < end_m - COVER_SLACK_M
    ):
        raise InputError(
            f"the {label_pair[1]} ride covers {other.distance_m[0] / 1000:.2f} to "
            f"{other.distance_m[-1] / 1000:.2f} km but the {label_pair[0]} ride goes from "
            f"{start_m / 1000:.2f} to {end_m / 1000:.2f} km; compare rides of the same course"
        )
    if course is not None and not (
        course.distance_m[0] <= start_m + COVER_SLACK_M
        and course.distance_m[-1] >= end_m - COVER_SLACK_M
    ):
        raise InputError(
            f"the course is {course.length_m / 1000:.2f} km long but the rides go to "
            f"{end_m / 1000:.2f} km; give the course the rides were ridden on"
        )

    grid_m = _marks(start_m, end_m, GRID_M)
    km_m = _marks(start_m, end_m, KM_M)
    ref_at = _Sampled(reference, grid_m, start_m)
    other_at = _Sampled(other, grid_m, start_m)
    elevation = None if course is None else np.interp(grid_m, course.distance_m, course.elevation_m)
    cell_grade = None if elevation is None else np.diff(elevation) / np.diff(grid_m)

    ref_km_s = _time_at(reference, km_m, start_m)
    other_km_s = _time_at(other, km_m, start_m)
    gap_s = other_km_s - ref_km_s
    lost_s = np.diff(gap_s)
    tank_j = max(
        (float(np.max(trace.w_j)) for trace in (reference, other) if trace.w_j is not None),
        default=math.nan,
    )

    kms = []
    for k in range(km_m.size - 1):
        a_m, b_m = float(km_m[k]), float(km_m[k + 1])
        cells = np.flatnonzero((grid_m[:-1] >= a_m - 1e-9) & (grid_m[:-1] < b_m - 1e-9))
        mean_grade = None
        if elevation is not None:
            rise = np.interp(b_m, grid_m, elevation) - np.interp(a_m, grid_m, elevation)
            mean_grade = float(rise / (b_m - a_m))
        ref_power = _mean_power(ref_at, cells)
        other_power = _mean_power(other_at, cells)
        ref_w = _value_at(reference.w_j, reference, b_m)
        other_w = _value_at(other.w_j, other, b_m)
        reason = _reason(
            label_pair,
            float(lost_s[k]),
            cells,
            grid_m,
            cell_grade,
            ref_at,
            other_at,
            ref_w,
            other_w,
            tank_j,
            last=k == km_m.size - 2,
            km_end_m=b_m,
            end_m=end_m,
        )
        kms.append(
            KmSplit(
                start_m=a_m,
                end_m=b_m,
                reference_time_s=float(ref_km_s[k + 1] - ref_km_s[k]),
                other_time_s=float(other_km_s[k + 1] - other_km_s[k]),
                time_lost_s=float(lost_s[k]),
                reference_power_w=ref_power,
                other_power_w=other_power,
                reference_w_j=ref_w,
                other_w_j=other_w,
                mean_grade=mean_grade,
                terrain=None if mean_grade is None else _terrain(mean_grade),
                reason=reason,
            )
        )

    notes = [
        f"{label}: {note}"
        for label, trace in zip(label_pair, (reference, other), strict=True)
        for note in trace.notes
    ]
    return RideComparison(
        labels=label_pair,
        start_m=start_m,
        end_m=end_m,
        reference_time_s=float(ref_km_s[-1]),
        other_time_s=float(other_km_s[-1]),
        time_difference_s=float(gap_s[-1]),
        kms=tuple(kms),
        most_lost_km=int(np.argmax(lost_s)),
        power_sd_w=(_power_sd(ref_at), _power_sd(other_at)),
        grid=ComparisonGrid(
            distance_m=grid_m,
            elevation_m=elevation,
            reference_time_s=ref_at.time_s,
            other_time_s=other_at.time_s,
            reference_speed_mps=ref_at.speed_mps,
            other_speed_mps=other_at.speed_mps,
            reference_power_w=ref_at.power_w,
            other_power_w=other_at.power_w,
            reference_w_j=ref_at.w_j,
            other_w_j=other_at.w_j,
        ),
        notes=tuple(notes),
    )


class _Sampled:
    """A ride on the grid: time, speed and W' at the points, mean power over the cells."""

    def __init__(self, trace: RideTrace, grid_m: np.ndarray, start_m: float) -> None:
        self.time_s = _time_at(trace, grid_m, start_m)
        self.cell_s = np.diff(self.time_s)
        self.speed_mps = _interpolated(trace.speed_mps, trace, grid_m)
        self.w_j = _interpolated(trace.w_j, trace, grid_m)
        self.power_w = None
        if trace.power_w is not None:
            work_j = np.concatenate(([0.0], np.cumsum(trace.power_w * np.diff(trace.time_s))))
            cell_j = np.diff(np.interp(grid_m, trace.distance_m, work_j))
            with np.errstate(divide="ignore", invalid="ignore"):
                power = cell_j / self.cell_s
            self.power_w = np.where(self.cell_s > 0, power, 0.0)


def _marks(start_m: float, end_m: float, step_m: float) -> np.ndarray:
    """start, start + step, ... and the end; a last piece under 1 mm joins the one before."""
    marks = np.arange(start_m, end_m, step_m)
    if end_m - marks[-1] < 1e-3:
        marks = marks[:-1] if marks.size > 1 else marks
    return np.append(marks, end_m)


def _time_at(trace: RideTrace, distance_m: np.ndarray, start_m: float) -> np.ndarray:
    """Elapsed time at each distance, linear in distance between the ride's points, counted
    from `start_m`; the ends are held within `COVER_SLACK_M` of the ride's own ends."""
    times = np.interp(distance_m, trace.distance_m, trace.time_s)
    return times - float(np.interp(start_m, trace.distance_m, trace.time_s))


def _interpolated(values: np.ndarray | None, trace: RideTrace, distance_m: np.ndarray):
    return None if values is None else np.interp(distance_m, trace.distance_m, values)


def _value_at(values: np.ndarray | None, trace: RideTrace, distance_m: float) -> float | None:
    return None if values is None else float(np.interp(distance_m, trace.distance_m, values))


def _mean_power(sampled: _Sampled, cells: np.ndarray) -> float | None:
    """Time-weighted mean power over some cells: their work over their time."""
    if sampled.power_w is None or cells.size == 0:
        return None
    time_s = sampled.cell_s[cells]
    total_s = float(time_s.sum())
    return float(np.sum(sampled.power_w[cells] * time_s) / total_s) if total_s > 0 else None


def _power_sd(sampled: _Sampled) -> float | None:
    """Time-weighted standard deviation of the 100 m mean powers (W)."""
    if sampled.power_w is None:
        return None
    weights = sampled.cell_s
    mean = np.sum(sampled.power_w * weights) / np.sum(weights)
    return float(np.sqrt(np.sum(weights * (sampled.power_w - mean) ** 2) / np.sum(weights)))


def _terrain(grade: float) -> str:
    if grade >= CLIMB_GRADE:
        return "climb"
    if grade <= -CLIMB_GRADE:
        return "descent"
    return "flat"


def _reason(
    labels: tuple[str, str],
    lost_s: float,
    cells: np.ndarray,
    grid_m: np.ndarray,
    cell_grade: np.ndarray | None,
    ref_at: _Sampled,
    other_at: _Sampled,
    ref_w_j: float | None,
    other_w_j: float | None,
    tank_j: float,
    *,
    last: bool,
    km_end_m: float,
    end_m: float,
) -> str:
    """What the data show about one kilometre, in a coach's words."""
    them = f"the {labels[0]}"
    if lost_s >= EVEN_S:
        head = f"lost {lost_s:.1f} s"
    elif lost_s <= -EVEN_S:
        head = f"gained {-lost_s:.1f} s"
    else:
        head = f"level with {them}"
    clauses = []

    if other_at.w_j is not None and cells.size and math.isfinite(tank_j):
        points = np.append(cells, cells[-1] + 1)
        lowest = int(points[np.argmin(other_at.w_j[points])])
        other_low_j = float(other_at.w_j[lowest])
        ref_low_j = math.inf if ref_at.w_j is None else float(np.min(ref_at.w_j[points]))
        if other_low_j <= EMPTY_FRACTION * tank_j < ref_low_j:
            clauses.append(
                f"ran out of W' ({other_low_j / 1000:.1f} kJ left at "
                f"{grid_m[lowest] / 1000:.1f} km)"
            )

    if ref_at.power_w is not None and other_at.power_w is not None and cells.size:
        clauses.append(_power_clause(them, cells, grid_m, cell_grade, ref_at, other_at))

    if ref_w_j is not None and other_w_j is not None:
        more_j = other_w_j - ref_w_j
        if last and more_j >= W_GAP_J:
            clauses.append(f"finished with {more_j / 1000:.1f} kJ of W' unspent")
        elif not last and more_j <= -W_GAP_J:
            clauses.append(
                f"had {-more_j / 1000:.1f} kJ less W' "
                f"for {_what_follows(grid_m, cell_grade, km_end_m, end_m)}"
            )
        elif not last and more_j >= W_GAP_J:
            clauses.append(f"kept {more_j / 1000:.1f} kJ more W' than {them}")

    if not clauses and other_at.speed_mps is not None and ref_at.speed_mps is not None:
        slower = float(np.mean(ref_at.speed_mps[cells]) - np.mean(other_at.speed_mps[cells]))
        if abs(slower) * 3.6 >= 0.05:
            side = "slower" if slower > 0 else "faster"
            clauses.append(f"rode {abs(slower) * 3.6:.1f} km/h {side} than {them}")
    if not clauses:
        return head
    body = clauses[0] if len(clauses) == 1 else ", ".join(clauses[:-1]) + " and " + clauses[-1]
    return f"{head}: {body}"


def _power_clause(
    them: str,
    cells: np.ndarray,
    grid_m: np.ndarray,
    cell_grade: np.ndarray | None,
    ref_at: _Sampled,
    other_at: _Sampled,
) -> str:
    """Coasting against pedalling, else the power gap where it costs most (by terrain)."""
    ref_power = ref_at.power_w[cells]
    other_power = other_at.power_w[cells]
    coasting = cells[(other_power < COAST_W) & (ref_power >= COAST_W)]
    pedalling = cells[(other_power >= COAST_W) & (ref_power < COAST_W)]
    if _cells_m(grid_m, coasting) >= COAST_REASON_M:
        return (
            f"coasted {_cells_m(grid_m, coasting):.0f} m where {them} pedals at "
            f"{_mean_power(ref_at, coasting):.0f} W{_place(grid_m, cell_grade, coasting)}"
        )
    if _cells_m(grid_m, pedalling) >= COAST_REASON_M:
        return (
            f"pedalled at {_mean_power(other_at, pedalling):.0f} W where {them} coasts to "
            f"refill W'{_place(grid_m, cell_grade, pedalling)}"
        )
    terrains = (
        np.full(cells.size, "")
        if cell_grade is None
        else np.array([_terrain(grade) for grade in cell_grade[cells]])
    )
    best, best_weight = None, -1.0
    for terrain in dict.fromkeys(terrains.tolist()):
        group = cells[terrains == terrain]
        gap_w = _mean_power(other_at, group) - _mean_power(ref_at, group)
        weight = abs(gap_w) * float(other_at.cell_s[group].sum())
        if weight > best_weight:
            best, best_weight = (group, gap_w), weight
    group, gap_w = best
    where = _place(grid_m, cell_grade, group)
    if gap_w >= POWER_GAP_W:
        return f"went {gap_w:.0f} W above {them}{where}"
    if gap_w <= -POWER_GAP_W:
        return f"rode {-gap_w:.0f} W below {them}'s power{where}"
    return f"held {them}'s power (within {POWER_GAP_W:.0f} W)"


def _cells_m(grid_m: np.ndarray, cells: np.ndarray) -> float:
    return float(np.sum(grid_m[cells + 1] - grid_m[cells])) if cells.size else 0.0


def _place(grid_m: np.ndarray, cell_grade: np.ndarray | None, cells: np.ndarray) -> str:
    """' on the climb at 3.2 km' for the first of some cells (' at 3.2 km' without grades)."""
    at = f" at {grid_m[cells[0]] / 1000:.1f} km"
    if cell_grade is None:
        return at
    terrains = [_terrain(grade) for grade in cell_grade[cells]]
    terrain = max(set(terrains), key=terrains.count)
    return f" on the {terrain}{at}"


def _what_follows(
    grid_m: np.ndarray, cell_grade: np.ndarray | None, from_m: float, end_m: float
) -> str:
    """'the rest of the climb' when on one, 'the climb at 4.1 km' (the next), else 'the last
    1.5 km'."""
    if cell_grade is not None:
        ahead = np.flatnonzero((grid_m[:-1] >= from_m - 1e-9) & (cell_grade >= CLIMB_GRADE))
        on_a_climb = ahead.size and grid_m[ahead[0]] <= from_m + 1e-9 and ahead[0] > 0
        if on_a_climb and cell_grade[ahead[0] - 1] >= CLIMB_GRADE:
            return "the rest of the climb"
        if ahead.size:
            return f"the climb at {grid_m[ahead[0]] / 1000:.1f} km"
    return f"the last {(end_m - from_m) / 1000:.1f} km"


def _check_coverage(series: ActivitySeries, course: Course) -> None:
    """Refuse a ride whose own length is not the course's (within `COVERAGE_TOLERANCE`)."""
    if series.latitude_deg is not None and series.longitude_deg is not None:
        latitude = np.asarray(series.latitude_deg, dtype=np.float64)
        longitude = np.asarray(series.longitude_deg, dtype=np.float64)
        placed = np.isfinite(latitude) & np.isfinite(longitude)
        if placed.sum() < 2:
            raise InputError("the ride has fewer than two positions, so it cannot be mapped")
        _, step_m = geodesic_steps(latitude[placed], longitude[placed])
        ride_m = float(np.sum(step_m))
    elif series.distance_m is not None and np.isfinite(series.distance_m).sum() >= 2:
        distance = np.asarray(series.distance_m, dtype=np.float64)
        known = distance[np.isfinite(distance)]
        ride_m = float(known.max() - known[0])
    else:
        raise InputError("the ride has neither positions nor distance, so it cannot be mapped")
    course_m = course.length_m
    if ride_m < (1.0 - COVERAGE_TOLERANCE) * course_m:
        raise InputError(
            f"the ride covers {ride_m / 1000:.2f} km of the {course_m / 1000:.2f} km course: "
            "it does not ride the whole course; compare it on the part it rode"
        )
    if ride_m > (1.0 + COVERAGE_TOLERANCE) * course_m:
        raise InputError(
            f"the ride is {ride_m / 1000:.2f} km long but the course {course_m / 1000:.2f} km: "
            "trim the warm-up and cool-down, or compare on the ride's own course"
        )


def _paper_balance(
    step_s: np.ndarray, power_w: np.ndarray, physiology: Physiology, w0_j: float | None
) -> np.ndarray:
    """Eq. (10) over each recording step at its constant power: w + rate·Δt, capped at AWC.

    rate = −(P − CP) for P ≥ CP, CP − (a·P + b) below (CP − P without a recovery model).
    """
    a, b_w = recovery_coefficients(physiology)
    cp_w, awc_j = physiology.cp_w, physiology.awc_j
    rate = np.where(power_w >= cp_w, cp_w - power_w, cp_w - (a * power_w + b_w))
    w = awc_j if w0_j is None else float(w0_j)
    out = [w]
    for change_j in (rate * step_s).tolist():
        w = min(w + change_j, awc_j)
        out.append(w)
    return np.array(out)


def _recorded_speed(
    series: ActivitySeries, index: np.ndarray, distance_m: np.ndarray, time_s: np.ndarray
) -> np.ndarray | None:
    """Speed at the kept samples: the speed channel where it has values, else distance over
    moving time of the step ending there (the first step for the first point)."""
    if series.speed_mps is not None:
        speed = np.asarray(series.speed_mps, dtype=np.float64)[index]
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.diff(distance_m) / np.diff(time_s)
        speed = np.concatenate((step[:1], step))
    known = np.isfinite(speed)
    if not known.any():
        return None
    return np.interp(distance_m, distance_m[known], speed[known])


def _number(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _numbers(values: np.ndarray | None) -> list[float | None] | None:
    return None if values is None else [_number(value) for value in values.tolist()]
