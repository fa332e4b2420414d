"""The pieces every command group builds its sub-parsers from."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any, NoReturn

from pacinglab.cli.output import EXIT_INPUT


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake on one line, with where to look."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"{self.prog}: {message} (see `{self.prog} --help`)\n")


def add_command(
    subparsers: Any, name: str, help_text: str, example: str, handler: Callable[..., int]
) -> argparse.ArgumentParser:
    """A subcommand whose --help shows its description and ends with an example."""
    parser = subparsers.add_parser(
        name,
        help=help_text,
        description=help_text,
        epilog=f"example:\n  {example}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.set_defaults(handler=handler)
    return parser


def add_group(
    commands: Any, name: str, help_text: str, description: str, metavar: str = "ACTION"
) -> Any:
    """A command group (`pacinglab NAME ACTION`): the sub-parsers its actions are added to.

    Run without an action, the group prints its help on stderr and exits 2.
    """
    group = commands.add_parser(name, help=help_text, description=description)
    actions = group.add_subparsers(dest=f"{name}_command", metavar=metavar, parser_class=Parser)
    group.set_defaults(handler=lambda _args: missing_subcommand(group))
    return actions


def missing_subcommand(parser: argparse.ArgumentParser) -> int:
    """A command group run without its action: its help on stderr, exit 2."""
    parser.print_help(sys.stderr)
    return EXIT_INPUT
