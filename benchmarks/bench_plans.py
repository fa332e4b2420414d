"""Pacing plans: the time to build every format for a 40 km plan, and what segmenting costs.

The 40 km course is the tests' rolling kind (`tests/plan_courses.py`) running due north, so that
it has positions for GPX and the FIT course; Table II subject 14 at 70 kg. "build" is the
segmentation with the simulator rides (breakpoint programme, feasibility passes, W' top-up) and
then each of the nine segment files (`pacinglab.plans.files`); the time of each file alone is
printed after it. The FIT workout and the FIT course are then decoded by Garmin's SDK.
The cost table rides each plan in the accurate simulator against the full solution on the four
20 km course kinds, at the default count (one segment per 0.6 km) and half of it.

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_plans.py [repeats]
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
from garmin_fit_sdk import Decoder, Stream

from pacinglab.physics.parameters import Physiology
from pacinglab.plans import default_segment_count, segment_solution
from pacinglab.plans.files import SEGMENT_FORMAT_NAMES, plan_file
from pacinglab.solver.solve import solve

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from plan_courses import KINDS, PLAN_RIDER, plan_course, plan_problem
from timing import best_of

SUB_14 = Physiology(cp_w=242.0, awc_j=7841.0, recovery_a=0.0772, recovery_b_w=222.5,
                    alpha_per_s=0.0441)  # fmt: skip
METRES_PER_DEGREE = 111195.0


def build_all(solution, course) -> dict[str, str | bytes]:
    plan = segment_solution(solution, plan_problem(course, SUB_14))
    return {name: plan_file(name, plan, course) for name in SEGMENT_FORMAT_NAMES}


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    rolling = plan_course("rolling", 40000.0)
    latitude = 45.0 + rolling.distance_m / METRES_PER_DEGREE
    course = dataclasses.replace(
        rolling, latitude_deg=latitude, longitude_deg=np.full(latitude.size, 7.0)
    )
    solution = solve(course, PLAN_RIDER, SUB_14)
    build_all(solution, course)
    seconds = best_of(repeats, lambda: build_all(solution, course))
    files = build_all(solution, course)
    print(f"40 km rolling plan, {default_segment_count(40000.0)} segments at most, "
          f"{solution.power_w.size} steps: segmentation and all {len(files)} formats in "
          f"{1000 * seconds:.0f} ms (best of {repeats})")  # fmt: skip
    ride = plan_problem(course, SUB_14)
    plan = segment_solution(solution, ride)
    alone = best_of(repeats, lambda: segment_solution(solution, ride))
    print(f"  segmentation alone {1000 * alone:.0f} ms; each file (KiB, ms):")
    for name, text in files.items():
        each = best_of(repeats, lambda name=name: plan_file(name, plan, course))
        print(f"    {name:<14} {len(text) / 1024:>6.1f} KiB {1000 * each:>7.1f} ms")
    course_messages, course_errors = Decoder(
        Stream.from_byte_array(bytearray(files["fitcourse"]))
    ).read()
    print(f"FIT course decoded by Garmin's SDK: {len(course_errors)} errors, "
          f"{len(course_messages['record_mesgs'])} records, "
          f"{len(course_messages['course_point_mesgs'])} course points")  # fmt: skip
    decoder = Decoder(Stream.from_byte_array(bytearray(files["fit"])))
    messages, errors = decoder.read()
    print(f"FIT decoded by Garmin's SDK: {len(errors)} errors, "
          f"{len(messages['workout_step_mesgs'])} steps; the first three:")  # fmt: skip
    for step in messages["workout_step_mesgs"][:3]:
        print(f"  {step['wkt_step_name']:<22} {step['duration_type']} "
              f"{step['duration_distance']:.2f} m, {step['target_type']} "
              f"{step['custom_target_power_low'] - 1000}-"
              f"{step['custom_target_power_high'] - 1000} W (watts + 1000: "
              f"{step['custom_target_power_low']}-{step['custom_target_power_high']})")  # fmt: skip
    print()
    print(f"{'course':<14} {'N':>3} {'used':>4} {'cost s':>7} {'cost %':>7} {'W′ min J':>9}")
    for kind in KINDS:
        course = plan_course(kind, 20000.0)
        solution = solve(course, PLAN_RIDER, SUB_14)
        default = default_segment_count(20000.0)
        for count in (default, default // 2):
            plan = segment_solution(solution, plan_problem(course, SUB_14), segments=count)
            cost = plan.cost
            print(f"{course.name:<14} {count:>3} {len(plan.segments):>4} {cost.cost_s:>7.2f} "
                  f"{cost.cost_percent:>7.3f} {cost.min_w_j:>9.0f}")  # fmt: skip


if __name__ == "__main__":
    main()
