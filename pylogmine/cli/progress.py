"""Progress bars on stderr, drawn only when stderr is a terminal: a script, a pipe or `--json` output gets
nothing extra. The library reports (stage, done, total) through pylogmine.progress; this draws one bar a stage."""

from __future__ import annotations

from contextlib import contextmanager
from typing import TYPE_CHECKING, Callable, Iterator

from .app import err_console

if TYPE_CHECKING:
    from rich.progress import Progress as Bars

    from ..progress import Progress


def bars(transient: bool = False) -> "Bars":
    """A rich Progress on stderr, disabled unless stderr is a terminal (FORCE_TERMINAL=1 makes rich draw anyway)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn("{task.description:<28}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=err_console, transient=transient, disable=not err_console.is_terminal)


def stage_title(stage: str) -> str:
    """A bar's title for a library stage: a build's own stages (under pylogmine.progress.BUILD) say what they do."""
    from ..progress import BUILD, COMMIT, VIEWS

    return {BUILD + VIEWS: "create views", BUILD + COMMIT: "commit matches"}.get(stage, stage)


@contextmanager
def stage_bars(title: Callable[[str], str] = stage_title) -> Iterator["Progress"]:
    """A `progress(stage, done, total)` callable drawing one bar per stage, titled `title(stage)` (plain text)."""
    from rich.markup import escape

    with bars() as drawn:
        tasks: dict[str, int] = {}

        def on_progress(stage: str, done: float, total: int | None) -> None:
            if stage not in tasks:
                tasks[stage] = drawn.add_task(escape(title(stage)), total=total)
            drawn.update(tasks[stage], completed=done, total=total)

        yield on_progress
