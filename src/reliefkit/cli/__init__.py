"""The ``reliefkit`` command: one subcommand module each, chosen from an explicit list.

Every error a user can cause is one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: modules of reliefkit.cli, each with ``add_parser(subparsers)`` setting ``func`` on its parser
SUBCOMMANDS: tuple[str, ...] = ("methods", "sweep", "results", "report", "claims", "turntable",
                               "survey", "ops", "render", "compare", "materials", "demo",
                               "export_shader", "view", "bake", "web")


class CLIError(Exception):
    """A user error: printed as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, not the whole usage block
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="reliefkit",
        description="Per-pixel displacement methods, rendered and measured against an exact "
        "ground truth.",
        epilog="example: reliefkit methods",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"reliefkit {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                parser_class=_Parser)
    for name in SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CLIError, ValueError, OSError) as error:
        print(f"reliefkit: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reliefkit: interrupted", file=sys.stderr)
        return 130
