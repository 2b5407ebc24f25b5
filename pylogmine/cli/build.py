"""`pylogmine build`: create what is missing or stale of the views and build the stored tables match by match."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Optional

import typer

from .app import app, console, fail, open_workspace
from .progress import stage_bars

if TYPE_CHECKING:
    from ..build import BuildReport
    from ..workspace import Workspace


def build_with_progress(ws: "Workspace", names: Iterable[str] | None = None,
                        log_ids: Iterable[str] | None = None) -> "BuildReport":
    """Build with one progress bar per stage: creating the views, then each view's matches, then the commits."""
    from ..errors import DomainError, ViewError
    from ..progress import BUILD, prefixed

    with stage_bars() as bar:
        on_progress = prefixed(bar, BUILD)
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
