"""A progress bar that appears only when the work lasts: on stderr, on a terminal, after a delay."""

from __future__ import annotations

import sys
import time
from types import TracebackType


class LazyProgress:
    """A rich progress bar for one task that shows itself once ``delay`` seconds have passed.

    Work that ends sooner prints nothing; a bar never goes to a stream that is not a terminal
    (unless ``force``), so pipes and logs stay clean.

    Parameters
    ----------
    description : str
        What is being done (``"cone map"``).
    total : float
        Units of work in all.
    enabled : bool
        False: never show.
    delay : float
        Seconds before the bar appears.
    force : bool
        Show it even when stderr is not a terminal.
    """

    def __init__(self, description: str, total: float, *, enabled: bool = True,
                 delay: float = 1.0, force: bool = False) -> None:
        self.description = description
        self.total = total
        self.enabled = enabled and (force or sys.stderr.isatty())
        self.delay = delay
        self.done = 0.0
        self._start = time.perf_counter()
        self._bar = None
        self._task = None

    def __enter__(self) -> LazyProgress:
        self._start = time.perf_counter()
        return self

    def advance(self, amount: float = 1.0) -> None:
        self.done += amount
        if not self.enabled:
            return
        if self._bar is None and time.perf_counter() - self._start >= self.delay:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                 TextColumn("{task.percentage:>3.0f}%"), TimeElapsedColumn(),
                                 console=Console(stderr=True), transient=True)
            self._bar.start()
            self._task = self._bar.add_task(self.description, total=self.total)
        if self._bar is not None:
            self._bar.update(self._task, completed=self.done)

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
