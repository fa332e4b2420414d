"""`pacinglab protocol`: the lab tests that calibrate the models, as trainer workouts."""

from __future__ import annotations

import argparse
from typing import Any

from pacinglab.cli.output import EXIT_OK, print_json, print_lines
from pacinglab.cli.parser import add_command
from pacinglab.text import write_atomically

PROTOCOL_NAMES = ("3mt", "interval", "ramp")
PROTOCOL_FORMATS = ("fit", "zwo", "erg", "mrc")
RECOVERY_POWERS = ("80w", "0.9get", "midway")
RECOVERY_MINUTES = (2, 6, 15)
"""The names of `pacinglab.plans.lab_workouts`, here so that `--help` imports no NumPy."""


def _cmd_protocol(args: argparse.Namespace) -> int:
    from pacinglab.athlete_profile import load_athlete
    from pacinglab.plans.lab_workouts import protocol_file, protocol_for

    athlete = load_athlete(args.athlete)
    protocol = protocol_for(
        args.name,
        cp_w=athlete.cp_w,
        awc_j=athlete.awc_j,
        p_get_w=athlete.p_get_w,
        recovery=args.recovery,
        recovery_min=args.recovery_min,
        recovery_a=athlete.recovery_a,
        recovery_b_w=athlete.recovery_b_w,
    )
    write_atomically(args.output, protocol_file(protocol, args.format))
    steps = protocol.steps_for(args.format)
    total_s = protocol.total_s_for(args.format)
    notes = list(protocol.warnings)
    if args.name == "interval":
        notes.append(
            "one of nine interval tests, ridden at least 24 h apart: --recovery "
            f"{'|'.join(RECOVERY_POWERS)} and --recovery-min "
            f"{'|'.join(str(m) for m in RECOVERY_MINUTES)}"
        )
    if args.format in ("zwo", "mrc"):
        notes.append(f"powers are fractions of FTP = CP = {protocol.critical_power_w:.0f} W")
    if args.json:
        print_json(
            {
                "output": str(args.output),
                "protocol": args.name,
                "format": args.format,
                "title": protocol.title,
                "steps": len(steps),
                "total_s": total_s,
                "critical_power_w": protocol.critical_power_w,
                "notes": notes,
            }
        )
        return EXIT_OK
    print(
        f"wrote {args.output}: {protocol.title}, {len(steps)} steps, "
        f"{total_s / 60:.1f} min ({args.format})"
    )
    print_lines(notes, "note: ")
    return EXIT_OK


def register(commands: Any) -> None:
    """Add `pacinglab protocol` to the command tree."""
    parser = add_command(
        commands,
        "protocol",
        "A calibration test for an athlete as a trainer workout: the 3-minute all-out test "
        "(3mt), one of the paper's nine interval tests (interval: 10 min warm-up, 2 min at "
        "CP + AWC/240, a recovery, 3 min all-out; 0.9get and midway need p_get_w in the "
        "athlete file) or a ramp test (ramp: 1-min steps of 25 W, to exhaustion), as a FIT "
        "workout (fit) or for a trainer (zwo, erg, mrc; ZWO and MRC powers are fractions of "
        "FTP = CP). ERG and MRC set the trainer's power and cannot hold an all-out effort: "
        "3mt and interval are refused in them.",
        "pacinglab protocol interval --athlete athlete.json --recovery 0.9get --recovery-min 6 "
        "--format zwo -o interval.zwo",
        _cmd_protocol,
    )
    parser.add_argument("name", choices=PROTOCOL_NAMES, help="the test")
    parser.add_argument("--athlete", required=True, metavar="ATHLETE_JSON", help="the athlete")
    parser.add_argument("--format", required=True, choices=PROTOCOL_FORMATS, help="the file")
    parser.add_argument("-o", "--output", required=True, metavar="OUT", help="where to write it")
    parser.add_argument(
        "--recovery",
        choices=RECOVERY_POWERS,
        default="80w",
        help="interval: the recovery power, 80 W, 0.9·P_GET or midway between P_GET and CP "
        "(default 80w; 0.9get and midway need p_get_w in the athlete file)",
    )
    parser.add_argument(
        "--recovery-min",
        type=int,
        choices=RECOVERY_MINUTES,
        default=2,
        help="interval: the recovery's minutes (default 2)",
    )
    parser.add_argument(
        "--json", action="store_true", help="print what was written as JSON instead of words"
    )
