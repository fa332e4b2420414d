"""Replay a recorded ride: the rider's own power, on the course of the ride's own positions.

The recorded power becomes a plan in distance (each recording interval a step, the power
recorded at its end), the accurate simulator rides it from the recorded start speed, and the
predicted time is compared with the actual moving time. A close match says the athlete's CdA
and Crr describe the ride; a gap says how far they are off. `fit_cda_crr` first fits both to
the ride by the virtual-elevation method (`pacinglab.physics.virtual_elevation`), then replays.

What the replay cannot know, and so counts against the prediction: braking (the model rides
every descent and corner at the speed the power gives), wind (taken as calm), drafting, and
time stopped (the moving time leaves out intervals without progress). With `speed_limits`
(`pacinglab.physics.descents.speed_limits` of the ride's course) the model brakes for the
corners of the ride's own positions and stops pushing at the spin-out speed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from pacinglab.analysis.recording import carried_forward, distance_along
from pacinglab.errors import InputError
from pacinglab.io.series import PAUSE_S, ActivitySeries
from pacinglab.physics import virtual_elevation
from pacinglab.physics.course import Course, course_section
from pacinglab.physics.descents import SpeedLimits
from pacinglab.physics.dynamics import recovery_coefficients
from pacinglab.physics.parameters import Conditions, Physiology, Rider
from pacinglab.physics.simulate import PowerPlan, simulate
from pacinglab.physics.virtual_elevation import VirtualElevationFit
from pacinglab.physiology.energy import energy_rate_from_power_w
from pacinglab.text import clock_text

STOP_SPEED_MPS = 1.0
"""Slower than this (m/s) the rider is stopping or stopped (traffic, a junction)."""

MIN_STRETCH_S = 30.0
"""Shorter stretches between stops are not compared (s)."""


@dataclass(frozen=True)
class ReplayStretch:
    """One stretch of riding between stops: where, and how long it took and would take."""

    start_m: float
    end_m: float
    actual_s: float
    predicted_s: float | None  # None: the model stalls in it


@dataclass(frozen=True)
class ReplayReport:
    """Predicted vs actual time of a recorded ride, stretch by stretch between its stops.

    Each stretch starts from the recorded speed where it starts, because a real stop (a
    junction, traffic) is something the rider did and the model cannot predict. Stretches in
    which the model stalls are left out of both totals, and counted.
    """

    actual_moving_time_s: float
    actual_elapsed_s: float
    predicted_time_s: float
    compared_distance_m: float
    cda_m2: float
    crr: float
    stretches: tuple[ReplayStretch, ...]
    fit: VirtualElevationFit | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def difference_s(self) -> float:
        """Predicted minus actual moving time (s): positive when the model is slower."""
        return self.predicted_time_s - self.actual_moving_time_s

    @property
    def stalled(self) -> int:
        return sum(stretch.predicted_s is None for stretch in self.stretches)

    def to_dict(self) -> dict:
        return {
            "actual_moving_time_s": self.actual_moving_time_s,
            "actual_elapsed_s": self.actual_elapsed_s,
            "predicted_time_s": self.predicted_time_s,
            "difference_s": self.difference_s,
            "difference_pct": 100.0 * self.difference_s / self.actual_moving_time_s,
            "compared_distance_m": self.compared_distance_m,
            "cda_m2": self.cda_m2,
            "crr": self.crr,
            "stretches": [dataclasses.asdict(stretch) for stretch in self.stretches],
            "stalled_stretches": self.stalled,
            "fit": None if self.fit is None else self.fit.to_dict(),
            "notes": list(self.notes),
        }

    def summary_lines(self) -> list[str]:
        lines = []
        if self.fit is not None:
            fit = self.fit
            lines.append(
                f"fitted ({fit.method}) CdA {fit.cda_m2:.3f} ± {fit.cda_se_m2:.3f} m², Crr "
                f"{fit.crr:.4f} ± {fit.crr_se:.4f} (virtual elevation: {fit.windows} windows, "
                f"RMS error {fit.rms_elevation_error_m:.1f} m)"
            )
            lines += [f"warning: {w}" for w in fit.warnings]
        lines.append(f"CdA {self.cda_m2:.3f} m², Crr {self.crr:.4f}")
        compared = len(self.stretches) - self.stalled
        lines.append(
            f"{compared} stretches between stops, {self.compared_distance_m / 1000:.1f} km compared"
        )
        lines.append(f"actual moving time  {clock_text(self.actual_moving_time_s)}")
        lines.append(
            f"predicted time      {clock_text(self.predicted_time_s)} ({self.difference_s:+.0f} s, "
            f"{100 * self.difference_s / self.actual_moving_time_s:+.1f} %)"
        )
        lines += [f"note: {n}" for n in self.notes]
        return lines


def replay_ride(
    series: ActivitySeries,
    course: Course,
    rider: Rider,
    physiology: Physiology,
    *,
    conditions: Conditions = Conditions(),
    fit_cda_crr: bool = False,
    speed_limits: SpeedLimits | None = None,
) -> ReplayReport:
    """Ride the recorded power on the ride's course and compare the times (module docstring);
    `speed_limits` (on `course`'s distance) caps the model's speed in the corners."""
    if series.power_w is None:
        raise InputError("the ride has no power, so there is nothing to replay")
    along_m = distance_along(series, course.length_m)
    dt = np.diff(series.time_s)
    progress = np.diff(along_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(dt > 0, progress / dt, 0.0)
    moving = (dt <= PAUSE_S) & (speed >= STOP_SPEED_MPS)
    power = np.nan_to_num(series.power_w[1:], nan=0.0)

    fit = None
    if fit_cda_crr:
        if series.altitude_m is None:
            raise InputError("the ride has no elevation channel, so CdA and Crr cannot be fitted")
        fit = virtual_elevation.fit_cda_crr(
            series.time_s, series.power_w, speed_channel(series), series.altitude_m, rider
        )
        rider = dataclasses.replace(rider, cda_m2=fit.cda_m2, crr=fit.crr)

    a, b = recovery_coefficients(physiology)
    refill_w = max(energy_rate_from_power_w(0.0, physiology.cp_w, a, b), 0.0) * (a > 0)
    stretches, notes = [], []
    w_j, last_end_s, limited = physiology.awc_j, 0.0, 0
    for first, last in true_runs(moving):
        if series.time_s[last + 1] - series.time_s[first] < MIN_STRETCH_S:
            continue
        start_m, end_m = float(along_m[first]), float(along_m[last + 1])
        # the tank refills at CP − b while stopped (Eq. 10 at 0 W), up to AWC
        stop_s = float(series.time_s[first] - last_end_s)
        w_j = min(physiology.awc_j, w_j + refill_w * stop_s)
        edges = np.append(along_m[first : last + 1], end_m) - start_m
        plan = PowerPlan(distance_m=edges, power_w=power[first : last + 1])
        result = simulate(
            course_section(course, start_m, end_m),
            rider,
            physiology,
            plan,
            conditions=conditions,
            v0_mps=max(float(speed[first]), STOP_SPEED_MPS),
            w0_j=float(np.clip(w_j, 0.0, physiology.awc_j)),
            enforce_power_limit=False,
            speed_limits=None
            if speed_limits is None
            else dataclasses.replace(speed_limits, distance_m=speed_limits.distance_m - start_m),
        )
        limited += len(result.violations)
        predicted = None if result.stalled_at_m is not None else float(result.total_time_s)
        actual = float(series.time_s[last + 1] - series.time_s[first])
        stretches.append(ReplayStretch(start_m, end_m, actual, predicted))
        w_j, last_end_s = float(result.w_j[-1]), float(series.time_s[last + 1])
    compared = [s for s in stretches if s.predicted_s is not None]
    if not compared:
        raise InputError(
            "no stretch of the ride between stops could be replayed: the model stalls in all of "
            "them; check the athlete's mass and the ride's power"
        )
    if len(compared) < len(stretches):
        notes.append(
            f"the model stalls in {len(stretches) - len(compared)} of {len(stretches)} stretches "
            "(the recorded power cannot hold its speed on a climb); they are left out"
        )
    if limited:
        notes.append(
            f"the recorded power exceeds the athlete's power limit (Eq. 5) in {limited} places: "
            "the calibration may underrate the athlete"
        )
    if speed_limits is None or not speed_limits.capped:
        notes.append("braking and wind are not modelled: descents and corners come out faster")
    else:
        notes.append(
            f"corners are braked for at {speed_limits.lateral_accel_mps2:g} m/s² of grip; wind "
            "is not modelled"
        )
    return ReplayReport(
        actual_moving_time_s=sum(s.actual_s for s in compared),
        actual_elapsed_s=float(series.duration_s),
        predicted_time_s=sum(s.predicted_s for s in compared),
        compared_distance_m=sum(s.end_m - s.start_m for s in compared),
        cda_m2=rider.cda_m2,
        crr=rider.crr,
        stretches=tuple(stretches),
        fit=fit,
        notes=tuple(notes),
    )


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True values."""
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    changes = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b) - 1) for a, b in zip(changes[::2], changes[1::2], strict=True)]


def speed_channel(series: ActivitySeries) -> np.ndarray:
    """The speed channel, or speed from the distance channel where there is none."""
    if series.speed_mps is not None and np.isfinite(series.speed_mps).any():
        return series.speed_mps
    if series.distance_m is None:
        raise InputError(
            "the ride has no speed or distance channel, so CdA and Crr cannot be fitted"
        )
    return np.gradient(carried_forward(series.distance_m), series.time_s)
