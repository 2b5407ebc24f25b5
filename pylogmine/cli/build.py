"""`pylogmine build`: create what is missing or stale of the views and build the stored tables match by match."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Optional

import typer

from .app import app, console, err_console, fail, open_workspace

if TYPE_CHECKING:
    from ..build import BuildReport
    from ..workspace import Workspace


def build_with_progress(ws: "Workspace", names: Iterable[str] | None = None,
                        log_ids: Iterable[str] | None = None) -> "BuildReport":
    """Build with one progress bar per stage (creating the views, then each stored table's matches)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from ..errors import DomainError, ViewError

    with Progress(TextColumn("{task.description:<28}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=err_console, transient=False, disable=not err_console.is_terminal) as progress:
        bars: dict[str, int] = {}

        def on_progress(stage: str, done: int, total: int) -> None:
            if stage not in bars:
                title = "create views" if stage == "views" else f"build {stage}"
                bars[stage] = progress.add_task(title, total=total)
            progress.update(bars[stage], completed=done, total=total)

        try:
            return ws.build(names, progress=on_progress, log_ids=log_ids)
        except (DomainError, ViewError) as error:
            raise fail(str(error))
        except KeyError as error:
            raise fail(str(error.args[0]))


@app.command("build")
def build_command(
    db: Path = typer.Option(..., "--db", help="DuckDB database file with ingested matches"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file (default: robocup)"),
    select: Optional[list[str]] = typer.Option(
        None, "--select", help="build only this view and what it reads (repeatable; default: every view)"),
) -> None:
    """(Re)build what is missing or stale: views, and the stored tables of every match that lacks them."""
    with open_workspace(db, domain=domain) as ws:
        report = build_with_progress(ws, select or None)
    built = ", ".join(f"{name} {report.rows.get(name, 0):,} rows" for name in report.matches)
    matches = max(report.matches.values(), default=0)
    console.print(f"{len(report.names)} relations, {len(report.created)} (re)created; {matches} match(es) built"
                  + (f": {built}" if built else "") + f" in {report.seconds:.1f} s", highlight=False, soft_wrap=True)
