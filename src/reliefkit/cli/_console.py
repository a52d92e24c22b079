"""The console the commands print their tables on (rich, stdout)."""

from __future__ import annotations

from rich.console import Console as RichConsole


class Console(RichConsole):
    """A rich console whose closed pipe (``reliefkit methods | head``) raises
    :class:`BrokenPipeError` for :func:`reliefkit.cli.main` to end quietly, as every other
    write does, instead of rich's own exit."""

    def on_broken_pipe(self) -> None:
        self.quiet = True  # nothing more is written to the closed pipe
        raise BrokenPipeError
