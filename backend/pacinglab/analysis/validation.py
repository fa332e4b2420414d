"""Predicted vs actual: a recorded ride's power replayed on its own course, kilometre by
kilometre, with CdA and Crr fitted on one part of the ride and checked on the other, and the
error taken apart into stops, braking, wind and mass.

**The two parts.** The ride's kilometres (along the course made from its own positions) are
split into a fit part and a check part. `alternate-km` (the default) fits on the odd
kilometres (1st, 3rd, ...) and checks on the even ones: both parts then ride the same roads, in
the same wind, at the same point of the day, so the check tests the model and not how far the
second half of a ride differs from the first (an out-and-back turns the wind round; a climb
may lie in one half only). `first-half` fits on the first half of the distance and checks on
the second, the harder test of a prediction made before the ride.

**The fit** is the virtual-elevation method (R. Chung; `pacinglab.physics.virtual_elevation`),
run on the fit part's samples only: over 60 s windows of continuous pedalling the recorded
elevation change must equal the one the energy balance of Eq. (9) explains,

    Δh = Σ (η·P·dt − ½·m_eff·(v₁² − v₀²)) / (m·g) − Crr·Σ Δs − CdA·Σ ρ·v³·dt / (2·m·g),

linear in Crr and CdA, solved by robust least squares (Crr held when the ride cannot separate
the two).

**The replay.** Each kilometre is ridden by the accurate simulator (Eq. 8-10,
`pacinglab.physics.simulate`) from the recorded speed at its start, with the recorded power as
a plan in distance (each recording step a step of the plan), calm air, the power ridden as
given. Starting each kilometre from the recorded speed keeps one kilometre's error out of the
next. The actual time of a kilometre is its recorded time with the recorder running (the
recorder's own pauses, steps over 5 s, left out, as in the ride comparison).

**The error, predicted − actual, in parts** (each in seconds of the same sign as the error it
accounts for; added in this order, so that they sum to the error with the remainder last):

- *stops*: the time spent below `STOP_SPEED_MPS` (3 km/h) with the recorder running, from the
  file. A stop has no length, so the replay (in distance) never spends it: −(time stopped).
- *braking*: where the rider coasts (power ≤ `COAST_POWER_W`) and slows by more than
  `BRAKE_MIN_MPS2` beyond what gravity, rolling and drag explain, the energy lost,

      E_brake = η·P·dt − m·g·Δh − m·g·Crr·Δs − ½·ρ·CdA·v̄³·dt − ½·m_eff·(v₁² − v₀²),

  Δh from the course's cleaned elevation (the one the simulator rides). It is put back into
  the replay as a resisting force E_brake / Δs on the course section where it happened (as
  extra rolling resistance of that section), and the kilometre ridden again: −(T_braked − T).
- *wind*: where the course has headings, one wind (speed W from direction φ) is fitted with CdA
  on the fit part's windows, the drag term becoming ½·ρ·CdA·(v + w)·|v + w|·v·dt with the
  headwind w = W·cos(φ − heading) (soft-L1 least squares in CdA, W_north, W_east, Crr held);
  the braked replay is ridden again in that wind with that CdA: −(T_braked,wind − T_braked).
  A calm fit reads the mean headwind as extra CdA; the wind fit tells the two apart only where
  the ride turns. Without headings the wind cannot be measured: the report gives the seconds
  a uniform 1 m/s headwind costs (`wind_per_mps_s`) and counts none of the error as wind.
- *mass*: the file does not hold it. Sensitivity: CdA and Crr fitted again with the mass
  ± `mass_range_kg` and the kilometres replayed, s per kg; the seconds that range spans are
  reported beside the parts, not in their sum.
- *unexplained*: the rest, the braked and windy replay against the moving time: drafting,
  changing wind, a power meter's calibration, elevation errors, the model itself.

**Trainer mode** (`Conditions.trainer`, the paper's CompuTrainer): the recorded speed is the
trainer's own virtual speed, with no wind and no brakes. The trainer's model is taken as it is
(the athlete's Crr and the trainer's resistance; nothing to fit, so every kilometre is
checked), and braking and wind are zero by definition.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from pacinglab.analysis.recording import distance_along
from pacinglab.analysis.replay import speed_channel, true_runs
from pacinglab.errors import InputError
from pacinglab.io.series import PAUSE_S, ActivitySeries
from pacinglab.physics import virtual_elevation
from pacinglab.physics.course import Course, course_section
from pacinglab.physics.parameters import GRAVITY_M_S2, Conditions, Physiology, Rider
from pacinglab.physics.simulate import PowerPlan, simulate
from pacinglab.physics.virtual_elevation import VirtualElevationFit

FIT_PARTS = ("alternate-km", "first-half")
"""Where CdA and Crr are fitted: the odd kilometres, or the first half of the distance."""

KM_M = 1000.0
STOP_SPEED_MPS = 3.0 / 3.6
"""Slower than this (3 km/h) the rider is stopped: a junction, traffic, a photo."""

COAST_POWER_W = 10.0
"""At or below this power the rider coasts (a power meter reads a few watts of noise)."""

BRAKE_MIN_MPS2 = 0.3
"""A coasting rider slowing by more than this beyond gravity, rolling and drag is braking; the
1 Hz speed and the cleaned elevation explain less than this on a steady coast."""

BRAKE_SCALES = (1.0, 0.5, 0.25)
"""Shares of a kilometre's brake energy tried in turn: where the model reaches a hairpin
slower than the rider did, the whole of the rider's braking stops it dead, so less is put
back, and the report says how much (`ValidationKm.braking_used`)."""

MASS_RANGE_KG = 5.0
"""The mass of rider and bike is known to about this (kg): a bathroom scale and a guessed
bike, bottles, clothes."""

MIN_PROGRESS_M = 0.01
"""A recording step that moves less than this adds no step to the replayed plan (m)."""

MAX_WIND_MPS = 15.0
"""A fitted wind above this (a gale) has not been told apart from CdA: not measured."""

MIN_TURNING = 0.1
"""Wind is measurable only if the fit part rides in more than one direction: 1 − R of the
headings' unit vectors (R = 1 all one way, 0 evenly round) must exceed this."""

CHECK, FIT = "check", "fit"


@dataclass(frozen=True)
class WindFit:
    """One wind over the fit part, with CdA: speed (m/s) and where it blows from (°, 0 = N)."""

    speed_mps: float
    from_deg: float
    speed_se_mps: float
    cda_m2: float
    windows: int

    def to_dict(self) -> dict[str, float | int]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class ValidationKm:
    """One kilometre (the last may be shorter): its part, actual and predicted time (s), and
    the parts of the error (s, the sign of the error they account for). `predicted_s` is None
    where the calm replay stalls; such kilometres are left out of every total. `braking_j` is
    the brake energy found in the kilometre, `braking_used` the share of it put back into the
    replay (`BRAKE_SCALES`: less where the whole of it stalls the model)."""

    number: int
    start_m: float
    end_m: float
    part: str
    actual_s: float
    stopped_s: float
    predicted_s: float | None
    braking_s: float
    wind_s: float
    braking_j: float
    braking_used: float = 1.0

    @property
    def error_s(self) -> float | None:
        return None if self.predicted_s is None else self.predicted_s - self.actual_s

    def to_dict(self) -> dict[str, object]:
        document = dataclasses.asdict(self)
        document["error_s"] = self.error_s
        return document


@dataclass(frozen=True)
class PartSummary:
    """Totals over the kilometres of one part that the replay finished."""

    part: str
    kms: int
    distance_m: float
    actual_s: float
    predicted_s: float
    stops_s: float
    braking_s: float
    wind_s: float
    mass_s_per_kg: float
    mass_range_kg: float

    @property
    def error_s(self) -> float:
        return self.predicted_s - self.actual_s

    @property
    def error_pct(self) -> float:
        return 100.0 * self.error_s / self.actual_s if self.actual_s > 0 else math.nan

    @property
    def moving_error_s(self) -> float:
        """The error with the stops taken out: predicted against the moving time (s)."""
        return self.error_s - self.stops_s

    @property
    def moving_error_pct(self) -> float:
        moving_s = self.actual_s + self.stops_s
        return 100.0 * self.moving_error_s / moving_s if moving_s > 0 else math.nan

    @property
    def unexplained_s(self) -> float:
        return self.error_s - self.stops_s - self.braking_s - self.wind_s

    @property
    def mass_s(self) -> float:
        """Seconds the assumed mass range spans (± mass_range_kg)."""
        return abs(self.mass_s_per_kg) * self.mass_range_kg

    def share_pct(self, seconds: float) -> float:
        """`seconds` as a percentage of the error."""
        return 100.0 * seconds / self.error_s if self.error_s != 0 else math.nan

    def to_dict(self) -> dict[str, object]:
        document = dataclasses.asdict(self)
        document.update(
            error_s=self.error_s,
            error_pct=self.error_pct,
            moving_error_s=self.moving_error_s,
            moving_error_pct=self.moving_error_pct,
            unexplained_s=self.unexplained_s,
            mass_s=self.mass_s,
            shares_pct={
                name: self.share_pct(getattr(self, f"{name}_s"))
                for name in ("stops", "braking", "wind", "unexplained", "mass")
            },
        )
        return document


@dataclass(frozen=True)
class ValidationReport:
    """Predicted vs actual per km and per part, and where the error comes from (module
    docstring). `wind` is None where the wind could not be measured; `wind_per_mps_s` is then
    what a uniform 1 m/s headwind costs over the check part (s)."""

    mode: str
    fit_on: str | None
    mass_kg: float
    cda_m2: float
    crr: float
    fit: VirtualElevationFit | None
    wind: WindFit | None
    wind_per_mps_s: float | None
    kms: tuple[ValidationKm, ...]
    check: PartSummary
    fitted: PartSummary | None
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, object]:
        return {
            "mode": self.mode,
            "fit_on": self.fit_on,
            "mass_kg": self.mass_kg,
            "cda_m2": self.cda_m2,
            "crr": self.crr,
            "fit": None if self.fit is None else self.fit.to_dict(),
            "wind": None if self.wind is None else self.wind.to_dict(),
            "wind_per_mps_s": self.wind_per_mps_s,
            "check": self.check.to_dict(),
            "fit_part": None if self.fitted is None else self.fitted.to_dict(),
            "kms": [km.to_dict() for km in self.kms],
            "stalled_kms": sum(km.predicted_s is None for km in self.kms),
            "notes": list(self.notes),
        }


def validate_ride(
    series: ActivitySeries,
    course: Course,
    rider: Rider,
    physiology: Physiology,
    *,
    conditions: Conditions = Conditions(),
    fit_on: str = "alternate-km",
    mass_range_kg: float = MASS_RANGE_KG,
    fit_cda_crr: bool = True,
) -> ValidationReport:
    """Fit on one part, replay per km, take the error apart (module docstring).

    `course` is the ride's own course (`pacinglab.io.courses.read_course` of the ride file);
    `rider` gives the mass and, in trainer mode or with `fit_cda_crr` False (CdA and Crr
    known, e.g. from a track session), CdA and Crr; every km is then checked. The conditions'
    wind is not used: the replay is calm, and the wind is what the report measures.
    """
    if fit_on not in FIT_PARTS:
        raise InputError(f"fit on {fit_on!r}? give one of: {', '.join(FIT_PARTS)}")
    if not (math.isfinite(mass_range_kg) and 0 < mass_range_kg < rider.total_mass_kg / 2):
        raise InputError(
            f"a mass range of ±{mass_range_kg} kg? give a positive number of kg below half "
            f"the mass ({rider.total_mass_kg:g} kg)"
        )
    if series.power_w is None or not np.any(np.nan_to_num(series.power_w) > 0):
        raise InputError("the ride has no power, so there is nothing to replay")
    trainer = conditions.trainer
    calm = Conditions(trainer=trainer, trainer_resistance_n=conditions.trainer_resistance_n)
    ride = _Ride.of(series, course)
    fitting = fit_cda_crr and not trainer
    part = _parts(ride, course.length_m, fit_on if fitting else None)
    notes: list[str] = []
    if conditions.wind_speed_mps or conditions.headwind_mps:
        notes.append("the wind given is not used: the replay is calm, and the wind is measured")

    fit, wind = None, None
    if not trainer and series.altitude_m is None:
        raise InputError("the ride has no elevation channel, so its error cannot be taken apart")
    if fitting:
        if series.altitude_m is None:
            raise InputError("the ride has no elevation channel, so CdA and Crr cannot be fitted")
        fit = _fit(series, part, rider)
        rider = dataclasses.replace(rider, cda_m2=fit.cda_m2, crr=fit.crr)
    elif trainer:
        notes.append(
            "trainer mode: the trainer's own model (no drag, no push downhill, its constant "
            "resistance) with the athlete's Crr; nothing fitted, every km checked; no wind, "
            "no brakes"
        )

    braking_j = np.zeros(ride.dt.size) if trainer else _braking_j(ride, course, rider)
    braked = {
        scale: _braked_course(course, rider, ride, scale * braking_j) for scale in BRAKE_SCALES
    }
    if not trainer and course.heading_deg is not None:
        wind, why = _fit_wind(series, ride, course, part, rider)
        if wind is None:
            notes.append(f"wind not measured: {why}")
    elif not trainer:
        notes.append("wind not measured: the ride has no positions, so no headings")

    kms = []
    for number, (first, last) in enumerate(_km_spans(ride), start=1):
        km_part = part[first]
        start_m, end_m = float(ride.along_m[first]), float(ride.along_m[last + 1])
        moving = ~ride.paused[first : last + 1]
        actual = float(ride.dt[first : last + 1][moving].sum())
        stopped = float(
            ride.dt[first : last + 1][
                moving & (ride.speed[first : last + 1] < STOP_SPEED_MPS)
            ].sum()
        )
        predicted = _replay_km(ride, course, rider, physiology, calm, first, last)
        braking_s = wind_s = used = 0.0
        if predicted is not None and not trainer:
            for scale in BRAKE_SCALES if braking_j[first : last + 1].any() else (1.0,):
                with_brakes = _replay_km(ride, braked[scale], rider, physiology, calm, first, last)
                if with_brakes is not None:
                    braking_s, used = predicted - with_brakes, scale
                    break
            if used and wind is not None:
                windy = dataclasses.replace(
                    calm, wind_speed_mps=wind.speed_mps, wind_from_deg=wind.from_deg
                )
                windy_rider = dataclasses.replace(rider, cda_m2=wind.cda_m2)
                with_wind = _replay_km(
                    ride, braked[used], windy_rider, physiology, windy, first, last
                )
                if with_wind is not None:
                    wind_s = with_brakes - with_wind
        kms.append(
            ValidationKm(
                number=number,
                start_m=start_m,
                end_m=end_m,
                part=str(km_part),
                actual_s=actual,
                stopped_s=stopped,
                predicted_s=predicted,
                braking_s=braking_s,
                wind_s=wind_s,
                braking_j=float(braking_j[first : last + 1].sum()),
                braking_used=used,
            )
        )
    reduced = [km for km in kms if km.predicted_s is not None and km.braking_used < 1.0
               and km.braking_j > 0]  # fmt: skip
    if reduced:
        notes.append(
            f"in {len(reduced)} km the whole of the brake energy found stalls the model (it "
            "reaches the corner slower than the rider did): part of it, or none, was put back, "
            "so braking is underestimated there"
        )
    stalled = sum(km.predicted_s is None for km in kms)
    if stalled:
        notes.append(
            f"the replay stalls in {stalled} of {len(kms)} km (the recorded power, or a dropout of "
            "it, cannot hold the speed on a climb at this mass): they are left out of the totals"
        )
    if not any(km.part == CHECK and km.predicted_s is not None for km in kms):
        raise InputError(
            "no kilometre of the check part could be replayed: the model stalls in all of them; "
            "check the athlete's mass and the ride's power"
        )

    sensitivity = {}
    for sign in (-1.0, 1.0):
        heavier = dataclasses.replace(
            rider, total_mass_kg=rider.total_mass_kg + sign * mass_range_kg
        )
        if fitting:
            refit = _fit(series, part, heavier)
            heavier = dataclasses.replace(heavier, cda_m2=refit.cda_m2, crr=refit.crr)
        sensitivity[sign] = [
            None
            if km.predicted_s is None
            else _replay_km(ride, course, heavier, physiology, calm, *_span_of(ride, km))
            for km in kms
        ]
    wind_per_mps_s = None
    if wind is None and not trainer:
        headwind = dataclasses.replace(calm, headwind_mps=1.0)
        wind_per_mps_s = 0.0
        for km in kms:
            if km.part == CHECK and km.predicted_s is not None:
                ridden = _replay_km(ride, course, rider, physiology, headwind, *_span_of(ride, km))
                wind_per_mps_s += math.nan if ridden is None else ridden - km.predicted_s

    summaries = {
        name: _summary(name, kms, sensitivity, mass_range_kg)
        for name in (CHECK, FIT)
        if any(km.part == name for km in kms)
    }
    return ValidationReport(
        mode="trainer" if trainer else "road",
        fit_on=fit_on if fitting else None,
        mass_kg=rider.total_mass_kg,
        cda_m2=rider.cda_m2,
        crr=rider.crr,
        fit=fit,
        wind=wind,
        wind_per_mps_s=wind_per_mps_s,
        kms=tuple(kms),
        check=summaries[CHECK],
        fitted=summaries.get(FIT),
        notes=tuple(notes),
    )


@dataclass(frozen=True)
class _Ride:
    """The recording on its course: per sample the distance along it and the speed channel;
    per recording step its length in time, progress, ground speed, power, pause flag and the
    course section its middle lies in."""

    time_s: np.ndarray
    along_m: np.ndarray
    sample_speed: np.ndarray
    dt: np.ndarray
    progress: np.ndarray
    speed: np.ndarray
    power: np.ndarray
    paused: np.ndarray
    section: np.ndarray

    @classmethod
    def of(cls, series: ActivitySeries, course: Course) -> _Ride:
        along = float(course.distance_m[0]) + distance_along(series, course.length_m)
        time_s = np.asarray(series.time_s, dtype=float)
        dt = np.diff(time_s)
        progress = np.diff(along)
        with np.errstate(divide="ignore", invalid="ignore"):
            speed = np.where(dt > 0, progress / dt, 0.0)
        paused = dt > PAUSE_S
        power = np.maximum(np.nan_to_num(np.asarray(series.power_w[1:], dtype=float)), 0.0)
        try:
            sample_speed = np.asarray(speed_channel(series), dtype=float)
        except InputError:
            sample_speed = np.full(time_s.size, np.nan)
        ground = np.concatenate((speed[:1], speed))
        sample_speed = np.where(np.isfinite(sample_speed), sample_speed, ground)
        middle = 0.5 * (along[:-1] + along[1:])
        section = np.clip(np.searchsorted(course.distance_m, middle) - 1, 0, course.points - 2)
        return cls(time_s, along, sample_speed, dt, progress, speed, power, paused, section)


def _parts(ride: _Ride, length_m: float, fit_on: str | None) -> np.ndarray:
    """Each recording step's part: `fit` or `check` (all `check` with nothing to fit)."""
    middle = 0.5 * (ride.along_m[:-1] + ride.along_m[1:]) - ride.along_m[0]
    if fit_on is None:
        return np.full(middle.size, CHECK)
    in_fit = middle < 0.5 * length_m if fit_on == "first-half" else _km_index(ride) % 2 == 0
    return np.where(in_fit, FIT, CHECK)


def _km_index(ride: _Ride) -> np.ndarray:
    """Each recording step's kilometre (0-based), by the distance at its middle."""
    middle = 0.5 * (ride.along_m[:-1] + ride.along_m[1:]) - ride.along_m[0]
    last = max((math.ceil((ride.along_m[-1] - ride.along_m[0]) / KM_M)) - 1, 0)
    return np.minimum((middle // KM_M).astype(int), last)


def _km_spans(ride: _Ride) -> list[tuple[int, int]]:
    """(first, last) recording step of each kilometre that has any."""
    index = _km_index(ride)
    spans = []
    for km in np.unique(index):
        steps = np.flatnonzero(index == km)
        spans.append((int(steps[0]), int(steps[-1])))
    return spans


def _span_of(ride: _Ride, km: ValidationKm) -> tuple[int, int]:
    return _km_spans(ride)[km.number - 1]


def _fit(series: ActivitySeries, part: np.ndarray, rider: Rider) -> VirtualElevationFit:
    """The virtual-elevation fit on the fit part's recording steps only: the others' power is
    masked (NaN), which leaves them out of every window."""
    power = np.asarray(series.power_w, dtype=float).copy()
    power[1:][part != FIT] = np.nan
    try:
        return virtual_elevation.fit_cda_crr(
            series.time_s, power, speed_channel(series), series.altitude_m, rider
        )
    except InputError as error:
        raise InputError(f"the fit part of the ride: {error}") from None


def _replay_km(
    ride: _Ride,
    course: Course,
    rider: Rider,
    physiology: Physiology,
    conditions: Conditions,
    first: int,
    last: int,
) -> float | None:
    """The simulator's time over recording steps first..last (s), None if it stalls.

    The steps are ridden in runs between stops (steps slower than `STOP_SPEED_MPS` or paused),
    each from the recorded speed at its start: the model cannot know that the rider will stop,
    and a stop's time is the stops' part of the error, not the model's. A run after a stop
    starts at the speed of its first step (the recorded speed at its start is the stop's)."""
    moving = ~ride.paused[first : last + 1] & (ride.speed[first : last + 1] >= STOP_SPEED_MPS)
    total_s = 0.0
    for run_first, run_last in true_runs(moving):
        start = first + run_first
        v0 = ride.sample_speed[start] if run_first == 0 else ride.speed[start]
        ridden = _ride_steps(
            ride, course, rider, physiology, conditions, start, first + run_last, float(v0)
        )
        if ridden is None:
            return None
        total_s += ridden
    return total_s


def _ride_steps(
    ride: _Ride,
    course: Course,
    rider: Rider,
    physiology: Physiology,
    conditions: Conditions,
    first: int,
    last: int,
    v0_mps: float,
) -> float | None:
    """The simulator's time over consecutive moving steps first..last from `v0_mps` (at least
    1 m/s, a rolling start) (s), None if it stalls."""
    steps = np.arange(first, last + 1)
    kept = steps[ride.progress[steps] > MIN_PROGRESS_M]
    start_m, end_m = float(ride.along_m[first]), float(ride.along_m[last + 1])
    if kept.size == 0 or end_m - start_m <= MIN_PROGRESS_M:
        return 0.0
    edges = np.concatenate(([start_m], ride.along_m[kept + 1])) - start_m
    edges[-1] = end_m - start_m
    result = simulate(
        course_section(course, start_m, end_m),
        rider,
        physiology,
        PowerPlan(distance_m=edges, power_w=ride.power[kept]),
        conditions=conditions,
        v0_mps=max(v0_mps, 1.0),
        enforce_power_limit=False,
    )
    return None if result.stalled_at_m is not None else float(result.total_time_s)


def _braking_j(ride: _Ride, course: Course, rider: Rider) -> np.ndarray:
    """Energy taken by the brakes over each recording step (J, ≥ 0; module docstring)."""
    m, g = rider.total_mass_kg, GRAVITY_M_S2
    v0, v1 = ride.sample_speed[:-1], ride.sample_speed[1:]
    v_mean = 0.5 * (v0 + v1)
    rise = np.diff(np.interp(ride.along_m, course.distance_m, course.elevation_m))
    distance = np.maximum(ride.progress, 0.0)
    residual = (
        rider.drivetrain_efficiency * ride.power * ride.dt
        - m * g * rise
        - m * g * rider.crr * distance
        - 0.5 * rider.air_density_kg_m3 * rider.cda_m2 * v_mean**3 * ride.dt
        - 0.5 * rider.effective_mass_kg * (v1**2 - v0**2)
    )
    braking = (
        ~ride.paused
        & (ride.dt <= virtual_elevation.MAX_INTERVAL_S)
        & (ride.power <= COAST_POWER_W)
        & (v0 >= STOP_SPEED_MPS)
        & (v1 < v0)
        & (distance > MIN_PROGRESS_M)
        & (residual > rider.effective_mass_kg * BRAKE_MIN_MPS2 * distance)
    )
    return np.where(braking, residual, 0.0)


def _braked_course(course: Course, rider: Rider, ride: _Ride, braking_j: np.ndarray) -> Course:
    """The course with each section's brake energy as extra rolling resistance there:
    Crr + E_brake / (Δs·m·g·cos θ)."""
    energy = np.bincount(ride.section, weights=braking_j, minlength=course.points - 1)
    cos_theta = np.cos(np.arctan(course.grade))
    base = np.full(course.points - 1, rider.crr) if course.crr is None else course.crr
    extra = energy / (np.diff(course.distance_m) * rider.total_mass_kg * GRAVITY_M_S2 * cos_theta)
    return dataclasses.replace(course, crr=base + extra)


def _fit_wind(
    series: ActivitySeries, ride: _Ride, course: Course, part: np.ndarray, rider: Rider
) -> tuple[WindFit | None, str]:
    """One wind and CdA fitted on the fit part's windows (Crr held), or None and why not."""
    m, g = rider.total_mass_kg, GRAVITY_M_S2
    altitude = np.asarray(series.altitude_m, dtype=float)
    speed = np.asarray(speed_channel(series), dtype=float)
    time_s = np.asarray(series.time_s, dtype=float)
    power = np.asarray(series.power_w, dtype=float)[1:]
    dt = np.diff(time_s)
    v0, v1 = speed[:-1], speed[1:]
    usable = (
        (part == FIT)
        & (dt > 0)
        & (dt <= virtual_elevation.MAX_INTERVAL_S)
        & (np.nan_to_num(power) > 0)
        & np.isfinite(v0)
        & np.isfinite(v1)
        & (np.minimum(v0, v1) >= virtual_elevation.MIN_SPEED_MPS)
        & np.isfinite(altitude[:-1])
        & np.isfinite(altitude[1:])
    )
    v_mean = 0.5 * (v0 + v1)
    explained = (
        rider.drivetrain_efficiency * np.nan_to_num(power) * dt
        - 0.5 * rider.effective_mass_kg * (np.nan_to_num(v1) ** 2 - np.nan_to_num(v0) ** 2)
    ) / (m * g)
    y_step = np.diff(altitude) - explained + rider.crr * v_mean * dt
    heading = np.radians(np.asarray(course.heading_deg, dtype=float)[ride.section])
    windows = virtual_elevation.pedalling_windows(usable)
    if len(windows) < 6:
        return None, f"{len(windows)} windows of pedalling in the fit part; the wind needs 6"
    turning = 1.0 - float(np.hypot(np.cos(heading[usable]).mean(), np.sin(heading[usable]).mean()))
    if turning < MIN_TURNING:
        return None, "the fit part rides in one direction, so wind and CdA cannot be told apart"
    y = np.array([np.nansum(y_step[w]) for w in windows])
    scale = rider.air_density_kg_m3 / (2.0 * m * g)

    def residual(x: np.ndarray) -> np.ndarray:
        cda, north, east = x
        out = np.empty(len(windows))
        for i, w in enumerate(windows):
            air = v_mean[w] + north * np.cos(heading[w]) + east * np.sin(heading[w])
            out[i] = -cda * scale * np.sum(air * np.abs(air) * v_mean[w] * dt[w]) - y[i]
        return out

    spread = 1.4826 * float(np.median(np.abs(y - np.median(y))))
    found = least_squares(
        residual, np.array([rider.cda_m2, 0.0, 0.0]), loss="soft_l1", f_scale=max(spread, 0.1)
    )
    cda, north, east = found.x
    speed_mps = float(np.hypot(north, east))
    jac = found.jac
    dof = max(len(windows) - 3, 1)
    covariance = float(found.fun @ found.fun) / dof * np.linalg.pinv(jac.T @ jac)
    if speed_mps > 0:
        gradient = np.array([0.0, north, east]) / speed_mps
        speed_se = float(np.sqrt(max(gradient @ covariance @ gradient, 0.0)))
    else:
        speed_se = math.inf
    if not (0.1 <= cda <= 1.0) or speed_mps > MAX_WIND_MPS:
        return None, (
            f"the fit gives CdA {cda:.2f} m² in a {speed_mps:.1f} m/s wind, which is not a "
            "wind told apart from CdA"
        )
    from_deg = float(np.degrees(np.arctan2(east, north)) % 360.0)
    return WindFit(speed_mps, from_deg, speed_se, float(cda), len(windows)), ""


def _summary(
    name: str,
    kms: list[ValidationKm],
    sensitivity: dict[float, list[float | None]],
    mass_range_kg: float,
) -> PartSummary:
    chosen = [i for i, km in enumerate(kms) if km.part == name and km.predicted_s is not None]
    heavier = [sensitivity[1.0][i] for i in chosen]
    lighter = [sensitivity[-1.0][i] for i in chosen]
    pairs = zip(heavier, lighter, strict=True)
    both = [(up, down) for up, down in pairs if up is not None and down is not None]
    per_kg = sum(up - down for up, down in both) / (2.0 * mass_range_kg) if both else math.nan
    return PartSummary(
        part=name,
        kms=len(chosen),
        distance_m=sum(kms[i].end_m - kms[i].start_m for i in chosen),
        actual_s=sum(kms[i].actual_s for i in chosen),
        predicted_s=sum(kms[i].predicted_s for i in chosen),
        stops_s=-sum(kms[i].stopped_s for i in chosen),
        braking_s=sum(kms[i].braking_s for i in chosen),
        wind_s=sum(kms[i].wind_s for i in chosen),
        mass_s_per_kg=per_kg,
        mass_range_kg=mass_range_kg,
    )
