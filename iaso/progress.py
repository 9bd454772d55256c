"""Progress of long offline work, reported by the work and drawn by the command line.

Library functions that take a while accept ``progress: Report | None``, a callable
``progress(done, total, what)`` they call as they go (``what`` names the stage, e.g.
``"pose cam1.mp4"``; a new ``what`` starts a new bar; a ``total`` of 0 when it is not known
beforehand). They never draw anything themselves.
`ProgressBar` draws the reports as rich progress bars on stderr, and nothing at all under
``-q`` or when stderr is not a terminal (`for_command`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import IO, Any

#: ``progress(done, total, what)``: ``done`` of ``total`` steps of the stage ``what``.
Report = Callable[[int, int, str], None]


def no_progress(done: int, total: int, what: str) -> None:
    """A `Report` that ignores everything (the default of library functions)."""


class ProgressBar:
    """Draws `Report` calls as progress bars (rich) while used as a context manager.

    Parameters
    ----------
    enabled : bool
        False draws nothing (and imports nothing).
    file : text stream, optional
        Where to draw (default ``sys.stderr`` when entered).
    """

    def __init__(self, *, enabled: bool, file: IO[str] | None = None) -> None:
        self.enabled = enabled
        self._file = file
        self._progress: Any = None
        self._tasks: dict[str, Any] = {}

    def __enter__(self) -> ProgressBar:
        if self.enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            console = Console(file=self._file or sys.stderr, force_terminal=True)
            self._progress = Progress(TextColumn("{task.description}"), BarColumn(),
                                      MofNCompleteColumn(), TimeRemainingColumn(),
                                      console=console, transient=True)
            self._progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
        self._tasks.clear()

    def __call__(self, done: int, total: int, what: str) -> None:
        if self._progress is None:
            return
        known = total if total > 0 else None  # rich: a bar without an end
        task = self._tasks.get(what)
        if task is None:
            task = self._tasks[what] = self._progress.add_task(what, total=known)
        self._progress.update(task, completed=done, total=known)


def for_command(quiet: bool, file: IO[str] | None = None) -> ProgressBar:
    """The bar a command draws: none under ``-q`` or when ``file`` (stderr) is not a
    terminal."""
    stream = file or sys.stderr
    return ProgressBar(enabled=not quiet and stream.isatty(), file=stream)
