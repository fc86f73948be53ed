"""The ``tlac`` command: one sub-command per module of this package.

Bad input ends with a one-line message naming the field and the allowed values, exit code 2,
no traceback. Sub-commands from other packages (the dashboard's ``tlac app``) plug in through
the ``tlac.commands`` entry-point group, so tlac_core never imports them.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib.metadata import entry_points

from tlac_core.schema import ConfigError

#: Built-in sub-command modules; each has ``add_parser(subparsers)``.
COMMANDS = ("wind", "steady", "simulate", "runs", "calibrate", "check", "report", "sweep")


class CliError(Exception):
    """A user error found by a command (exit code 2)."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tlac",
        description="Turbulence-based load alleviation control workbench (DTU 10 MW, IEC DLC 1.2/1.3).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"tlac_core.cli.{name}").add_parser(sub)
    for ep in entry_points(group="tlac.commands"):
        ep.load()(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (ConfigError, CliError) as err:
        print(f"tlac {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"tlac {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
