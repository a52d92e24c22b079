"""Progress for long work, always on stderr: a rich bar on a terminal, plain lines when asked for
elsewhere (a log file), nothing otherwise.

``enabled=None`` (the default everywhere) shows progress only when stderr is a terminal; ``True``
shows it anyway (lines, one per step, where there is no terminal); ``False`` never.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

Advance = Callable[..., None]


def _console() -> Console:
    return Console(stderr=True)


@contextlib.contextmanager
def progress(description: str, total: int, *, enabled: bool | None = None,
             transient: bool = True) -> Iterator[Advance]:
    """Yield ``advance(label=None)``, to be called once per finished step of ``total``."""
    console = _console()
    show = console.is_terminal if enabled is None else enabled
    if not show or total <= 0:
        yield lambda label=None: None
        return
    if not console.is_terminal:
        done = 0

        def line(label: str | None = None) -> None:
            nonlocal done
            done += 1
            print(f"{description}: {done}/{total} {label or ''}".rstrip(), file=sys.stderr,
                  flush=True)

        yield line
        return
    bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), TimeRemainingColumn(), console=console,
                   transient=transient)
    with bar:
        task = bar.add_task(description, total=total)

        def advance(label: str | None = None) -> None:
            bar.update(task, advance=1, description=label or description)

        yield advance


@contextlib.contextmanager
def status(message: str, *, enabled: bool | None = None) -> Iterator[None]:
    """A spinner with ``message`` on stderr while the block runs (one line without a terminal,
    when asked)."""
    console = _console()
    show = console.is_terminal if enabled is None else enabled
    if not show:
        yield
    elif console.is_terminal:
        with console.status(message):
            yield
    else:
        print(f"reliefkit: {message}", file=sys.stderr, flush=True)
        yield
