"""Pacing solver speed and accuracy: the paper's grid against a plain implementation of it,
`default` and `fine` against a much finer DP, peak memory of `fine` on 40 km.

Run: .venv/bin/python benchmarks/bench_solver.py
"""

from __future__ import annotations

import math
import resource
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from numba import njit, prange

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))

from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import (
    acceleration_from_forces_mps2,
    physiology_numbers,
    recovery_coefficients,
    rider_numbers,
)
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.solver.solve import prepare, solve

RIDER = Rider(mass_kg=70.0, cda_m2=0.3, crr=0.004)
SUB_14 = Physiology(cp_w=242.0, awc_j=7841.0, recovery_a=0.0772, recovery_b_w=222.5,
                    alpha_per_s=0.0441)  # fmt: skip


def hilly_course(length_m: float, seed: int) -> Course:
    rng = np.random.default_rng(seed)
    distance = np.arange(0.0, length_m + 1.0, 25.0)
    grade = np.clip(np.convolve(rng.normal(0, 0.03, distance.size - 1), np.ones(20) / 20, "same")
                    * 2.5, -0.08, 0.08)  # fmt: skip
    return Course(distance_m=distance, elevation_m=np.r_[0.0, np.cumsum(grade * 25.0)])


def rolling_course(length_m: float) -> Course:
    distance = np.arange(0.0, length_m + 1.0, 25.0)
    elevation = 15.0 * np.sin(2 * np.pi * distance / 1500.0) + 5.0 * np.sin(distance / 230.0)
    return Course(distance_m=distance, elevation_m=elevation)


@njit(parallel=True)
def plain_paper_dp(cost, v_nodes, w_nodes, u_nodes, step_m, resistance, drag, physiology, mass):
    """Section VII as written: every (v, w, u), Euler, nearest node, v clamped to the grid."""
    cp, awc, ra, rb, alpha = physiology
    n_edges, n_v, n_w = cost.shape
    dv = (v_nodes[-1] - v_nodes[0]) / (n_v - 1)
    dw = (w_nodes[-1] - w_nodes[0]) / (n_w - 1)
    cost[n_edges - 1] = 0.0
    for k in range(n_edges - 2, -1, -1):
        for i in prange(n_v):
            v = v_nodes[i]
            dt = step_m[k] / v
            for j in range(n_w):
                best = 1e30
                for u in u_nodes:
                    if u > cp + alpha * w_nodes[j]:
                        break
                    v_next = v + dt * acceleration_from_forces_mps2(
                        u, v, 1.0, mass, resistance[k], drag[k], 0.0
                    )
                    if v_next <= 0.0:
                        continue
                    rate = cp - u if u >= cp else cp - (ra * u + rb)
                    w_next = w_nodes[j] + dt * rate
                    if w_next < 0.0:
                        continue
                    iv = min(max(math.floor((v_next - v_nodes[0]) / dv + 0.5), 0), n_v - 1)
                    jw = min(math.floor((min(w_next, awc) - w_nodes[0]) / dw + 0.5), n_w - 1)
                    best = min(best, cost[k + 1, iv, jw])
                cost[k, i, j] = 1e30 if best >= 1e29 else dt + best


def run_plain(course: Course) -> tuple[float, np.ndarray]:
    prepared = prepare(course, RIDER, step_m=100.0)
    n = prepared.edges_m.size
    cost = np.empty((n, 32, 100))
    a, b = recovery_coefficients(SUB_14)
    started = time.perf_counter()
    plain_paper_dp(cost, np.linspace(0.1, 16.0, 32), np.linspace(0.0, SUB_14.awc_j, 100),
                   np.linspace(0.0, 594.0, 298), np.diff(prepared.edges_m),
                   prepared.step_resistance_n, prepared.step_drag_kg_m,
                   (SUB_14.cp_w, SUB_14.awc_j, a, b, SUB_14.alpha_per_s),
                   RIDER.mass_kg)  # fmt: skip
    return time.perf_counter() - started, cost


def timed(course: Course, **options) -> tuple[float, object]:
    started = time.perf_counter()
    solution = solve(course, RIDER, SUB_14, **options)
    return time.perf_counter() - started, solution


def main() -> None:
    hilly = hilly_course(22000.0, 1)
    rolling = rolling_course(25000.0)
    warm = hilly_course(1000.0, 2)
    for preset in ("paper", "default", "fine"):
        solve(warm, RIDER, SUB_14, preset=preset)
    run_plain(warm)

    print(f"22 km hilly course: climbing {hilly.climbing_m:.0f} m, grades "
          f"{hilly.min_grade:+.1%} to {hilly.max_grade:+.1%}")  # fmt: skip
    plain_s, plain_cost = run_plain(hilly)
    paper_s, paper = timed(hilly, preset="paper")
    from pacinglab.solver.grid import PRESETS
    from pacinglab.solver.sweeps import _solve_paper

    prepared = prepare(hilly, RIDER, step_m=100.0)
    paper_cost = _solve_paper(
        prepared, PRESETS["paper"], rider_numbers(RIDER), physiology_numbers(SUB_14)
    )
    same = np.max(np.abs(np.minimum(paper_cost, 1e6) - np.minimum(plain_cost, 1e6)))
    print(f"  plain paper DP (32×100×298, Euler, nearest): {plain_s:.3f} s")
    print(
        f"  paper preset solve (same grid, whole solve with replay): {paper_s:.3f} s "
        f"-> {plain_s / paper_s:.1f}x faster; value functions differ by at most {same:.2e} s"
    )
    print(
        f"  paper preset finish {paper.total_time_s:.2f} s "
        f"(its DP estimate {paper.dp_time_s:.2f} s)"
    )

    print(f"25 km rolling course: climbing {rolling.climbing_m:.0f} m")
    results = {}
    for preset in ("paper", "default", "fine"):
        seconds, solution = timed(rolling, preset=preset)
        results[preset] = (seconds, solution)
    ref_s, reference = timed(
        rolling, preset="fine", step_m=25.0, v_nodes=61, w_nodes=81, u_nodes=81
    )
    best = reference.total_time_s
    for preset, (seconds, solution) in results.items():
        print(
            f"  {preset:8s} solve {seconds:6.3f} s  finish {solution.total_time_s:9.3f} s  "
            f"gap {100 * (solution.total_time_s / best - 1):+.3f} %  "
            f"DP-replay {100 * (solution.dp_time_s / solution.total_time_s - 1):+.3f} %"
        )
    print(f"  reference (25 m, 61×81×81 grid) solve {ref_s:.1f} s finish {best:.3f} s")

    long = hilly_course(40000.0, 3)
    tracemalloc.start()
    fine_s, _ = timed(long, preset="fine")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"40 km `fine`: {fine_s:.2f} s, peak traced allocation {peak / 2**20:.1f} MiB, "
        f"process peak RSS {rss:.0f} MiB"
    )


if __name__ == "__main__":
    main()
