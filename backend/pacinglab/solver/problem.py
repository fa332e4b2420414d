"""The one pacing problem of a solve: what every consumer of the solve rides on.

A `SolveRequest` (the CLI's flags, the API's options) becomes a `PacingProblem` once,
validated once (`SolveRequest.problem`): the course, the rider and bike of Eq. (9) on the day,
the athlete's energy balance and power limit (Eq. 5, 10), the wind and the trainer, the road's
speed limits (the corner caps and the spin-out speed), and the state the ride starts in. The
solver solves it (Eq. 11–12); the plan builder rides its segments on it, the printable sheet,
the workouts and the FIT course's virtual partner give that ride's times, and a re-plan is the
same problem started elsewhere. None of them rebuilds the problem from pieces, so a plan is
timed on the road the solve kept (its corner caps included), not on another one.

The rider's state keeps the solution's own names from end to end: `distance_m` (from the
course start), `speed_mps` and `w_j` (the W' balance of Eq. 10), and the time already ridden
to the start, `elapsed_s`, which puts a re-plan's clock on the course's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Conditions, Physiology, Rider

if TYPE_CHECKING:
    from pacinglab.physics.descents import SpeedLimits
    from pacinglab.physics.simulate import PowerPlan, SimulationResult


@dataclass(frozen=True)
class RiderState:
    """Where a rider is on the course, how fast and with how much W' left: the solution's keys
    `distance_m` (course distance, m), `speed_mps` and `w_j` (J), and `elapsed_s`, the time
    ridden from the course start to here."""

    distance_m: float
    speed_mps: float
    w_j: float
    elapsed_s: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {
            "distance_m": self.distance_m,
            "speed_mps": self.speed_mps,
            "w_j": self.w_j,
            "elapsed_s": self.elapsed_s,
        }


@dataclass(frozen=True, eq=False)
class PacingProblem:
    """The minimum-time problem of Eq. (11)–(12) as one frozen object.

    `course` the road, `rider` its Eq. (9) rider and bike on the day (`total_mass_kg` rider
    plus bike, the paper's m_t), `physiology` Eq. (5) and (10), `conditions` the wind and the
    trainer, `speed_limits` the corner caps and spin-out (None: none), `start` the state the
    ride starts in, `name` the course's name as the coach gave it (plans, sheets and workouts
    carry it).
    """

    course: Course
    rider: Rider
    physiology: Physiology
    conditions: Conditions
    speed_limits: SpeedLimits | None
    start: RiderState
    name: str = ""

    @property
    def start_m(self) -> float:
        """Where the ride starts, course distance (m)."""
        return self.start.distance_m

    @property
    def end_m(self) -> float:
        """The finish, course distance (m)."""
        return float(self.course.distance_m[-1])

    @property
    def length_m(self) -> float:
        """What is left to ride from the start (m)."""
        return self.end_m - self.start_m

    @property
    def is_replan(self) -> bool:
        """True when the ride starts after the course start."""
        return self.start_m > float(self.course.distance_m[0])

    def ride(self, plan: PowerPlan, *, enforce_power_limit: bool = True) -> SimulationResult:
        """`plan` ridden on this problem from its start, in the accurate simulator
        (`pacinglab.physics.simulate.simulate`: Eq. 8–10 with the speed limits kept).
        `enforce_power_limit` False rides the plan as given and reports where it asks more than
        the limit of Eq. (5)."""
        from pacinglab.physics.simulate import simulate  # the Numba kernels load here

        return simulate(
            self.course,
            self.rider,
            self.physiology,
            plan,
            conditions=self.conditions,
            v0_mps=self.start.speed_mps,
            w0_j=self.start.w_j,
            start_distance_m=self.start.distance_m,
            enforce_power_limit=enforce_power_limit,
            speed_limits=self.speed_limits,
        )

    def describe(self) -> dict[str, Any]:
        """What the problem is, JSON-ready (for notes and documents)."""
        return {
            "name": self.name,
            "start": self.start.to_dict(),
            "end_m": self.end_m,
            "speed_limits": self.speed_limits is not None and self.speed_limits.capped,
        }
