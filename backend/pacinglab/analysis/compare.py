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

import numpy as np

from pacinglab.analysis.reasons import km_reason, terrain_of
from pacinglab.analysis.traces import GridRide, RideTrace, mean_power_w, time_at
from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.text import clock_text

KM_M = 1000.0
"""The splits of the comparison (m)."""

NP_WINDOW_S = 30
"""The rolling average of normalised power (s): NP = (mean of the 30 s rolling mean⁴)^¼."""

MODES = ("road", "trainer")
"""A comparison on the road, or on a trainer (the recorded speed the trainer's virtual one)."""

GRID_M = 100.0
"""Spacing of the common grid for the plots (m), the paper's Δs (Section VII)."""

COVER_SLACK_M = 1.0
"""A ride may start or end this much short of the compared range and still cover it (m)."""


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
    `notes` say what was done to the rides' data, `warnings` what could not be checked (a ride
    without positions matched to the course by its length only), each led by the ride's label.

    The numbers of the paper's Fig. 10, each a pair (reference, other): `power_cv` the
    coefficient of variation of the 100 m mean powers (`power_sd_w` over their time-weighted
    mean), `variability_index` normalised power over average power (NP from the power on a 1 s
    clock, `NP_WINDOW_S` rolling mean, fourth-power mean; 1.0 for an even ride), and
    `w_left_j` the W' balance at the finish (Eq. 10; the optimum finishes empty, a self-paced
    ride that held back does not). `mode` is `road` or `trainer` (`MODES`).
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
    warnings: tuple[str, ...] = field(default_factory=tuple)
    power_cv: tuple[float | None, float | None] = (None, None)
    variability_index: tuple[float | None, float | None] = (None, None)
    w_left_j: tuple[float | None, float | None] = (None, None)
    mode: str = "road"

    @property
    def time_lost_per_km_s(self) -> np.ndarray:
        """Time lost in each kilometre (s)."""
        return np.array([km.time_lost_s for km in self.kms])

    @property
    def mean_time_lost_per_km_s(self) -> float:
        """The total time lost over the compared kilometres (s per km of 1000 m)."""
        return self.time_difference_s / ((self.end_m - self.start_m) / KM_M)

    def fig10_line(self) -> str:
        """The paper's Fig. 10 numbers in one line, each pair in the order of the line's
        heading, `other vs reference` (the values are kept in the order of `labels`)."""
        reference, other = self.labels

        def pair(values: tuple[float | None, float | None], spec: str) -> str:
            of_reference, of_other = (("–" if v is None else format(v, spec)) for v in values)
            return f"{of_other} vs {of_reference}"

        return (
            f"{other} vs {reference} ({self.mode}): {self.mean_time_lost_per_km_s:+.1f} s per km; "
            f"power CV {pair(self.power_cv, '.3f')}, VI {pair(self.variability_index, '.3f')}; "
            f"W' left at the finish {pair(self.w_left_j, '.0f')} J"
        )

    def summary_lines(self) -> list[str]:
        """The comparison in a few lines of text."""
        reference, other = self.labels
        lines = [
            f"{reference} {clock_text(self.reference_time_s)}, "
            f"{other} {clock_text(self.other_time_s)}: "
            f"{other} {'loses' if self.time_difference_s >= 0 else 'gains'} "
            f"{abs(self.time_difference_s):.1f} s"
        ]
        lines += [f"warning: {warning}" for warning in self.warnings]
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
            "mean_time_lost_per_km_s": self.mean_time_lost_per_km_s,
            "power_cv": [_number(value) for value in self.power_cv],
            "variability_index": [_number(value) for value in self.variability_index],
            "w_left_j": [_number(value) for value in self.w_left_j],
            "mode": self.mode,
            "grid": self.grid.to_dict(),
            "notes": list(self.notes),
            "warnings": list(self.warnings),
        }


def compare_rides(
    reference: RideTrace,
    other: RideTrace,
    *,
    labels: Sequence[str] = ("optimal", "self-paced"),
    course: Course | None = None,
    mode: str = "road",
) -> RideComparison:
    """Compare two rides of one course over the reference's range (module docstring).

    The other ride must cover the reference's range (within `COVER_SLACK_M`); both clocks are
    taken from the start of that range, and the kilometres are counted from there (a re-plan
    from 12.3 km has its marks at 13.3, 14.3, ... km). `most_lost_km` is the kilometre with the
    largest time lost, the smallest gain when the other ride is faster everywhere. With
    `course`, the grid carries the elevation and the reasons name the terrain (climb, descent
    or flat, by `reasons.CLIMB_GRADE`). `mode` (`MODES`) says whether the rides are on the
    road or on a trainer; it labels the comparison (the rides are mapped before they come here).
    """
    if mode not in MODES:
        raise InputError(f"mode {mode!r}? give one of: {', '.join(MODES)}")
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
    ref_at = GridRide.on_grid(reference, grid_m, start_m)
    other_at = GridRide.on_grid(other, grid_m, start_m)
    elevation = None if course is None else np.interp(grid_m, course.distance_m, course.elevation_m)
    cell_grade = None if elevation is None else np.diff(elevation) / np.diff(grid_m)

    ref_km_s = time_at(reference, km_m, start_m)
    other_km_s = time_at(other, km_m, start_m)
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
        ref_power = mean_power_w(ref_at, cells)
        other_power = mean_power_w(other_at, cells)
        ref_w = _value_at(reference.w_j, reference, b_m)
        other_w = _value_at(other.w_j, other, b_m)
        reason = km_reason(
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
                terrain=None if mean_grade is None else terrain_of(mean_grade),
                reason=reason,
            )
        )

    traces = tuple(zip(label_pair, (reference, other), strict=True))
    notes = [f"{label}: {note}" for label, trace in traces for note in trace.notes]
    warnings = [f"{label}: {warning}" for label, trace in traces for warning in trace.warnings]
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
        warnings=tuple(warnings),
        power_cv=(_power_cv(ref_at), _power_cv(other_at)),
        variability_index=(_variability_index(reference), _variability_index(other)),
        w_left_j=(_w_left_j(reference), _w_left_j(other)),
        mode=mode,
    )


def _power_cv(ride: GridRide) -> float | None:
    """The 100 m mean powers' time-weighted standard deviation over their mean."""
    sd = _power_sd(ride)
    if sd is None:
        return None
    mean = float(np.sum(ride.power_w * ride.cell_s) / np.sum(ride.cell_s))
    return sd / mean if mean > 0 else None


def _variability_index(trace: RideTrace) -> float | None:
    """Normalised power over average power, from the power on a 1 s clock (module constants).

    The trace's power is constant between its points; each whole second takes the power of
    the interval its middle falls in. A ride shorter than the rolling window has none.
    """
    if trace.power_w is None:
        return None
    clock = np.arange(0.5, trace.total_time_s, 1.0) + trace.time_s[0]
    if clock.size < NP_WINDOW_S:
        return None
    index = np.clip(
        np.searchsorted(trace.time_s, clock, side="right") - 1, 0, trace.power_w.size - 1
    )
    power = trace.power_w[index]
    average = float(power.mean())
    if average <= 0:
        return None
    rolling = np.convolve(power, np.full(NP_WINDOW_S, 1.0 / NP_WINDOW_S), mode="valid")
    return float(np.mean(rolling**4) ** 0.25) / average


def _w_left_j(trace: RideTrace) -> float | None:
    return None if trace.w_j is None else float(trace.w_j[-1])


def _marks(start_m: float, end_m: float, step_m: float) -> np.ndarray:
    """start, start + step, ... and the end; a last piece under 1 mm joins the one before."""
    marks = np.arange(start_m, end_m, step_m)
    if end_m - marks[-1] < 1e-3:
        marks = marks[:-1] if marks.size > 1 else marks
    return np.append(marks, end_m)


def _value_at(values: np.ndarray | None, trace: RideTrace, distance_m: float) -> float | None:
    return None if values is None else float(np.interp(distance_m, trace.distance_m, values))


def _power_sd(ride: GridRide) -> float | None:
    """Time-weighted standard deviation of the 100 m mean powers (W)."""
    if ride.power_w is None:
        return None
    weights = ride.cell_s
    mean = np.sum(ride.power_w * weights) / np.sum(weights)
    return float(np.sqrt(np.sum(weights * (ride.power_w - mean) ** 2) / np.sum(weights)))


def _number(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _numbers(values: np.ndarray | None) -> list[float | None] | None:
    return None if values is None else [_number(value) for value in values.tolist()]
