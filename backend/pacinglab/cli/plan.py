"""`pacinglab plan`: a solve's result as a plan an athlete can ride, in the file a device takes."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from pacinglab.cli.output import EXIT_OK, jsonable, print_json, print_lines
from pacinglab.cli.parser import add_command
from pacinglab.errors import InputError
from pacinglab.text import clock_text, read_input_bytes, write_atomically

SEGMENT_FORMATS = (
    "segments-csv",
    "segments-json",
    "fit",
    "fitcourse",
    "gpx",
    "zwo",
    "erg",
    "mrc",
    "html",
    "strip",
)
"""`pacinglab.plans.files.SEGMENT_FORMAT_NAMES`, named here so that `--help` imports no NumPy."""

STEP_FORMATS = ("csv", "json")
"""The solution's own steps, as `GET /api/v1/solves/{id}/plan?format=csv|json` gives them."""

FORMATS = SEGMENT_FORMATS + STEP_FORMATS

SOLVE_HINT = "give the result.json that `pacinglab solve … -o result.json` (or --json) writes"


def read_solution_document(path: Path) -> dict[str, Any]:
    """The JSON document of a solve's result at `path`; InputError saying what the file is
    when it is something else (a course, an athlete file, not JSON at all)."""
    from pacinglab.io.file_kinds import describe_start, json_document, json_kind
    from pacinglab.solver.result import FORMAT_NAME

    data = read_input_bytes(path, kind="result file", hint=SOLVE_HINT)
    document = json_document(data)
    if document is None:
        raise InputError(f"{path} is not a JSON solution ({describe_start(data)}); {SOLVE_HINT}")
    if not isinstance(document, dict) or document.get("format") != FORMAT_NAME:
        kind = json_kind(document) or "a JSON document of another kind"
        raise InputError(f"{path} is {kind}, not a solve's result; {SOLVE_HINT}")
    return document


def _problem_or_physiology(args: argparse.Namespace, solution: Any) -> Any:
    """What the plan is ridden on: with --course, the solve's own problem (its recorded athlete
    and options, or --athlete with the recorded options, on the course given: the corner caps,
    the day and the start the solve kept); without it, only the athlete's physiology (the
    plan's times are then the solution's)."""
    from pacinglab.athlete_profile import load_athlete, parse_athlete, physiology_of
    from pacinglab.io.courses import read_course
    from pacinglab.solver.request import SolveRequest

    provenance = solution.provenance
    if args.athlete:
        athlete = load_athlete(args.athlete)
    elif provenance:
        athlete = parse_athlete(provenance["athlete"], source="the solve's recorded athlete")
    else:
        raise InputError(
            f"{args.solve} does not record the athlete it was solved for; give --athlete "
            "ATHLETE_JSON (the athlete file of the solve)"
        )
    options = dict((provenance or {}).get("options") or {})
    if not args.course:
        return physiology_of(athlete, max_power_w=options.get("max_power_w"))
    course = read_course(args.course)
    if provenance:
        if not args.athlete:
            return SolveRequest.from_provenance(course, provenance).problem
        SolveRequest.from_provenance(course, provenance)  # the course must be the one solved
    else:
        start = solution.start
        options = {
            "from_distance_m": float(start["distance_m"]),
            "v0_mps": float(start["v_mps"]),
            "w0_j": float(start["w_j"]),
            "elapsed_s": float(start.get("elapsed_s", 0.0)),
        }
    return SolveRequest.from_options(course, athlete, options).problem


def _step_file(fmt: str, document: dict[str, Any]) -> str:
    from pacinglab.solves.exports import plan_csv, plan_steps

    steps = plan_steps(document)
    if fmt == "csv":
        return plan_csv(steps)
    record = {"total_time_s": document["total_time_s"], "steps": steps}
    return json.dumps(jsonable(record), indent=2, allow_nan=False) + "\n"


def check_segments_flag(segments: int | None) -> None:
    """Refuse a `--segments` outside 1–MAX_PLAN_SEGMENTS (None: the default plan)."""
    from pacinglab.plans.segments import MAX_PLAN_SEGMENTS

    if segments is not None and not 1 <= segments <= MAX_PLAN_SEGMENTS:
        raise InputError(
            f"--segments is {segments}; give a whole number of segments from 1 to "
            f"{MAX_PLAN_SEGMENTS} (or leave it out for the fewest the road needs, at most one "
            "per 1.6 km)"
        )


def _cmd_plan(args: argparse.Namespace) -> int:
    from pacinglab.plans import segment_solution
    from pacinglab.plans.files import file_format, plan_file
    from pacinglab.solver.result import PacingSolution

    check_segments_flag(args.segments)
    if args.format in STEP_FORMATS and args.segments is not None:
        raise InputError(
            f"--format {args.format} writes the solution's own steps, which --segments does not "
            "change; choose segments-csv or segments-json for a segment table"
        )
    if args.format in SEGMENT_FORMATS and file_format(args.format).needs_course and not args.course:
        raise InputError(
            f"--format {args.format} draws the course (the route, or the elevation profile for "
            "html): give --course COURSE (the solved course)"
        )
    document = read_solution_document(Path(args.solve))
    solution = PacingSolution.from_dict(document, source=str(args.solve))
    if Path(args.output).is_dir():
        args.output = Path(args.output) / _file_name(args, solution)
    if args.format in STEP_FORMATS:
        write_atomically(args.output, _step_file(args.format, document))
        if args.json:
            print_json(
                {"output": str(args.output), "format": args.format, "steps": solution.power_w.size}
            )
        else:
            print(f"wrote {args.output}: {solution.power_w.size} steps ({args.format})")
        return EXIT_OK
    problem = _problem_or_physiology(args, solution)
    course_name = (solution.provenance.get("course") or {}).get("name") or ""
    plan = segment_solution(
        solution,
        problem,
        segments=args.segments,
        name=course_name,
        cost_curve=args.format == "segments-json",
    )
    course = getattr(problem, "course", None)
    write_atomically(args.output, plan_file(args.format, plan, course))
    notes = []
    if plan.cost is None:
        notes.append("give --course COURSE to ride the plan in the simulator and see its cost")
    if args.format in ("zwo", "mrc"):
        notes.append(f"powers are fractions of FTP = CP = {plan.critical_power_w:.0f} W")
    notes += plan.notes
    steps = _trainer_step_count(args.format, plan)
    if args.json:
        print_json({**_plan_report(args, plan, notes), "trainer_steps": steps})
        return EXIT_OK
    kind = args.format
    if steps is not None and steps != len(plan.segments):
        kind += f", {steps} steps: those under 30 s merged"
    print(
        f"wrote {args.output}: {len(plan.segments)} segments ({kind}), "
        f"{plan.length_m / 1000:.1f} km (km {plan.start_m / 1000:.1f}–{plan.end_m / 1000:.1f}), "
        f"predicted {plan.finish_statement()}"
    )
    if plan.cost is not None:
        cost = plan.cost
        print(
            f"ridden in the simulator on the solve's problem: {clock_text(cost.total_time_s)}, "
            f"{cost.cost_s:+.1f} s ({cost.cost_percent:+.2f} %) against the full solution; "
            f"lowest W' {cost.min_w_j:.0f} J"
        )
    print_lines(notes, "note: ")
    return EXIT_OK


def _file_name(args: argparse.Namespace, solution: Any) -> str:
    """The name of the file written into the folder `-o` names: `<athlete>_<course>_<kind>`,
    ASCII slugs of the athlete's name (the athlete file's, else the one the result records)
    and the course's, as the web service names downloads (`pacinglab.plans.names`)."""
    from pacinglab.athlete_profile import load_athlete
    from pacinglab.plans.files import file_format
    from pacinglab.plans.names import download_names

    provenance = solution.provenance or {}
    if args.athlete:
        athlete = load_athlete(args.athlete).name or ""
    else:
        athlete = (provenance.get("athlete") or {}).get("name") or ""
    course = (provenance.get("course") or {}).get("name") or ""
    kind = (
        f"steps.{args.format}" if args.format in STEP_FORMATS else file_format(args.format).suffix
    )
    return download_names(athlete, course, kind)[0]


def _trainer_step_count(fmt: str, plan: Any) -> int | None:
    """The steps a trainer file (zwo, erg, mrc) holds, its segments under 30 s merged; None
    for the other formats."""
    from pacinglab.plans.formats import trainer_steps

    return len(trainer_steps(plan)) if fmt in ("zwo", "erg", "mrc") else None


def _plan_report(args: argparse.Namespace, plan: Any, notes: list[str]) -> dict[str, Any]:
    """What `pacinglab plan` reports of a segmented plan, as JSON: the file, the segments, the
    stretch of course they cover (m), the predicted time (from the plan's start) and the full
    solution's, and, ridden in the simulator on the solve's problem, its cost against it."""
    cost = plan.cost
    return {
        "output": str(args.output),
        "format": args.format,
        "segments": len(plan.segments),
        "start_m": plan.start_m,
        "end_m": plan.end_m,
        "total_time_s": plan.total_time_s,
        "solution_time_s": plan.solution_time_s,
        "critical_power_w": plan.critical_power_w,
        "ridden": None
        if cost is None
        else {
            "total_time_s": cost.total_time_s,
            "cost_s": cost.cost_s,
            "cost_percent": cost.cost_percent,
            "min_w_j": cost.min_w_j,
        },
        "notes": notes,
    }


def register(commands: Any) -> None:
    """Add `pacinglab plan` to the command tree."""
    parser = add_command(
        commands,
        "plan",
        "A solve's result as a plan to ride: at most N segments (by default the fewest the "
        "road needs, none under 30 s, at most one per 1.6 km) chosen to lose the least time, "
        "each with a target, a range and a cue, written "
        "as a head unit's workout (fit) or course (fitcourse), for a trainer (zwo, erg, mrc), a "
        "route (gpx), a race card to print (html) or a top-tube strip (strip), or as a table "
        "(segments-csv, segments-json); csv and json are the solution's own steps.",
        "pacinglab plan --solve result.json --segments 20 --format zwo -o plan.zwo",
        _cmd_plan,
    )
    parser.add_argument(
        "--solve", required=True, metavar="RESULT_JSON", help="the result of `pacinglab solve -o`"
    )
    parser.add_argument("--segments", type=int, metavar="N", help="at most this many segments")
    parser.add_argument("--format", required=True, choices=FORMATS, help="the file to write")
    parser.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="where to write it: a file, or a folder to write <athlete>_<course>_<kind> in "
        "(the names as ASCII, as the web service names its downloads)",
    )
    parser.add_argument(
        "--course",
        metavar="COURSE",
        help="the solved course: ride the plan in the simulator for its times and cost, and "
        "draw the route (needed for gpx, fitcourse and html)",
    )
    parser.add_argument(
        "--athlete",
        metavar="ATHLETE_JSON",
        help="the athlete file, when the result does not record the athlete",
    )
    parser.add_argument(
        "--json", action="store_true", help="print what was written as JSON instead of words"
    )
