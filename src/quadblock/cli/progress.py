"""The command line's side of :mod:`quadblock.progress`: a bar on stderr, and stage times.

On a terminal each stage shows as a spinner with its name and the time it has run; the bar
disappears when the command ends, so that only the results stay. ``--quiet`` shows nothing,
``--verbose`` adds one line per finished stage with its wall time, on a terminal or not.
"""

from __future__ import annotations

import sys

from rich.console import Console
from rich.progress import (
    BarColumn,
    Progress,
    SpinnerColumn,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
)

from quadblock.progress import StageEvent


def terminal_bar(console: Console, *columns, quiet: bool) -> Progress | None:
    """A rich bar of ``columns`` on ``console`` that goes away when it stops; None when
    ``quiet`` or off a terminal, where a bar would be noise in a log."""
    if quiet or not console.is_terminal:
        return None
    return Progress(*columns, console=console, transient=True)


class StageBar:
    """A progress callback that draws the stages of one command.

    Parameters
    ----------
    stages : sequence of str
        The stages the command goes through, for the "k/n" count (a repeated stage, as the
        partition of a next layout, counts once).
    quiet, verbose : bool
    stream : text file, default sys.stderr
    terminal : bool, optional
        Whether ``stream`` is a terminal (default: ask it); the bar is drawn only on one.

    Use it as a context manager around the work, and pass it as ``progress=``.
    """

    def __init__(self, stages, *, quiet=False, verbose=False, stream=None, terminal=None):
        self.stages = tuple(stages)
        self.verbose = verbose and not quiet
        self.console = Console(file=stream or sys.stderr, force_terminal=terminal)
        self._progress = terminal_bar(
            self.console,
            SpinnerColumn(),
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("{task.completed}/{task.total}"),
            TimeElapsedColumn(),
            quiet=quiet,
        )
        self._task: TaskID | None = None
        self._done: set[str] = set()

    def __enter__(self) -> StageBar:
        if self._progress is not None:
            self._progress.start()
            self._task = self._progress.add_task("starting", total=len(self.stages))
        return self

    def __exit__(self, *exc) -> None:
        if self._progress is not None:
            self._progress.stop()

    def __call__(self, event: StageEvent) -> None:
        if self._progress is not None and self._task is not None:
            if event.finished:
                self._done.add(event.stage)
            what = f"{event.stage} {event.detail}".strip()
            self._progress.update(
                self._task,
                description=what,
                completed=len(self._done & set(self.stages)),
            )
        if event.finished and self.verbose:
            detail = f"  ({event.detail})" if event.detail else ""
            self.console.print(
                f"  {event.stage:<14s}{event.seconds:9.3f} s{detail}", highlight=False, markup=False
            )
