"""The terminal: consoles for stdout and stderr, wide tables into pipes, progress bars.

Tables and JSON go to stdout; progress, logs and warnings to stderr (the command-line
contract). The command layer prints through these, so that rich stays inside
:mod:`ssto_cli.report`.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

from rich.console import Console, RenderableType
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

__all__ = ["count_progress", "print_wide", "stderr_console", "stdout_console"]


def stdout_console() -> Console:
    """A console on stdout: no soft wrapping, no highlighting."""
    return Console(soft_wrap=False, highlight=False)


def stderr_console() -> Console:
    """A console on stderr (progress and logs).

    Into a file or a pipe (a log, ``2>&1 | tee``) a line stays one line, however long: rich
    would otherwise break it at 80 columns, the width it assumes there.
    """
    return Console(stderr=True, highlight=False, soft_wrap=not sys.stderr.isatty())


def print_wide(renderable: RenderableType) -> None:
    """Print to stdout; into a file or a pipe at the renderable's natural width, one line a row."""
    stdout = stdout_console()
    if not stdout.is_terminal:
        wide = stdout.options.update_width(10_000)
        stdout.width = max(stdout.width, stdout.measure(renderable, options=wide).maximum)
    stdout.print(renderable)


class CountProgress:
    """A bar of ``done / total`` on stderr, with lines printed above it."""

    def __init__(self, progress: Progress, total: int, description: str) -> None:
        self._progress = progress
        self._task = progress.add_task(description, total=total)

    def note(self, line: str) -> None:
        """Print ``line`` (plain text) above the bar, counting nothing."""
        self._progress.console.print(line, markup=False)

    def advance(self, line: str | None = None) -> None:
        """Count one more done, printing ``line`` (plain text) above the bar."""
        self._progress.advance(self._task)
        if line is not None:
            self._progress.console.print(line, markup=False)


@contextmanager
def count_progress(description: str, total: int) -> Iterator[CountProgress]:
    """A progress bar of ``total`` items on stderr, shown while the block runs."""
    progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TimeElapsedColumn(), console=stderr_console())
    bar = CountProgress(progress, total, description)
    with progress:
        yield bar
