"""What-ifs: the seconds gained or lost by small changes of the athlete or the day."""

from __future__ import annotations

import argparse
from typing import Any

from pacinglab.cli.output import EXIT_OK, print_json, print_lines
from pacinglab.cli.parser import add_command
from pacinglab.cli.ride import add_ride_options, ride_request
from pacinglab.errors import InputError
from pacinglab.text import clock_text


def _cmd_whatif(args: argparse.Namespace) -> int:
    from pacinglab.io.courses import read_course
    from pacinglab.solver.sensitivity import DEFAULT_CHANGES, base_values, parse_change, what_if

    if args.stray:
        raise InputError(_stray_message(args.stray, args.vary or []))
    changes = args.vary or list(DEFAULT_CHANGES)
    for spec in changes:
        parse_change(spec)  # a bad KEY=CHANGE is refused before the course is read
    course = read_course(args.course)
    request = ride_request(args, course)
    table = what_if(request, changes)
    if args.json:
        print_json(table.to_dict())
        return EXIT_OK
    print(
        f"what-ifs on {args.course} ({request.preset} grid): base {clock_text(table.base_time_s)} "
        f"({table.base_time_s:.1f} s); {len(table.rows)} changes in {table.table_s:.1f} s"
    )
    print(f"{'parameter':<20} {'change':>7} {'value':>10} {'time':>9} {'gain/loss s':>11}")
    for row in table.rows:
        print(
            f"{row.parameter:<20} {row.change:>7} {row.value:>10.5g} "
            f"{clock_text(row.total_time_s):>9} {row.delta_s:>+11.1f}"
        )
    print_lines(table.worth_lines(base_values(request)))
    print_lines(table.notes(), "note: ")
    return EXIT_OK


def _stray_message(stray: list[str], vary: list[str]) -> str:
    """What to do with words after the flags: each change is a --vary of its own."""
    words = " ".join(stray)
    if all("=" in word for word in stray):
        flags = " ".join(f"--vary {change}" for change in [*vary, *stray])
        return f"{words}: --vary takes one KEY=CHANGE; repeat --vary for each change ({flags})"
    return f"{words}: whatif takes no such argument; give each change as --vary KEY=CHANGE"


def register(commands: Any) -> None:
    """Add the what-if command to the `pacinglab` command tree."""
    parser = add_command(
        commands,
        "whatif",
        "What small changes are worth: the optimal finish time with each athlete number or the "
        "headwind changed, against the base (without --vary: 2 percent either way of cda_m2, "
        "mass_kg, cp_w, awc_j, crr, air_density_kg_m3 and ±1 m/s of headwind_mps).",
        "pacinglab whatif --course stage.gpx --athlete athlete.json --vary cda_m2=-2% "
        "--vary mass_kg=-1",
        _cmd_whatif,
    )
    add_ride_options(parser, course=True)
    parser.add_argument(
        "--vary",
        action="append",
        metavar="KEY=CHANGE",
        help="an athlete-file key or headwind_mps and its change: a percentage (-2%%, +5%%) or "
        "a step in the key's unit (mass_kg=-1); one per --vary, repeat it for more rows",
    )
    parser.add_argument("stray", nargs="*", help=argparse.SUPPRESS)
    parser.add_argument("--preset", default="default", help="grid: paper, default or fine")
    parser.add_argument("--json", action="store_true", help="print JSON")
