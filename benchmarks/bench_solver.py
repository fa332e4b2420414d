"""Pacing solver speed and accuracy: the paper's grid against a plain implementation of it,
`default` and `fine` against a much finer DP, peak memory of `fine` on 40 km.

Run: .venv/bin/python benchmarks/bench_solver.py

`--against DIR [ROUNDS]` times this tree's solver against another tree's (DIR its `backend`
folder, a checkout of an earlier commit: `git worktree add /tmp/before <commit>`): one worker
process per tree, each case solved in both in turn, five rounds (or ROUNDS), the median of each
and their ratio, and the ratio of the fastest of each (the steadier figure on a busy machine).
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
    STILL_AIR,
    acceleration_from_forces_mps2,
    physiology_numbers,
    recovery_coefficients,
)
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.solver.solve import prepare, solve

RIDER = Rider(total_mass_kg=70.0, cda_m2=0.3, crr=0.004)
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
                   RIDER.total_mass_kg)  # fmt: skip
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
    from pacinglab.solver.prepare import _problem
    from pacinglab.solver.problem import PacingProblem, RiderState
    from pacinglab.solver.sweeps import _solve_paper

    start = RiderState(distance_m=0.0, speed_mps=1.0, w_j=SUB_14.awc_j)
    asked = PacingProblem(hilly, RIDER, SUB_14, STILL_AIR, None, start)
    # the paper's backward sweep with the plain DP's numbers: no margin below the limit
    problem = _problem(asked, PRESETS["paper"], None)._replace(athlete=physiology_numbers(SUB_14))
    paper_cost = _solve_paper(problem)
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


WORKER = """
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.solver.solve import solve

data = np.load(sys.argv[2])
courses = {name: Course(distance_m=data[name + "_d"], elevation_m=data[name + "_e"])
           for name in ("rolling", "hilly")}
numbers = json.loads(sys.argv[3])
try:
    rider = Rider(**numbers)
except TypeError:  # a tree from before Rider.mass_kg became total_mass_kg
    numbers["mass_kg"] = numbers.pop("total_mass_kg")
    rider = Rider(**numbers)
physiology = Physiology(**json.loads(sys.argv[4]))
for line in sys.stdin:
    course, options = json.loads(line)
    started = time.perf_counter()
    solution = solve(courses[course], rider, physiology, **options)
    print(json.dumps([time.perf_counter() - started, solution.total_time_s]), flush=True)
"""

AGAINST_CASES = (
    ("rolling", {"preset": "paper"}),
    ("rolling", {"preset": "default"}),
    ("rolling", {"preset": "fine"}),
    ("hilly", {"preset": "default"}),
    ("hilly", {"preset": "default", "target_time_s": 2500.0}),
    ("hilly", {"preset": "default", "max_avg_power_w": 230.0}),
)
"""The cases timed against another tree: each preset, and the constrained plans' searches."""


def against(other_backend: Path, rounds: int = 5) -> None:
    """This tree's solves against those of `other_backend`, in one run (module docstring)."""
    import dataclasses
    import json
    import statistics
    import subprocess
    import tempfile

    courses = {"rolling": rolling_course(25000.0), "hilly": hilly_course(22000.0, 1)}
    with tempfile.TemporaryDirectory() as folder:
        arrays = Path(folder) / "courses.npz"
        profiles = {}
        for name, course in courses.items():
            profiles[f"{name}_d"], profiles[f"{name}_e"] = course.distance_m, course.elevation_m
        np.savez(arrays, **profiles)
        this_backend = Path(__file__).resolve().parents[1] / "backend"
        trees = {"before": other_backend.resolve(), "after": this_backend}
        numbers = [json.dumps(dataclasses.asdict(RIDER)), json.dumps(dataclasses.asdict(SUB_14))]
        workers = {}
        for name, backend in trees.items():
            command = [sys.executable, "-c", WORKER, str(backend), str(arrays), *numbers]
            workers[name] = subprocess.Popen(
                command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
            )

        def ask(name: str, case: tuple[str, dict]) -> tuple[float, float]:
            worker = workers[name]
            worker.stdin.write(json.dumps(case) + "\n")
            worker.stdin.flush()
            return tuple(json.loads(worker.stdout.readline()))

        for name in workers:  # compile or load the kernels, warm the caches
            ask(name, ("rolling", {"preset": "paper"}))
            ask(name, ("hilly", {"preset": "default"}))
        times = {(name, i): [] for name in workers for i in range(len(AGAINST_CASES))}
        finishes = {}
        for round_ in range(rounds):
            for i, case in enumerate(AGAINST_CASES):
                order = list(workers) if round_ % 2 == 0 else list(workers)[::-1]
                for name in order:  # each tree first in turn: no bias of going second
                    seconds, finish = ask(name, case)
                    times[(name, i)].append(seconds)
                    finishes[(name, i)] = finish
        for worker in workers.values():
            worker.stdin.close()
            worker.wait()
    print(f"this tree against {other_backend} (median of {rounds}, interleaved):")
    for i, (course, options) in enumerate(AGAINST_CASES):
        before = statistics.median(times[("before", i)])
        after = statistics.median(times[("after", i)])
        fastest = min(times[("after", i)]) / min(times[("before", i)])
        same = finishes[("before", i)] == finishes[("after", i)]
        print(f"  {course:8s} {json.dumps(options):52s} before {before:6.3f} s  after "
              f"{after:6.3f} s  ratio {after / before:5.3f} (of the fastest {fastest:5.3f})  "
              f"finish {finishes[('after', i)]:.2f} s{'' if same else ' (differs)'}")  # fmt: skip


if __name__ == "__main__":
    if len(sys.argv) in (3, 4) and sys.argv[1] == "--against":
        against(Path(sys.argv[2]), rounds=int(sys.argv[3]) if len(sys.argv) == 4 else 5)
    else:
        main()
