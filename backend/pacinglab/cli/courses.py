"""Courses: inspect and export."""

from __future__ import annotations

import argparse
from typing import Any

from pacinglab.cli.output import EXIT_OK, print_json
from pacinglab.cli.parser import add_command, add_group


def add_smoothing_option(parser: argparse.ArgumentParser) -> None:
    """--smoothing-m: the Gaussian σ of the elevation cleaning (0: the file's profile)."""
    parser.add_argument(
        "--smoothing-m",
        type=float,
        default=50.0,
        metavar="M",
        help="elevation smoothing (Gaussian σ): 0, or 1–500 m; 0 takes the file's profile as given "
        "(default 50)",
    )


def read_course_file(path: str, smoothing_m: float) -> Any:
    """The course of the file at `path`, its elevation smoothed over `smoothing_m` (checked:
    InputError saying the range)."""
    from pacinglab.io.courses import read_course
    from pacinglab.physics.elevation import check_smoothing

    return read_course(path, smoothing_m=check_smoothing(smoothing_m))


def _cmd_course_info(args: argparse.Namespace) -> int:
    from pacinglab.physics.course import course_summary

    summary = course_summary(read_course_file(args.file, args.smoothing_m))
    if args.json:
        print_json(summary)
        return EXIT_OK
    print(f"{args.file}")
    print(f"  length        {summary['length_m'] / 1000:8.2f} km   ({summary['points']} points)")
    print(
        f"  climbing      {summary['climbing_m']:8.0f} m    "
        f"(raw {summary['raw_climbing_m']:.0f} m before cleaning)"
    )
    low, high = 100 * summary["min_grade"], 100 * summary["max_grade"]
    print(f"  grade         {low:+7.1f} % to {high:+.1f} %")
    descent, climb = summary["steepest_descent_100m"], summary["steepest_climb_100m"]
    print(f"  over 100 m    {100 * descent:+7.1f} % to {100 * climb:+.1f} %")
    for repair in summary["repairs"]:
        print(f"  repaired: {repair}")
    return EXIT_OK


def _cmd_course_export(args: argparse.Namespace) -> int:
    from pacinglab.io.courses import write_course

    course = read_course_file(args.file, args.smoothing_m)
    write_course(course, args.output, args.format)
    if args.json:
        print_json(
            {
                "output": str(args.output),
                "format": args.format,
                "length_m": course.length_m,
                "points": course.points,
            }
        )
        return EXIT_OK
    print(f"wrote {args.output} ({course.length_m / 1000:.2f} km, {course.points} points)")
    return EXIT_OK


def register(commands: Any) -> None:
    """Add the courses commands to the `pacinglab` command tree."""
    course_commands = add_group(
        commands, "course", "Import, inspect and export courses.", "Courses."
    )
    course_info = add_command(
        course_commands,
        "info",
        "Length, climbing (raw and cleaned), grades and repairs of a course "
        "(GPX, TCX, FIT, GeoJSON, CSV, or a ride).",
        "pacinglab course info stage.geojson --json",
        _cmd_course_info,
    )
    course_info.add_argument("file", metavar="FILE")
    course_info.add_argument("--json", action="store_true", help="print JSON")
    add_smoothing_option(course_info)
    export = add_command(
        course_commands,
        "export",
        "Write the cleaned course as CSV, GPX or GeoJSON.",
        "pacinglab course export stage.gpx --format csv -o stage.csv",
        _cmd_course_export,
    )
    export.add_argument("file", metavar="FILE")
    export.add_argument("--format", required=True, choices=["csv", "gpx", "geojson"])
    export.add_argument("-o", "--output", required=True, metavar="OUT")
    export.add_argument(
        "--json", action="store_true", help="print what was written as JSON instead of words"
    )
    add_smoothing_option(export)
