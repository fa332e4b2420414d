"""One ride at points along the course (`RideTrace`), from a simulation, a pacing solution or
a recording, and the same ride on a common distance grid (`GridRide`) for the comparison."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from pacinglab.analysis.recording import OFFSET_QUANTILE, course_offset, distance_along
from pacinglab.errors import InputError
from pacinglab.io.series import PAUSE_S, ActivitySeries
from pacinglab.physics.course import Course, geodesic_steps
from pacinglab.physics.dynamics import recovery_coefficients
from pacinglab.physics.parameters import Physiology
from pacinglab.physics.simulate import SimulationResult
from pacinglab.physiology.energy import energy_rates_from_power_w
from pacinglab.solver.result import PacingSolution

COVERAGE_TOLERANCE = 0.03
"""A recorded ride whose own length differs from the course's by more than this fraction is
not a ride of the whole course (a GPS track of the same road measures within about 1 %)."""

OFF_COURSE_M = 100.0
"""A recorded ride with positions, on a course with positions, follows the course when 95 %
of its positions (`recording.OFFSET_QUANTILE`) lie within this distance of the course line (m):
a GPS fix is within about 10 m of the road, and a course drawn on a map within a road's width
of the road ridden; a parallel road, a detour or another place lies farther."""


@dataclass(frozen=True)
class RideTrace:
    """One ride at points along the course: n points, n − 1 intervals between them.

    `distance_m` (strictly increasing, from the course start) and `time_s` (elapsed, never
    decreasing) at the points; `speed_mps` and `w_j` (W' balance, Eq. 10) at the points and
    `power_w` (mean pedal power over each interval) where known, else None. `source` says where
    the trace came from (simulation, solution or recording). `notes` say what was done to the
    data, `warnings` what could not be checked.
    """

    distance_m: np.ndarray
    time_s: np.ndarray
    power_w: np.ndarray | None = None
    speed_mps: np.ndarray | None = None
    w_j: np.ndarray | None = None
    source: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)
    warnings: tuple[str, ...] = field(default_factory=tuple)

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
        return cls._at_edges(result, "simulation")

    @classmethod
    def from_solution(cls, solution: PacingSolution) -> RideTrace:
        """A pacing solution at its step edges (a stored one: `PacingSolution.from_dict`)."""
        return cls._at_edges(solution, "solution", tuple(solution.notes))

    @classmethod
    def _at_edges(
        cls, ridden: SimulationResult | PacingSolution, source: str, notes: tuple[str, ...] = ()
    ) -> RideTrace:
        """The distance, time, power, speed and W' balance that a simulated ride and a pacing
        solution both carry at their step edges."""
        return cls(
            distance_m=ridden.distance_m,
            time_s=ridden.time_s,
            power_w=ridden.power_w,
            speed_mps=ridden.speed_mps,
            w_j=ridden.w_j,
            source=source,
            notes=notes,
        )

    @classmethod
    def from_recording(
        cls,
        series: ActivitySeries,
        course: Course,
        *,
        physiology: Physiology | None = None,
        w0_j: float | None = None,
        trainer: bool = False,
    ) -> RideTrace:
        """A recorded ride of `course`, mapped onto it by distance.

        Each sample's distance along the course comes from its positions (or the device's
        distance channel without them), scaled to the course length, as in the replay of a
        recorded ride (`pacinglab.analysis.replay`). Where both the ride and the course have
        positions, a ride that does not follow the course (5 % of its positions farther than
        `OFF_COURSE_M` from the course line, `recording.course_offset`) is refused; without
        positions only the length can be matched, and `warnings` says so. A ride whose own
        length differs from the course's by more than `COVERAGE_TOLERANCE` is refused: it does
        not cover the course (or covers more, with a warm-up). Elapsed time leaves out pauses,
        recording steps longer than `PAUSE_S` (5 s, the recorder stopped); a stop with the
        recorder running counts, as it does in a race. The clock starts when the rider leaves
        the start and stops on arrival. Power over each recording step is the power recorded
        at its end (missing samples 0 W). With `physiology`, the W' balance follows the paper's
        Eq. (10) exactly for that piecewise-constant power, from `w0_j` (AWC when None), capped
        at AWC and not clipped at 0 (a negative balance means the ride held more than the
        model allows); a pause refills it at the 0 W rate, CP − b.

        `trainer`: a ride on a trainer, whose speed and distance are the trainer's virtual
        ones (no wind, no braking); it is mapped onto the course by its distance channel, and
        its positions (virtual, or none) are not checked against the course's.
        """
        notes = []
        virtual = series.distance_m is not None and np.isfinite(series.distance_m).sum() >= 2
        if trainer and virtual:
            series = dataclasses.replace(series, latitude_deg=None, longitude_deg=None)
            notes.append(
                "trainer mode: mapped onto the course by the trainer's own distance (its "
                "virtual speed); positions not used"
            )
            warnings: tuple[str, ...] = ()
        else:
            warnings = check_follows(series, course)
        check_coverage(series, course)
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
            warnings=warnings,
        )


@dataclass(frozen=True)
class GridRide:
    """A ride on a distance grid of n points: time (from `start_m`), speed and W' at the points,
    the time spent in each of the n − 1 cells, and the mean power over each cell (work over
    time); a channel the ride lacks is None."""

    time_s: np.ndarray
    cell_s: np.ndarray
    speed_mps: np.ndarray | None
    w_j: np.ndarray | None
    power_w: np.ndarray | None

    @classmethod
    def on_grid(cls, trace: RideTrace, grid_m: np.ndarray, start_m: float) -> GridRide:
        """`trace` at the points `grid_m`, its clock counted from `start_m`."""
        time_s = time_at(trace, grid_m, start_m)
        cell_s = np.diff(time_s)
        power_w = None
        if trace.power_w is not None:
            work_j = np.concatenate(([0.0], np.cumsum(trace.power_w * np.diff(trace.time_s))))
            cell_j = np.diff(np.interp(grid_m, trace.distance_m, work_j))
            with np.errstate(divide="ignore", invalid="ignore"):
                power = cell_j / cell_s
            power_w = np.where(cell_s > 0, power, 0.0)
        return cls(
            time_s=time_s,
            cell_s=cell_s,
            speed_mps=_interpolated(trace.speed_mps, trace, grid_m),
            w_j=_interpolated(trace.w_j, trace, grid_m),
            power_w=power_w,
        )


def time_at(trace: RideTrace, distance_m: np.ndarray, start_m: float) -> np.ndarray:
    """Elapsed time at each distance, linear in distance between the ride's points, counted
    from `start_m`; beyond its ends a ride holds its first or last time."""
    times = np.interp(distance_m, trace.distance_m, trace.time_s)
    return times - float(np.interp(start_m, trace.distance_m, trace.time_s))


def mean_power_w(ride: GridRide, cells: np.ndarray) -> float | None:
    """Time-weighted mean power over some cells: their work over their time."""
    if ride.power_w is None or cells.size == 0:
        return None
    time_s = ride.cell_s[cells]
    total_s = float(time_s.sum())
    return float(np.sum(ride.power_w[cells] * time_s) / total_s) if total_s > 0 else None


def _interpolated(values: np.ndarray | None, trace: RideTrace, distance_m: np.ndarray):
    return None if values is None else np.interp(distance_m, trace.distance_m, values)


def check_follows(series: ActivitySeries, course: Course) -> tuple[str, ...]:
    """Refuse a ride whose positions do not follow the course's (`OFF_COURSE_M`); without
    positions on either, the warning that only the length was matched."""
    offset = course_offset(series, course)
    if offset is None:
        missing = [
            what
            for what, latitude, longitude in (
                ("the ride", series.latitude_deg, series.longitude_deg),
                ("the course", course.latitude_deg, course.longitude_deg),
            )
            if latitude is None or longitude is None or not np.isfinite(latitude).any()
        ]
        return (
            f"{' and '.join(missing)} {'have' if len(missing) > 1 else 'has'} no positions: only "
            "the ride's length was matched to the course's, not its road; make sure it is a "
            "ride of this course",
        )
    if offset.within_m > OFF_COURSE_M:
        share = 100.0 * OFFSET_QUANTILE
        raise InputError(
            f"the ride does not follow the course: its positions lie up to "
            f"{distance_text(offset.max_m)} from the course line, {100.0 - share:.0f} % of "
            f"them more than {distance_text(offset.within_m)} (a ride of the course keeps "
            f"{share:.0f} % within {OFF_COURSE_M:.0f} m); compare a ride of this course, or "
            "import the ride as a course and compare on that"
        )
    return ()


def distance_text(distance_m: float) -> str:
    """'38 m' below 1 km, else '50.0 km' (one decimal) or '4,012 km' (whole, from 1,000 km)."""
    if distance_m < 1000.0:
        return f"{distance_m:.0f} m"
    if distance_m < 1_000_000.0:
        return f"{distance_m / 1000:.1f} km"
    return f"{distance_m / 1000:,.0f} km"


def check_coverage(series: ActivitySeries, course: Course) -> None:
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
    rate = energy_rates_from_power_w(np.ascontiguousarray(power_w, dtype=np.float64), cp_w, a, b_w)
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
