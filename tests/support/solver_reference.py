"""An independent reference for the pacing solver: a direct single-shooting NLP.

The decision variables are the pedal powers u_k on steps of `step_m` (25 m by default, a
quarter of the DP's default step); the objective is the finish time, integrated with
classical RK4 in distance at sub-steps of at most 5 m (and at most a 5 % change of speed,
for the start from 1 m/s), split at every course point; the
constraints are w_{k+1} ≥ 0 and CP + alpha·w_{k+1} − u_k ≥ 0 at every step edge (the energy
falls monotonically within a step above CP, so the edges suffice; the second inequality holds
by itself below CP), 0 ≤ u_k ≤ max_power. SciPy's SLSQP solves it with forward-difference
gradients computed in one Numba call per iterate. It is started from a given plan (the DP's
`fine` solution resampled to the reference steps) and from a constant power, and the better
result, replayed by the accurate simulator, is the reference finish time.

It shares nothing with `pacinglab.solver.dp` but the physics kernels of Eq. (9)-(10).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.optimize import minimize

from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import (
    STILL_AIR,
    acceleration_from_forces_mps2,
    recovery_coefficients,
    section_forces,
)
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import PowerPlan, simulate
from pacinglab.physiology.energy import energy_rate_from_power_w

STALL_MPS = 0.5
SUBSTEP_M = 5.0
MAX_SPEED_CHANGE = 0.05


@njit(cache=True)
def _ride(powers, edges, cuts, resistance, drag, efficiency, mass, physiology, v0, w0, out_w):
    """Finish time of a piecewise-constant plan (RK4 in distance); fills w at the edges.
    Returns −1 when the rider stalls."""
    cp, awc, ra, rb = physiology
    v = v0
    w = w0
    total = 0.0
    out_w[0] = w0
    c = 0
    for k in range(powers.size):
        u = powers[k]
        step_time = 0.0
        while c < cuts.size - 1 and cuts[c + 1] <= edges[k + 1] + 1e-9:
            length = cuts[c + 1] - cuts[c]
            done = 0.0
            while length - done > 1e-9:
                a1 = acceleration_from_forces_mps2(
                    u, v, efficiency, mass, resistance[c], drag[c], 0.0
                )
                h = min(length - done, SUBSTEP_M, MAX_SPEED_CHANGE * v * v / max(abs(a1), 1e-12))
                v2 = v + 0.5 * h * a1 / v
                if v2 < STALL_MPS:
                    return -1.0
                a2 = acceleration_from_forces_mps2(
                    u, v2, efficiency, mass, resistance[c], drag[c], 0.0
                )
                v3 = v + 0.5 * h * a2 / v2
                if v3 < STALL_MPS:
                    return -1.0
                a3 = acceleration_from_forces_mps2(
                    u, v3, efficiency, mass, resistance[c], drag[c], 0.0
                )
                v4 = v + h * a3 / v3
                if v4 < STALL_MPS:
                    return -1.0
                a4 = acceleration_from_forces_mps2(
                    u, v4, efficiency, mass, resistance[c], drag[c], 0.0
                )
                step_time += h / 6.0 * (1.0 / v + 2.0 / v2 + 2.0 / v3 + 1.0 / v4)
                v = v + h / 6.0 * (a1 / v + 2.0 * a2 / v2 + 2.0 * a3 / v3 + a4 / v4)
                if v < STALL_MPS:
                    return -1.0
                done += h
            c += 1
        total += step_time
        w = min(awc, w + energy_rate_from_power_w(u, cp, ra, rb) * step_time)
        out_w[k + 1] = w
    return total


@njit(cache=True)
def _ride_with_gradient(
    powers, delta, edges, cuts, resistance, drag, efficiency, mass, physiology, v0, w0, times, ws
):
    """Base ride (row 0) and one ride per perturbed power (rows 1..N)."""
    n = powers.size
    for j in range(n + 1):
        trial = powers.copy()
        if j > 0:
            trial[j - 1] += delta
        times[j] = _ride(
            trial, edges, cuts, resistance, drag, efficiency, mass, physiology, v0, w0, ws[j]
        )


class ShootingReference:
    """The shooting NLP on one course, rider and athlete (module docstring)."""

    def __init__(
        self,
        course: Course,
        rider: Rider,
        physiology: Physiology,
        *,
        step_m: float = 25.0,
        v0_mps: float = 1.0,
    ) -> None:
        forces = section_forces(course, rider, STILL_AIR)
        if np.any(forces.headwind_mps != 0.0):
            raise ValueError("the reference handles still air only")
        self.course = course
        self.rider = rider
        self.physiology = physiology
        self.v0_mps = v0_mps
        length = course.distance_m[-1]
        count = max(1, round(length / step_m))
        self.edges_m = np.linspace(0.0, length, count + 1)
        self.cuts_m = np.unique(np.concatenate((self.edges_m, course.distance_m)))
        middle = 0.5 * (self.cuts_m[:-1] + self.cuts_m[1:])
        section = np.clip(
            np.searchsorted(course.distance_m, middle, side="right") - 1, 0, course.points - 2
        )
        self.resistance = np.ascontiguousarray(forces.resistance_n[section])
        self.drag = np.ascontiguousarray(forces.drag_factor_kg_m[section])
        a, b = recovery_coefficients(physiology)
        self.numbers = (physiology.cp_w, physiology.awc_j, a, b)
        self.alpha = physiology.alpha_per_s
        self.peak = physiology.max_power_w
        self._cache_x: np.ndarray | None = None

    def _evaluate(self, powers: np.ndarray) -> None:
        if self._cache_x is not None and np.array_equal(powers, self._cache_x):
            return
        n = powers.size
        times = np.empty(n + 1)
        ws = np.empty((n + 1, n + 1))
        _ride_with_gradient(
            np.ascontiguousarray(powers, dtype=np.float64),
            1e-4,
            self.edges_m,
            self.cuts_m,
            self.resistance,
            self.drag,
            self.rider.drivetrain_efficiency,
            self.rider.effective_mass_kg,
            self.numbers,
            self.v0_mps,
            self.physiology.awc_j,
            times,
            ws,
        )
        stalled = times < 0.0
        times[stalled] = 1e6
        self._cache_x = powers.copy()
        self._times = times
        self._ws = ws
        self._stalled = stalled

    def _constraints(self, row: int, powers: np.ndarray) -> np.ndarray:
        w_end = self._ws[row, 1:]
        parts = [w_end]
        if self.alpha is not None:
            parts.append(self.numbers[0] + self.alpha * w_end - powers)
        values = np.concatenate(parts)
        if self._stalled[row]:
            values = values - 1e3
        return values

    def _objective(self, powers: np.ndarray) -> float:
        self._evaluate(powers)
        return float(self._times[0])

    def _objective_gradient(self, powers: np.ndarray) -> np.ndarray:
        self._evaluate(powers)
        return (self._times[1:] - self._times[0]) / 1e-4

    def _inequalities(self, powers: np.ndarray) -> np.ndarray:
        self._evaluate(powers)
        return self._constraints(0, powers)

    def _inequality_jacobian(self, powers: np.ndarray) -> np.ndarray:
        self._evaluate(powers)
        base = self._constraints(0, powers)
        rows = []
        for j in range(powers.size):
            trial = powers.copy()
            trial[j] += 1e-4
            rows.append((self._constraints(j + 1, trial) - base) / 1e-4)
        return np.array(rows).T

    def optimise(self, start_power_w: np.ndarray, iterations: int = 300) -> np.ndarray:
        """SLSQP from a start plan on the reference steps; returns the optimised powers."""
        upper = self.peak if self.peak is not None else None
        result = minimize(
            self._objective,
            np.asarray(start_power_w, dtype=float),
            jac=self._objective_gradient,
            method="SLSQP",
            bounds=[(0.0, upper)] * start_power_w.size,
            constraints=[
                {"type": "ineq", "fun": self._inequalities, "jac": self._inequality_jacobian}
            ],
            options={"maxiter": iterations, "ftol": 1e-10},
        )
        return np.asarray(result.x)

    def finish_time_s(self, powers: np.ndarray) -> float:
        """The accurate simulator's finish time for a plan on the reference steps."""
        plan = PowerPlan(self.edges_m, np.maximum(powers, 0.0))
        replay = simulate(
            self.course,
            self.rider,
            self.physiology,
            plan,
            v0_mps=self.v0_mps,
            enforce_power_limit=True,
        )
        return float(replay.total_time_s)

    def resample(self, edges_m: np.ndarray, power_w: np.ndarray) -> np.ndarray:
        """A plan on other edges, as powers on the reference steps (by step midpoint)."""
        middle = 0.5 * (self.edges_m[:-1] + self.edges_m[1:])
        index = np.clip(np.searchsorted(edges_m, middle, side="right") - 1, 0, power_w.size - 1)
        return np.asarray(power_w, dtype=float)[index]

    def reference_time_s(
        self, starts: list[np.ndarray], iterations: int = 300
    ) -> tuple[float, np.ndarray]:
        """The best replayed finish time over SLSQP runs from each start plan, and its plan."""
        best_time, best_plan = math.inf, starts[0]
        for start in starts:
            for candidate in (start, self.optimise(start, iterations)):
                finish = self.finish_time_s(candidate)
                if finish < best_time:
                    best_time, best_plan = finish, candidate
        return best_time, best_plan


def dp_time_with_extra_power(
    course: Course,
    rider,
    physiology,
    *,
    extra_w: float,
    from_m: float,
    to_m: float,
    preset: str = "default",
) -> float:
    """The DP's finish time (`dp_time_s`) of the whole course, solved again with `extra_w` more
    at the pedals between `from_m` and `to_m` that costs no W' (each step by its share of that
    stretch, `pacinglab.solver.insights.step_shares`): the re-solve the insights' `s_per_w` of
    a km is checked against. The DP's own time, since the simulator rides no extra power; a
    problem no user can ask for, so it is built here from the solver's steps."""
    from dataclasses import replace

    from pacinglab.solver.grid import grid_from_options
    from pacinglab.solver.insights import step_shares
    from pacinglab.solver.prepare import _problem
    from pacinglab.solver.problem import PacingProblem, RiderState
    from pacinglab.solver.sweeps import _plan

    start = RiderState(distance_m=float(course.distance_m[0]), speed_mps=1.0, w_j=physiology.awc_j)
    asked = PacingProblem(course, rider, physiology, STILL_AIR, None, start)
    problem = _problem(asked, grid_from_options(preset, None, None, None, None), None)
    prepared = problem.prepared
    extra = float(extra_w) * step_shares(prepared.edges_m, from_m, to_m)
    extended = problem._replace(prepared=replace(prepared, extra_power_w=extra))
    return float(_plan(extended, 0.0, None).path.cost_s[0])
