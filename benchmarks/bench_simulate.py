"""Forward-simulation time on a 40 km course, against scipy's solve_ivp in the same process.

The course has 1600 points (25 m apart, rolling hills up to about ±7 %) and the plan 400 steps
(100 m each, 150-450 W, edges offset from the course points, so about 2000 intervals). The
baseline is the straightforward alternative: `scipy.integrate.solve_ivp` with RK45 at the same
rtol, one call per interval, on the same distance-domain equations (t, v, w). Compilation is
measured in a fresh Numba cache folder, so the first call really compiles.

Run: .venv/bin/python benchmarks/bench_simulate.py [repeats]
"""

from __future__ import annotations

import atexit
import itertools
import os
import shutil
import sys
import tempfile
import time

_FRESH_CACHE = tempfile.mkdtemp(prefix="pacinglab-bench-numba-")
os.environ["NUMBA_CACHE_DIR"] = _FRESH_CACHE
atexit.register(shutil.rmtree, _FRESH_CACHE, ignore_errors=True)

import math

import numpy as np
from scipy.integrate import solve_ivp

from pacinglab.physics.course import Course
from pacinglab.physics.parameters import GRAVITY_M_S2, Physiology, Rider
from pacinglab.physics.simulate import PowerPlan, simulate

from timing import best_of

RIDER = Rider(total_mass_kg=80.0, cda_m2=0.32, crr=0.004)
ATHLETE = Physiology(
    cp_w=269.0, awc_j=12030.0, alpha_per_s=0.037, recovery_a=0.1072, recovery_b_w=237.5
)
RTOL = 1e-8


def synthetic_course() -> Course:
    distance = np.linspace(0.0, 40000.0, 1600)
    elevation = (
        60.0 * np.sin(2 * np.pi * distance / 9000.0)
        + 12.0 * np.sin(2 * np.pi * distance / 1700.0 + 0.7)
        + 3.0 * np.sin(2 * np.pi * distance / 400.0 + 2.0)
    )
    return Course(distance_m=distance, elevation_m=elevation)


def synthetic_plan() -> PowerPlan:
    edges = np.linspace(0.0, 40000.0, 401)
    edges[1:-1] += 13.0
    power = 300.0 + 150.0 * np.sin(np.arange(400) * 0.37)
    return PowerPlan(distance_m=edges, power_w=power)


def baseline(course: Course, plan: PowerPlan) -> float:
    """solve_ivp RK45 per interval on dt/ds = 1/v, dv/ds = f₂/v, dw/ds = f₃/v; finish time."""
    points = np.union1d(course.distance_m, plan.distance_m)
    m, cp = RIDER.total_mass_kg, ATHLETE.cp_w
    drag = 0.5 * RIDER.air_density_kg_m3 * RIDER.cda_m2
    grade = course.grade
    state = np.array([0.0, 1.0, ATHLETE.awc_j])
    for left, right in itertools.pairwise(points):
        middle = 0.5 * (left + right)
        theta = math.atan(grade[np.searchsorted(course.distance_m, middle) - 1])
        resistance = m * GRAVITY_M_S2 * (math.sin(theta) + RIDER.crr * math.cos(theta))
        u = plan.power_w[np.searchsorted(plan.distance_m, middle) - 1]
        rate = cp - u if u >= cp else cp - (ATHLETE.recovery_a * u + ATHLETE.recovery_b_w)

        def rhs(s, y, u=u, resistance=resistance, rate=rate):
            v = y[1]
            return [1.0 / v, (u / v - resistance - drag * v * v) / (m * v), rate / v]

        state = solve_ivp(rhs, (left, right), state, method="RK45", rtol=RTOL).y[:, -1]
        state[2] = min(state[2], ATHLETE.awc_j)
    return float(state[0])


def main() -> int:
    """Print compile time, simulate time, baseline time, their ratio and the finish times."""
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    course, plan = synthetic_course(), synthetic_plan()

    start = time.perf_counter()
    result = simulate(course, RIDER, ATHLETE, plan, rtol=RTOL)
    compile_s = time.perf_counter() - start
    simulate_s = best_of(repeats, lambda: simulate(course, RIDER, ATHLETE, plan, rtol=RTOL))
    baseline_s = best_of(max(1, repeats // 10), lambda: baseline(course, plan))
    baseline_time_s = baseline(course, plan)

    print(
        f"course: {course.points} points, plan: {plan.power_w.size} steps, "
        f"intervals: {result.power_w.size}, rtol {RTOL:g}"
    )
    print(f"first call (Numba compilation):   {compile_s:8.3f} s")
    print(
        f"simulate, best of {repeats:3d}:           {simulate_s * 1e3:8.3f} ms "
        f"({result.steps} steps, {result.rejected_steps} rejected, "
        f"{result.evaluations} evaluations)"
    )
    print(f"solve_ivp RK45 per interval:      {baseline_s * 1e3:8.1f} ms")
    print(f"speed-up:                         {baseline_s / simulate_s:8.0f} x")
    print(
        f"finish time: simulate {result.total_time_s:.6f} s, "
        f"solve_ivp {baseline_time_s:.6f} s "
        f"(relative difference {result.total_time_s / baseline_time_s - 1:.1e})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
