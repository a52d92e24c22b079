"""The ``reliefkit`` command: one subcommand module each, chosen from an explicit list.

Every error a user can cause is one line on stderr and exit code 2, never a traceback. What the
library warns about (an input it rescaled, a deprecated name, a setting that gives noise) is one
line on stderr too, each message once; a closed output pipe ends the command quietly.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
import warnings
from collections.abc import Iterator, Sequence

from .._notes import Note

#: modules of reliefkit.cli, each with ``add_parser(subparsers)`` setting ``func`` on its parser
SUBCOMMANDS: tuple[str, ...] = ("methods", "sweep", "results", "report", "claims", "turntable",
                               "survey", "ops", "render", "compare", "materials", "demo",
                               "export_shader", "view", "bake", "web", "tune")
#: the exit code of a command whose reader closed the pipe (128 + SIGPIPE, as a shell reports)
BROKEN_PIPE = 141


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


#: the messages :func:`say` printed during this command
_SAID: set[str] = set()


def say(kind: str, message: str) -> None:
    """Print ``reliefkit: KIND: message`` on stderr, once per message in a command."""
    line = " ".join(str(message).split())  # one line, whatever the message held
    if line in _SAID:
        return
    _SAID.add(line)
    print(f"reliefkit: {kind}: {line}", file=sys.stderr)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    say("note" if issubclass(category, Note) else "warning", str(message))


@contextlib.contextmanager
def _one_line_warnings() -> Iterator[None]:
    _SAID.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("always")  # ``say`` keeps each message to once
        warnings.showwarning = _show_warning
        yield


def _message(error: BaseException) -> str:
    """An error's text for the one line: an OSError as ``file: reason``, never ``[Errno n]``."""
    if isinstance(error, OSError) and error.strerror:
        return f"{error.filename}: {error.strerror}" if error.filename else error.strerror
    return str(error) or type(error).__name__


def _quiet_stdout() -> None:
    # the reader is gone: point stdout at /dev/null so the interpreter's last flush is silent
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # a replaced stdout (tests) has no descriptor to point
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    with _one_line_warnings():
        try:
            try:
                parser = build_parser()
                args = parser.parse_args(argv)
                return int(args.func(args) or 0)
            finally:
                sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        except BrokenPipeError:
            _quiet_stdout()
            return BROKEN_PIPE
        except (CLIError, ValueError, OSError) as error:
            print(f"reliefkit: error: {_message(error)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("reliefkit: interrupted", file=sys.stderr)
            return 130
