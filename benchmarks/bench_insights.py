"""Where watts matter most: the marginal values of `solve --insights` against finite
differences of re-solves, and what asking for them costs against a plain solve, in one process.

* `s_per_kj` at every 4th step start: the DP time of re-plans from the DP's state there with
  ±0.5 kJ of W' (one-sided from below where the tank is full);
* `s_per_w` of every km: whole-course re-solves with ±5 W at the pedals over that km;
* the cost: the best of 3 solves of a 20 km rolling course with and without insights, and the
  time of the insights' own pass over the solved plan.

Target: the marginal values within 5 % of the finite differences.

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_insights.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from pacinglab.physics.dynamics import STILL_AIR
from pacinglab.physics.parameters import Physiology
from pacinglab.solver import prepare as prepare_module
from pacinglab.solver import solve as solving
from pacinglab.solver import sweeps as sweeps_module
from pacinglab.solver.grid import PRESETS
from pacinglab.solver.problem import PacingProblem, RiderState
from pacinglab.solver.solve import solve

from support.plan_courses import PLAN_RIDER, plan_course
from support.solver_reference import dp_time_with_extra_power
from timing import best_of

SUB_14 = Physiology(cp_w=242.0, awc_j=7841.0, recovery_a=0.0772, recovery_b_w=222.5,
                    alpha_per_s=0.0441)  # fmt: skip
ENERGY_STEP_J = 500.0
POWER_STEP_W = 5.0
TARGET = 0.05
EVERY = 4


def energy_errors(course, solution) -> list[float]:
    insights = solution.insights
    errors = []
    print("  at km   W' J   s/kJ DP   re-solves   error")
    for k in range(0, insights.distance_m.size, EVERY):
        at_m, speed, w = insights.distance_m[k], insights.dp_speed_mps[k], insights.dp_w_j[k]
        top = w if w + ENERGY_STEP_J > SUB_14.awc_j else w + ENERGY_STEP_J
        bottom = max(w - ENERGY_STEP_J, 0.0)
        times = [
            solve(course, PLAN_RIDER, SUB_14, from_distance_m=at_m, v0_mps=speed,
                  w0_j=energy).dp_time_s
            for energy in (bottom, top)
        ]  # fmt: skip
        finite = (times[0] - times[1]) / ((top - bottom) / 1000.0)
        error = insights.s_per_kj[k] / finite - 1.0
        errors.append(error)
        print(f"  {at_m / 1000:5.1f} {w:6.0f} {insights.s_per_kj[k]:9.3f} {finite:11.3f} "
              f"{100 * error:+6.2f} %")  # fmt: skip
    return errors


def power_errors(course, solution) -> list[float]:
    insights = solution.insights
    errors = []
    print("  km          s/W DP  re-solves   error")
    for start_m, end_m, saved in zip(
        insights.km_start_m, insights.km_end_m, insights.s_per_w, strict=True
    ):
        more, less = (
            dp_time_with_extra_power(course, PLAN_RIDER, SUB_14, extra_w=sign * POWER_STEP_W,
                                     from_m=start_m, to_m=end_m)
            for sign in (1.0, -1.0)
        )  # fmt: skip
        finite = (less - more) / (2.0 * POWER_STEP_W)
        error = saved / finite - 1.0
        errors.append(error)
        print(f"  {start_m / 1000:4.1f}–{end_m / 1000:4.1f} {saved:9.4f} {finite:10.4f} "
              f"{100 * error:+6.2f} %")  # fmt: skip
    return errors


def main() -> None:
    solve(plan_course("rolling", 1000.0), PLAN_RIDER, SUB_14, insights=True)  # compile
    worst = 0.0
    for kind in ("hilly", "steep"):
        course = plan_course(kind, 5000.0)
        solution = solve(course, PLAN_RIDER, SUB_14, insights=True)
        print(f"{course.name}, default preset, finish {solution.total_time_s:.1f} s")
        errors = energy_errors(course, solution) + power_errors(course, solution)
        worst = max(worst, float(np.max(np.abs(errors))))
        print(f"  worst {100 * np.max(np.abs(errors)):.2f} %, median "
              f"{100 * np.median(np.abs(errors)):.2f} % over {len(errors)} values")  # fmt: skip
    verdict = "meets" if worst <= TARGET else "misses"
    print(f"worst disagreement {100 * worst:.2f} % ({verdict} the 5 % target)")

    course = plan_course("rolling", 20000.0)
    plain_s, with_s = [], []
    for _ in range(3):  # interleaved: the machine is shared, so each kind sees the same load
        plain_s.append(best_of(1, lambda: solve(course, PLAN_RIDER, SUB_14)))
        with_s.append(best_of(1, lambda: solve(course, PLAN_RIDER, SUB_14, insights=True)))
    start = RiderState(distance_m=0.0, speed_mps=1.0, w_j=SUB_14.awc_j)
    asked = PacingProblem(course, PLAN_RIDER, SUB_14, STILL_AIR, None, start)
    problem = prepare_module._problem(asked, PRESETS["default"], None)
    plan = sweeps_module._plan(problem, 0.0, None)
    own_s = best_of(5, lambda: solving._insights(problem, plan))
    plain, more = min(plain_s), min(with_s)
    print(
        f"{course.name}: plain solve {plain:.3f} s, with insights {more:.3f} s (best of 3 "
        f"each, interleaved); ratio {more / plain:.3f}; the insights themselves "
        f"{1000 * own_s:.1f} ms (best of 5), {100 * own_s / plain:.2f} % of a plain solve"
    )


if __name__ == "__main__":
    main()
