"""Athlete files: create and check."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from pacinglab.cli.output import EXIT_OK, print_json
from pacinglab.cli.parser import add_command, add_group
from pacinglab.errors import InputError


def _cmd_athlete_init(args: argparse.Namespace) -> int:
    from pacinglab.athlete_profile import ATHLETE_NUMBERS, parse_athlete, save_athlete

    path = Path(args.output)
    if path.exists() and not args.force:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    values = {k: getattr(args, k) for k in ATHLETE_NUMBERS if getattr(args, k) is not None}
    if args.name:
        values["name"] = args.name
    profile = parse_athlete(values, source="athlete")
    save_athlete(profile, path)
    if args.json:
        print_json({"output": str(path), "athlete": profile.to_dict()})
    else:
        print(f"wrote {path}")
    return EXIT_OK


def _cmd_athlete_check(args: argparse.Namespace) -> int:
    from pacinglab.athlete_profile import load_athlete

    profile = load_athlete(args.file)
    if args.json:
        print_json(profile.to_dict())
    else:
        print(f"{args.file}: valid")
        for key, value in profile.to_dict().items():
            print(f"  {key:<24} {value}")
    return EXIT_OK


def register(commands: Any) -> None:
    """Add the athlete commands to the `pacinglab` command tree."""
    athlete_commands = add_group(
        commands, "athlete", "Create or check an athlete.json.", "Manage athlete files."
    )
    init = add_command(
        athlete_commands,
        "init",
        "Write a new athlete.json (physics defaults: 70 kg rider, 8 kg bike, CdA 0.32 m²).",
        "pacinglab athlete init -o athlete.json --cp-w 242 --awc-j 7841 --mass-kg 62",
        _cmd_athlete_init,
    )
    init.add_argument("-o", "--output", default="athlete.json", help="file to write")
    init.add_argument("--force", action="store_true", help="overwrite an existing file")
    init.add_argument("--name", help="athlete's name")
    init.add_argument(
        "--json", action="store_true", help="print the file written and the athlete as JSON"
    )
    from pacinglab.athlete_profile import ATHLETE_NUMBERS
    from pacinglab.ranges import range_text

    for key in ATHLETE_NUMBERS:
        flag = "--" + key.replace("_", "-")
        init.add_argument(flag, dest=key, type=float, help=range_text(key))
    check = add_command(
        athlete_commands,
        "check",
        "Validate an athlete.json and print it with its defaults filled in.",
        "pacinglab athlete check athlete.json",
        _cmd_athlete_check,
    )
    check.add_argument("file", metavar="ATHLETE_JSON")
    check.add_argument("--json", action="store_true", help="print JSON")
