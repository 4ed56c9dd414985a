"""Progress of a sweep: a rich bar with the count, the failures and an ETA on a terminal, or the
caller's own callable(done, total, row)."""

from __future__ import annotations

import sys

from ..errors import InputError


class RichProgress:
    """A progress bar on stderr: cases done of the total, failures, elapsed time and ETA."""

    def __init__(self, title: str, total: int, done: int):
        # rich is imported here, when a bar is shown: it costs ~35 ms, and `import rotortrim`
        # (which imports this module) should not pay it
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._p = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                           TextColumn("cases {task.fields[failed]}"), TimeElapsedColumn(),
                           TextColumn("ETA"), TimeRemainingColumn(), transient=False)
        self._p.__enter__()
        self._task = self._p.add_task(title, total=total, completed=done, failed="")
        self._failed = 0

    def __call__(self, done: int, total: int, row: dict):
        self._failed += bool(row.get("error"))
        self._p.update(self._task, completed=done,
                       failed=f"({self._failed} failed)" if self._failed else "")

    def close(self):
        self._p.__exit__(None, None, None)


def make_progress(progress, title: str, total: int, done: int):
    """The reporter for ``progress``: None (a bar when stderr is a terminal), True, False, or a
    callable(done, total, row), returned as is."""
    if progress is None:
        progress = sys.stderr.isatty()
    if progress is True:
        return RichProgress(title, total, done)
    if progress is False:
        return None
    if callable(progress):
        return progress
    raise InputError("progress must be None, True, False or a callable(done, total, row)")
