"""The `pacinglab` command line.

Exit codes: 0 ok, 2 bad input (one line on stderr saying what is wrong and what to do),
1 internal error (one line; set PACINGLAB_DEBUG=1 for the traceback). Every command logs to
standard error as PACINGLAB_LOG_LEVEL and PACINGLAB_LOG_FORMAT say (`pacinglab.logs`).

Each command group is a module that registers its own sub-parsers beside its handlers;
`build_parser` puts them together in the order `pacinglab --help` lists them.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Sequence

from pacinglab import __version__
from pacinglab.cli import (
    athlete,
    calibrate,
    courses,
    operate,
    plan,
    protocol,
    ride,
    solve,
    validate,
    whatif,
    worker,
)
from pacinglab.cli.output import EXIT_INPUT, EXIT_INTERNAL, EXIT_OK
from pacinglab.cli.parser import Parser
from pacinglab.errors import InputError, ServiceError
from pacinglab.logs import configure_logging

COMMAND_GROUPS = (
    calibrate,
    courses,
    ride,
    validate,
    solve,
    whatif,
    plan,
    protocol,
    athlete,
    operate,
    worker,
)


def build_parser() -> argparse.ArgumentParser:
    """The whole command tree; every subcommand's --help ends with an example."""
    parser = Parser(
        prog="pacinglab",
        description="Calibrate a cyclist's fatigue and recovery models, analyse rides, plan "
        "the pacing, and run the web service.",
        epilog="Exit codes: 0 ok, 2 bad input, 1 internal error. "
        "Run `pacinglab COMMAND --help` for each command.",
    )
    parser.add_argument("--version", action="version", version=f"pacinglab {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for group in COMMAND_GROUPS:
        group.register(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `pacinglab` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "handler"):
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    try:
        log = operate.log_settings()
        configure_logging(log.log_level, log.log_format)
        return args.handler(args)
    except (InputError, ServiceError) as error:
        print(f"pacinglab: {error}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as error:
        if os.environ.get("PACINGLAB_DEBUG"):
            traceback.print_exc()
        print(
            f"pacinglab: internal error ({type(error).__name__}: {error}); "
            "set PACINGLAB_DEBUG=1 for details and report it",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
