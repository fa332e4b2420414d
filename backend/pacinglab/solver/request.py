"""One solve request for every caller: the course, the athlete, the day's conditions, the grid
and the start state, validated once.

`pacinglab solve` (its flags) and `POST /api/v1/solves` (its `options`) build the same
`SolveRequest` with the same names (`OPTION_NAMES`), so the same request means the same
problem everywhere, and `validate()` refuses a bad one before any work starts, naming the
field, its value, its range and unit (`pacinglab.ranges.RANGES`, the one table of ranges).

The options, in the user's words:

* the day: `temperature_c` (air density from it and the course's mean altitude, ISA,
  `air_density_kg_m3`; None: the athlete file's density), `wind_speed_mps`, `wind_from_deg`,
  `trainer` and `trainer_resistance_n` (`Conditions`);
* the rider on the day: `max_power_w` (an absolute cap on the power limit of Eq. 5),
  `wheel_inertia_kg_m2` (I/r² added to the mass that accelerates, Eq. 9);
* the grid: `preset` (one of the solver's `PRESETS`) and its overrides `step_m`, `v_nodes`,
  `w_nodes`, `u_nodes`;
* the start: `v0_mps` (1 m/s, a rolling start, unless given; 0.1 m/s is the paper's standing
  start), `w0_j` (None: the athlete's AWC, a full tank), `from_distance_m` (a re-plan from that
  point of the course) and `elapsed_s` (the time already ridden to it, so that a re-plan's clock
  can read from the course start; the solution itself stays relative to the re-plan's start);
* the plan's constraints (`pacinglab.solver.solve.solve`): `reserve_j` (finish with at least
  this W' balance, 0 up to the athlete's AWC), `max_avg_power_w` (the fastest plan whose
  average power is at most this) or `target_time_s` (the plan with the least work that
  finishes within this; not with `max_avg_power_w`);
* what the solution carries besides the plan: `insights` (the marginal values of W' and of
  power along the course, `pacinglab.solver.insights`; false unless asked for).
* the finish band's rider uncertainties (`pacinglab.solver.uncertainty`): `cda_sd_pct`
  (default 3), `mass_sd_kg` (1) and `crr_sd_pct` (10), one standard deviation each;
* the road's speed limits (`pacinglab.physics.descents`): `lateral_accel_mps2`, the grip of a
  corner (the documented `DEFAULT_LATERAL_ACCEL_MPS2`, on for courses with positions; None,
  JSON null, turns the corner caps off: the one option whose None is not the default), and
  `spin_out_mps`, the speed above which pedalling adds no propulsion (off unless given).

An option given that changes nothing on the course with the other options (a corner grip on a
course without positions, a wind on a trainer, …) is named in the solution's notes
(`ineffective_option_notes`).

`solve()` returns the `PacingSolution` with its provenance: the course's identity (id, name,
length and a SHA-256 fingerprint of its profile), the athlete profile, the options as
validated and the solver's version, so that `SolveRequest.from_provenance` can solve it again.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from pacinglab import __version__
from pacinglab.athlete_profile import AthleteProfile, parse_athlete, physiology_of, rider_of
from pacinglab.errors import FieldError, InputError
from pacinglab.physics.course import Course, check_course_bounds
from pacinglab.physics.parameters import (
    DEFAULT_LATERAL_ACCEL_MPS2,
    TRAINER_RESISTANCE_N,
    Conditions,
    Physiology,
    Rider,
)
from pacinglab.ranges import (
    NODE_OPTIONS,
    RANGES,
    check_field,
    check_nodes,
    check_preset,
    check_reserve,
    check_start_energy,
    check_start_point,
    check_start_speed,
)
from pacinglab.solver.problem import PacingProblem, RiderState
from pacinglab.solver.result import PacingSolution

if TYPE_CHECKING:
    from pacinglab.physics.descents import SpeedLimits

from pacinglab.solver.uncertainty import (
    DEFAULT_CDA_SD_PCT,
    DEFAULT_CRR_SD_PCT,
    DEFAULT_MASS_SD_KG,
    Uncertainties,
    uncertainties_of,
)

SOLVER_VERSION = __version__
"""The version recorded in every solution's provenance: the package's."""

MAX_AVERAGE_SPEED_MPS = RANGES["v0_mps"][1]
"""A re-plan whose `elapsed_s` means a faster average than this over the distance ridden is a
unit slip (minutes for seconds)."""

GRID_OPTIONS = ("step_m", "v_nodes", "w_nodes", "u_nodes")


@dataclass(frozen=True, eq=False)
class SolveRequest:
    """What to solve: a course, an athlete (their validated profile) and the options.

    Build it with `from_options` (unknown option names refused) and check it with `validate()`;
    `rider`, `physiology`, `conditions` and `grid_overrides()` are the solver's inputs.
    `course_id` names the stored course when there is one (the API's), for the provenance.
    """

    course: Course
    athlete: AthleteProfile
    temperature_c: float | None = None
    wind_speed_mps: float = 0.0
    wind_from_deg: float = 0.0
    max_power_w: float | None = None
    wheel_inertia_kg_m2: float = 0.0
    trainer: bool = False
    trainer_resistance_n: float = TRAINER_RESISTANCE_N
    preset: str = "default"
    step_m: float | None = None
    v_nodes: int | None = None
    w_nodes: int | None = None
    u_nodes: int | None = None
    v0_mps: float = 1.0
    w0_j: float | None = None
    from_distance_m: float = 0.0
    elapsed_s: float = 0.0
    reserve_j: float | None = None
    max_avg_power_w: float | None = None
    target_time_s: float | None = None
    insights: bool = False
    lateral_accel_mps2: float | None = DEFAULT_LATERAL_ACCEL_MPS2
    spin_out_mps: float | None = None
    cda_sd_pct: float = DEFAULT_CDA_SD_PCT
    mass_sd_kg: float = DEFAULT_MASS_SD_KG
    crr_sd_pct: float = DEFAULT_CRR_SD_PCT
    course_id: int | None = None
    given_options: frozenset[str] = frozenset()

    @classmethod
    def from_options(
        cls,
        course: Course,
        athlete: AthleteProfile,
        options: Mapping[str, Any] | None = None,
        *,
        course_id: int | None = None,
    ) -> SolveRequest:
        """The request of `options` (keys of `OPTION_NAMES`; a None value means not given,
        the default, except for `NONE_MEANS_OFF`: off). FieldError for an unknown key, with the
        closest known one. The keys given with a value are the request's `given_options`
        (`ineffective_option_notes` speaks of those only)."""
        given = dict(options or {})
        for key in given:
            if key not in OPTION_NAMES:
                close = difflib.get_close_matches(str(key), OPTION_NAMES, n=1)
                hint = f"; did you mean {close[0]}?" if close else ""
                raise FieldError(
                    f"unknown solve option {key!r}{hint} (known: {', '.join(OPTION_NAMES)})",
                    loc=(str(key),),
                )
        values = {
            key: value for key, value in given.items() if value is not None or key in NONE_MEANS_OFF
        }
        return cls(
            course=course,
            athlete=athlete,
            course_id=course_id,
            given_options=frozenset(values),
            **values,
        )

    @classmethod
    def from_provenance(cls, course: Course, provenance: Mapping[str, Any]) -> SolveRequest:
        """The request a solution records in its `provenance`, on `course`; InputError when
        `course` is not the course that was solved (its fingerprint differs). The options are
        recorded with every name: those away from their defaults count as given."""
        recorded = provenance["course"]
        if recorded["sha256"] != course_fingerprint(course):
            raise InputError(
                f"the course is not the one solved: its profile's fingerprint differs from "
                f"{recorded['sha256'][:12]}… ({recorded.get('name') or 'unnamed'}, "
                f"{recorded['length_m']:.0f} m)"
            )
        athlete = parse_athlete(provenance["athlete"], source="the recorded athlete profile")
        return cls.from_options(
            course, athlete, changed_options(provenance["options"]), course_id=recorded.get("id")
        ).validate()

    # ------------------------------------------------------------ validation

    def validate(self) -> SolveRequest:
        """This request if the solver can take it; FieldError naming the first bad option,
        its value and its range with the unit; InputError for a course past the bounds a
        course may have (one stored before they were checked) or with numbers its stored
        profile lost."""
        from pacinglab.solver.grid import PRESETS  # the grids alone: no Numba

        self._check_course()
        for name in ("wind_speed_mps", "wind_from_deg", "trainer_resistance_n"):
            check_field(name, getattr(self, name))
        for name in ("temperature_c", "max_power_w"):
            if getattr(self, name) is not None:
                check_field(name, getattr(self, name))
        check_field("wheel_inertia_kg_m2", self.wheel_inertia_kg_m2)
        for name in ("trainer", "insights"):
            if not isinstance(getattr(self, name), bool):
                raise FieldError(
                    f"{name} = {getattr(self, name)!r} is not true or false", loc=(name,)
                )
        check_preset(self.preset, PRESETS)
        if self.insights and PRESETS[self.preset].scheme == "paper":
            raise FieldError(
                "insights = true with preset = 'paper': the paper's grid rounds each next state "
                "to the nearest node, so its cost-to-go has steps in W', not a slope to read; "
                "ask for insights with the default or fine preset",
                loc=("insights",),
            )
        if self.step_m is not None:
            check_field("step_m", self.step_m)
        for name in NODE_OPTIONS:
            if getattr(self, name) is not None:
                check_nodes(name, getattr(self, name))
        check_start_speed(self.v0_mps)
        self._check_start_energy()
        self._check_start_point()
        self._check_constraints()
        for name in (*NONE_MEANS_OFF, "spin_out_mps"):
            if getattr(self, name) is not None:
                check_field(name, getattr(self, name))
        for name in UNCERTAINTY_OPTIONS:
            check_field(name, getattr(self, name))
        return self

    def _check_course(self) -> None:
        name = f"course {self.course_id}" if self.course_id is not None else "the course"
        check_course_bounds(self.course.distance_m, name)
        lost = ~np.isfinite(self.course.elevation_m) | ~np.isfinite(self.course.distance_m)
        if lost.any():
            raise InputError(
                f"{name} has no number at {int(lost.sum())} of its {lost.size} stored points "
                "(a profile cleaned with a smoothing under 1 m, before those were refused): "
                "make a new version of it with another smoothing and solve that"
            )

    def _check_constraints(self) -> None:
        """A finish reserve within 0–AWC, a cap and a target in their ranges, not both."""
        if self.reserve_j is not None:
            check_reserve(self.reserve_j, self.athlete.awc_j)
        for name in ("max_avg_power_w", "target_time_s"):
            if getattr(self, name) is not None:
                check_field(name, getattr(self, name))
        if self.max_avg_power_w is not None and self.target_time_s is not None:
            raise FieldError(
                "max_avg_power_w and target_time_s do not go together: the first asks for the "
                "fastest plan under a power cap, the second for the least work in a given "
                "time; give one of them",
                loc=("target_time_s",),
            )

    def _check_start_energy(self) -> None:
        if self.w0_j is not None:
            check_start_energy(self.w0_j, self.athlete.awc_j)

    def _check_start_point(self) -> None:
        start_m = float(self.course.distance_m[0])
        value = check_start_point(self.from_distance_m, start_m, float(self.course.distance_m[-1]))
        check_field("elapsed_s", self.elapsed_s)
        if self.elapsed_s > 0 and value == start_m:
            raise FieldError(
                f"elapsed_s = {self.elapsed_s:g} s at the course start; the time already ridden "
                "goes with a re-plan point (from_distance_m)",
                loc=("elapsed_s",),
            )
        ridden_m = value - start_m
        if self.elapsed_s > 0 and ridden_m / self.elapsed_s > MAX_AVERAGE_SPEED_MPS:
            raise FieldError(
                f"elapsed_s = {self.elapsed_s:g} s for the first {ridden_m:.0f} m is "
                f"{ridden_m / self.elapsed_s:.0f} m/s on average; give the time already ridden "
                "in seconds",
                loc=("elapsed_s",),
            )

    # ------------------------------------------------------------ the solver's inputs

    @property
    def rider(self) -> Rider:
        """The rider and bike of Eq. (9) on the day: the air density from `temperature_c` at
        the course's mean altitude, the wheels' inertia from `wheel_inertia_kg_m2`."""
        density = None
        if self.temperature_c is not None:
            from pacinglab.physics.dynamics import air_density_kg_m3

            altitude_m = float(np.mean(self.course.elevation_m))
            density = air_density_kg_m3(altitude_m, self.temperature_c)
        rider = rider_of(self.athlete, air_density_kg_m3=density)
        if self.wheel_inertia_kg_m2:
            rider = dataclasses.replace(rider, wheel_inertia_kg_m2=float(self.wheel_inertia_kg_m2))
        return rider

    @property
    def physiology(self) -> Physiology:
        """The athlete's energy balance and power limit (Eq. 5, 10), capped at `max_power_w`."""
        return physiology_of(self.athlete, max_power_w=self.max_power_w)

    @property
    def conditions(self) -> Conditions:
        """Wind and trainer."""
        return Conditions(
            wind_speed_mps=float(self.wind_speed_mps),
            wind_from_deg=float(self.wind_from_deg),
            trainer=self.trainer,
            trainer_resistance_n=float(self.trainer_resistance_n),
        )

    @cached_property
    def speed_limits(self) -> SpeedLimits | None:
        """The corner caps (from the course's positions, at `lateral_accel_mps2`) and the
        spin-out speed; None when neither applies. Computed once per request (the curvature
        and the braking pass over every point), however many solves and replays ask."""
        from pacinglab.physics.descents import speed_limits  # the Numba kernels load here

        return speed_limits(self.course, self.lateral_accel_mps2, self.spin_out_mps)

    def ineffective_option_notes(self) -> tuple[str, ...]:
        """A note for each option given (`given_options`) that changes nothing on this course
        with these other options, saying why:

        * `lateral_accel_mps2` on a course without positions: no corners to cap the speed at
          (`speed_limits` has no corner caps);
        * `wind_speed_mps` (above 0), `wind_from_deg`, `temperature_c` and `cda_sd_pct` on a
          trainer: there is no air drag (Eq. 9 without its drag term), and the air density and
          the CdA only enter it (the finish band's CdA term is 0 there);
        * `wind_from_deg` with no wind (`wind_speed_mps` 0): nothing blows from there;
        * `trainer_resistance_n` without `trainer`: it replaces the drag on a trainer only;
        * `max_power_w` at or above CP + alpha·AWC: the power limit of Eq. (5) never reaches
          it (w ≤ AWC), so the cap never binds.

        A wind on a course without headings is the solver's own note (the wind is left out).
        """
        given = self.given_options
        notes = []
        lateral = self.lateral_accel_mps2
        if "lateral_accel_mps2" in given and lateral is not None and not self._has_corners():
            notes.append(
                f"lateral_accel_mps2 = {lateral:g} m/s² has no effect: the course has no "
                "positions (latitude and longitude), so no corners cap the speed; a GPX, "
                "TCX, FIT or GeoJSON course has them"
            )
        if self.trainer:
            on_trainer = {
                "wind_speed_mps": (self.wind_speed_mps, " m/s"),
                "wind_from_deg": (self.wind_from_deg, "°"),
                "temperature_c": (self.temperature_c, " °C"),
                "cda_sd_pct": (self.cda_sd_pct, " %"),
            }
            for name, (value, unit) in on_trainer.items():
                if name in given and not (name == "wind_speed_mps" and value == 0):
                    notes.append(
                        f"{name} = {value:g}{unit} has no effect on a trainer: there is no air "
                        "drag there (trainer = true)"
                    )
        else:
            if "trainer_resistance_n" in given:
                notes.append(
                    f"trainer_resistance_n = {self.trainer_resistance_n:g} N has no effect "
                    "without trainer = true: it stands for the drag on a trainer only"
                )
            if "wind_from_deg" in given and self.wind_speed_mps == 0:
                notes.append(
                    f"wind_from_deg = {self.wind_from_deg:g}° has no effect: wind_speed_mps is "
                    "0, so no wind blows from there; give a wind speed too"
                )
        alpha = self.athlete.alpha_per_s
        if "max_power_w" in given and self.max_power_w is not None and alpha is not None:
            highest_w = self.athlete.cp_w + alpha * self.athlete.awc_j
            if self.max_power_w >= highest_w:
                notes.append(
                    f"max_power_w = {self.max_power_w:g} W has no effect: the athlete's power "
                    f"limit (Eq. 5, CP + alpha·AWC) is at most {highest_w:.0f} W"
                )
        return tuple(notes)

    def _has_corners(self) -> bool:
        """Whether the speed limits have corner caps (positions and a lateral limit)."""
        limits = self.speed_limits
        return limits is not None and limits.lateral_accel_mps2 is not None

    @cached_property
    def problem(self) -> PacingProblem:
        """The one pacing problem of this request (`pacinglab.solver.problem`), validated once
        and prepared once: the course, the rider and the day, the physiology, the speed limits
        and the start state. The plan builder, the sheet and the plan files ride on it, so that
        every figure of one solve comes from the problem that was solved. FieldError as
        `validate()`."""
        self.validate()
        return PacingProblem(
            course=self.course,
            rider=self.rider,
            physiology=self.physiology,
            conditions=self.conditions,
            speed_limits=self.speed_limits,
            start=RiderState(
                distance_m=float(self.from_distance_m),
                speed_mps=float(self.v0_mps),
                w_j=float(self.athlete.awc_j if self.w0_j is None else self.w0_j),
                elapsed_s=float(self.elapsed_s),
            ),
            name=self.course.name,
        )

    @property
    def uncertainties(self) -> Uncertainties:
        """The standard deviations of the finish band (`pacinglab.solver.uncertainty`): the
        profile's standard errors and the rider's stated `cda_sd_pct`, `mass_sd_kg`,
        `crr_sd_pct`."""
        return uncertainties_of(
            self.athlete,
            self.rider,
            cda_sd_pct=self.cda_sd_pct,
            mass_sd_kg=self.mass_sd_kg,
            crr_sd_pct=self.crr_sd_pct,
        )

    def grid_overrides(self) -> dict[str, float | int]:
        """The grid options given, which override the preset's."""
        given = {name: getattr(self, name) for name in GRID_OPTIONS}
        return {name: value for name, value in given.items() if value is not None}

    def solve_settings(self) -> dict[str, Any]:
        """The keyword arguments of `pacinglab.solver.solve.solve_problem` besides the problem
        (`problem`): the grid and the constraints."""
        return {
            "preset": self.preset,
            "reserve_j": self.reserve_j,
            "max_avg_power_w": self.max_avg_power_w,
            "target_time_s": self.target_time_s,
            **self.grid_overrides(),
        }

    def options(self) -> dict[str, Any]:
        """The options, every name of `OPTION_NAMES` with its value (None: not given)."""
        return {name: getattr(self, name) for name in OPTION_NAMES}

    # ------------------------------------------------------------ solving

    def solve(self, progress: Callable[[float], None] | None = None) -> PacingSolution:
        """Its problem (`problem`, validated) solved (`pacinglab.solver.solve.solve_problem`);
        the solution's `start` also records `elapsed_s`, and its `provenance` what was solved.
        With speed limits `speed_limits.time_without_s` is the finish of the same request
        without them: one solve when the plan without them keeps every cap (it is then the plan
        with them), two when a cap binds (`solve_time_s` counts both)."""
        from pacinglab.solver.solve import solve_problem  # the Numba kernels load here

        solution, _ = solve_problem(
            self.problem,
            progress=progress,
            insights=self.insights,
            time_without_limits=True,
            uncertainties=self.uncertainties,
            **self.solve_settings(),
        )
        return dataclasses.replace(
            solution,
            start={**solution.start, "elapsed_s": float(self.elapsed_s)},
            notes=(*solution.notes, *self.ineffective_option_notes()),
            provenance=self.provenance(),
        )

    def solution_document(self, solution: PacingSolution) -> dict[str, Any]:
        """The JSON document of `solution`, a solve of this request (`PacingSolution.to_dict()`),
        with the `wind` object where the day has a wind (`pacinglab.physics.wind`: the headwind,
        grade and feels-like grade of each step at its mean speed, the feels-like elevation at
        the step edges, and a summary), as `pacinglab solve --json` and the API both give it."""
        from pacinglab.physics.wind import feels_like_of_plan, has_wind

        document = solution.to_dict()
        if has_wind(self.conditions):
            wind = feels_like_of_plan(
                self.course, self.rider, self.conditions, solution.distance_m, solution.time_s
            )
            document["wind"] = wind.to_dict()
        return document

    def provenance(self) -> dict[str, Any]:
        """What this request solves, JSON-ready: enough to solve it again and compare."""
        return {
            "solver_version": SOLVER_VERSION,
            "course": {
                "id": self.course_id,
                "name": self.course.name,
                "length_m": float(self.course.distance_m[-1] - self.course.distance_m[0]),
                "points": int(np.size(self.course.distance_m)),
                "sha256": course_fingerprint(self.course),
            },
            "athlete": self.athlete.to_dict(),
            "options": self.options(),
        }


UNCERTAINTY_OPTIONS = ("cda_sd_pct", "mass_sd_kg", "crr_sd_pct")
"""The rider's stated uncertainties, for the solution's `finish_band_s`."""

NONE_MEANS_OFF = ("lateral_accel_mps2",)
"""Options whose None (JSON null) turns something off rather than asking for the default."""


OPTION_NAMES: tuple[str, ...] = tuple(
    f.name
    for f in dataclasses.fields(SolveRequest)
    if f.name not in ("course", "athlete", "course_id", "given_options")
)
"""The solve options, the same names as flags of `pacinglab solve` and keys of the API's
`options`: temperature_c, wind_speed_mps, … , from_distance_m, elapsed_s."""


OPTION_DEFAULTS: dict[str, Any] = {
    f.name: f.default for f in dataclasses.fields(SolveRequest) if f.name in OPTION_NAMES
}
"""Each option's value when it is not given."""


def changed_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """The options of a stored request (every name, with its value) away from their defaults:
    those the request asked for, for `from_options` to count as given."""
    return {key: value for key, value in options.items() if value != OPTION_DEFAULTS.get(key)}


def course_fingerprint(course: Course) -> str:
    """SHA-256 of the course's profile as the solver sees it: distances, elevations and, where
    the course has them, headings and rolling-resistance coefficients (float64 bytes)."""
    digest = hashlib.sha256()
    for name in ("distance_m", "elevation_m", "heading_deg", "crr"):
        values = getattr(course, name)
        digest.update(name.encode())
        if values is not None:
            digest.update(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return digest.hexdigest()
