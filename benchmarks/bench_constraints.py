"""Constrained plans against the unconstrained solve on a generated 25 km course: the wall time
of each (the best of three), in the same process, and their ratio (a finish reserve, a cap on
the average power that binds and one that does not, a target time), with the sweeps each took
on the solve's grid and on the coarse grid of the search for μ (about 1/15 of a sweep each).
Beside it, the ratio of the process's CPU time (the best of three too): with one Numba thread
that is the work each solve does, which a loaded machine disturbs far less than the wall time
of parallel sweeps.

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_constraints.py
     (NUMBA_NUM_THREADS=1 for the work ratio on a shared machine)
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_solver import RIDER, SUB_14, hilly_course
from pacinglab.solver.solve import solve


def timed(course, **options):
    """The least wall and CPU time of `REPEATS` solves (the least disturbed on a shared
    machine) and the solution."""
    walls, cpus, solution = [], [], None
    for _ in range(REPEATS):
        wall, cpu = time.perf_counter(), time.process_time()
        solution = solve(course, RIDER, SUB_14, **options)
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return min(walls), min(cpus), solution


REPEATS = 3


def main() -> None:
    course = hilly_course(25000.0, 1)
    solve(hilly_course(1000.0, 2), RIDER, SUB_14)  # compile or load the kernels
    base_s, _, base = timed(course)
    average_w = float(np.sum(base.power_w * np.diff(base.time_s))) / base.total_time_s
    print(f"25 km hilly course, default preset: unconstrained {base_s:.2f} s, finish "
          f"{base.total_time_s:.1f} s at {average_w:.1f} W average")  # fmt: skip
    cases = {
        "reserve_j=2000": {"reserve_j": 2000.0},
        f"max_avg_power_w={average_w - 10:.0f}": {"max_avg_power_w": round(average_w - 10)},
        f"max_avg_power_w={average_w + 10:.0f}": {"max_avg_power_w": round(average_w + 10)},
        f"target_time_s={base.total_time_s * 1.03:.0f}": {
            "target_time_s": round(base.total_time_s * 1.03)
        },
    }
    for name, options in cases.items():
        again_s, again_cpu_s, _ = timed(course)  # the baseline again, beside each case
        seconds, cpu_s, plan = timed(course, **options)
        c = plan.constraint
        coarse = c.get("coarse_sweeps", 0)  # none before the coarse search (the parent commit)
        print(
            f"{name:<24} {seconds:6.2f} s vs unconstrained {again_s:5.2f} s: ratio "
            f"{seconds / again_s:4.2f}, CPU {cpu_s:5.2f} s vs {again_cpu_s:5.2f} s: ratio "
            f"{cpu_s / again_cpu_s:4.2f} ({c['sweeps']} sweeps, {coarse} coarse); "
            f"finish {c['finish_time_s']:.1f} s, average {c['average_power_w']:.1f} W, "
            f"W' left {c['reserve_left_j']:.0f} J"
        )


if __name__ == "__main__":
    main()
