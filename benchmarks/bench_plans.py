"""Pacing plans: the time to build every format for a 40 km plan, and what segmenting costs.

The 40 km course is the tests' rolling kind (`tests/support/plan_courses.py`) running due north,
so that it has positions for GPX and the FIT course; Table II subject 14 at 70 kg. "build" is the
segmentation with the simulator rides (breakpoint programme, feasibility passes, W' top-up) and
then each of the nine segment files (`pacinglab.plans.files`); the time of each file alone is
printed after it. The FIT workout and the FIT course are then decoded by Garmin's SDK.

The cost table rides each plan on its solve's problem (corner caps, start state, the power
limit held) against the full solution of the same run, the baseline: the generated rolling,
hilly and steep 20 km courses (70 kg) and, where /work/shared/data is present, the four Tour
de France time trials (subject 14 at 62 kg, `default` preset, corner caps on). For the default
plan and for 10 segments it prints the segments, the shortest segment's riding time (the start
excepted), the segments per 1.6 km of course, the cost in % of the solution's time, and
the plan as downloaded ridden as written (limit not held): its segments CSV read back by the
reader of `pacinglab simulate --plan` (targets and freewheel stretches to the file's 0.1 W and
0.1 m), its lowest W' balance (min W J) and whether it stays within CP + alpha·w with W' ≥ 0.
The cost curve is the seconds lost by the plans of 5, 8, 10, 12, 15, 20 and 25 segments, of the
most a default plan may have (one per 1.6 km) and of the default plan ("-" where a course
allows fewer).

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_plans.py [repeats]
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
from garmin_fit_sdk import Decoder, Stream

from pacinglab.io.plans import parse_power_plan
from pacinglab.physics.parameters import Physiology
from pacinglab.plans import default_segment_count, segment_solution
from pacinglab.plans.edits import EditedSegment, check_edit, edited_plan, ride_edit
from pacinglab.plans.files import SEGMENT_FORMAT_NAMES, plan_file
from pacinglab.plans.formats import segments_csv
from pacinglab.plans.segments import COST_CURVE_COUNTS
from pacinglab.solver.solve import solve

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from support.plan_courses import PLAN_RIDER, plan_course, plan_problem
from timing import best_of

SUB_14 = Physiology(cp_w=242.0, awc_j=7841.0, recovery_a=0.0772, recovery_b_w=222.5,
                    alpha_per_s=0.0441)  # fmt: skip
METRES_PER_DEGREE = 111195.0
TOUR_FOLDER = Path(__file__).resolve().parents[2] / "shared" / "data" / "courses"
CURVE_COUNTS = COST_CURVE_COUNTS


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
    edit = [EditedSegment(s.start_m, s.end_m, s.power_w) for s in plan.segments]
    preview = best_of(repeats, lambda: ride_edit(ride, check_edit(edit, 0.0, 40000.0), 1.0))
    print(f"  an edit of its {len(edit)} segments ridden (plan/preview) in "
          f"{1000 * preview:.0f} ms (target <= 500 ms, ratio {preview / 0.5:.2f}; "
          f"{preview / alone:.2f} × the segmentation's time)")  # fmt: skip
    checked = check_edit(edit, 0.0, 40000.0)
    saved = best_of(repeats, lambda: edited_plan(solution, ride, checked))
    print(
        f"  the same edit saved as a plan (PUT …/plan: ridden as written, then with the "
        f"limit held) in {1000 * saved:.0f} ms (ratio {saved / preview:.2f} × the preview)"
    )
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
    cost_table(plan_cases())


def plan_cases():
    """(name, solution, problem) of each course of the cost table (module docstring)."""
    for kind in ("rolling", "hilly", "steep"):
        course = plan_course(kind, 20000.0)
        yield course.name, solve(course, PLAN_RIDER, SUB_14), plan_problem(course, SUB_14)
    if not TOUR_FOLDER.is_dir():
        print(f"({TOUR_FOLDER} is absent: the Tour de France courses are left out)")
        return
    from pacinglab.athlete_profile import AthleteProfile
    from pacinglab.io.courses import read_course
    from pacinglab.seed import SUBJECT_14_PROFILE
    from pacinglab.solver.request import SolveRequest

    for path in sorted(TOUR_FOLDER.glob("*.geojson")):
        course = read_course(path)
        request = SolveRequest.from_options(
            course, AthleteProfile(**SUBJECT_14_PROFILE), {}
        ).validate()
        yield path.stem.split("_ITT_")[-1], request.solve(), request.problem


def shortest_s(plan) -> float:
    """The shortest segment's riding time in the plan's ride, the start excepted."""
    times = [0.0] + [segment.end_time_s for segment in plan.segments]
    return min(
        end - begin
        for segment, begin, end in zip(plan.segments, times[:-1], times[1:], strict=True)
        if segment.kind != "start"
    )


def downloaded_ride(plan, problem):
    """The plan's segments CSV, read back as `pacinglab simulate --plan` reads it, ridden as
    written on the solve's problem (the limit not held)."""
    read = parse_power_plan(segments_csv(plan), source="segments.csv")
    return problem.ride(read.power_plan(problem.end_m), enforce_power_limit=False)


def rideable(ridden) -> bool:
    """Within CP + alpha·w all the way to the finish, W' ≥ 0."""
    return ridden.finished and not ridden.violations and ridden.min_w_j >= 0.0


def cost_table(cases) -> None:
    curves = []
    print(f"{'course':<34} {'plan':>7} {'segs':>4} {'short s':>7} {'per 1.6':>7} "
          f"{'cost %':>7} {'min W J':>9} {'ride ok':>7}")  # fmt: skip
    for name, solution, problem in cases:
        default = segment_solution(solution, problem, cost_curve=True)
        ten = segment_solution(solution, problem, segments=10)
        for label, plan in (("default", default), ("10", ten)):
            per = len(plan.segments) * 1600.0 / problem.length_m
            ridden = downloaded_ride(plan, problem)
            print(f"{name:<34} {label:>7} {len(plan.segments):>4} {shortest_s(plan):>7.1f} "
                  f"{per:>7.2f} {plan.cost.cost_percent:>7.3f} {ridden.min_w_j:>9.0f} "
                  f"{'yes' if rideable(ridden) else 'NO':>7}")  # fmt: skip
        lost = {point["segments"]: point["seconds_lost"] for point in default.cost_curve}
        curves.append((name, len(default.segments), default_segment_count(problem.length_m), lost))
    print()
    print("seconds lost against the full solution, by segments (the default's count after it)")
    print(f"{'course':<34}" + "".join(f"{n:>7}" for n in CURVE_COUNTS) + f"{'most':>11}"
          f"{'default':>12}")  # fmt: skip
    for name, used, most, lost in curves:
        cells = "".join(f"{lost[n]:>7.1f}" if n in lost else f"{'-':>7}" for n in CURVE_COUNTS)
        print(f"{name:<34}{cells}{lost[most]:>6.1f} ({most:>2}){lost[used]:>7.1f} ({used:>2})")


if __name__ == "__main__":
    main()
