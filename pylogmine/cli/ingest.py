"""`pylogmine ingest`: load match logs into a database, then build the views for the matches it loaded."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import app, console, err_console, fail, open_workspace

DB_OPTION = typer.Option(..., "--db", help="DuckDB database file (created if missing)")


@app.command()
def ingest(
    files: list[Path] = typer.Argument(..., help=".rcg/.rcl/.jsonl files, plain or .gz; paired by file stem"),
    db: Path = DB_OPTION,
    replace: bool = typer.Option(False, "--replace", help="reload matches that are already in the database"),
    lenient: bool = typer.Option(False, "--lenient", help="skip malformed lines (and report them) instead of failing"),
    no_build: bool = typer.Option(False, "--no-build", help="only load: leave the views to `pylogmine build`"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file the build uses (default: robocup)"),
) -> None:
    """Load match logs, one transaction per match, then build the views for the new matches."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from ..ingest import IngestError, LogFormatError
    from ..ingest.load import group_by_match

    try:
        matches = group_by_match(files)
    except LogFormatError as error:
        raise fail(str(error))
    with open_workspace(db, must_exist=False, domain=domain) as ws:
        results = []
        with Progress(TextColumn("{task.description:<28}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=err_console, transient=False) as progress:
            bar = progress.add_task("ingest", total=len(matches))
            for match in matches.values():  # one match at a time, so the bar moves
                try:
                    results += ws.ingest(list(match.values()), replace=replace, lenient=lenient)
                except (LogFormatError, IngestError) as error:
                    progress.stop()
                    raise fail(str(error))
                progress.advance(bar)
        for r in results:
            missing = f" (no {' and no '.join(r.missing)})" if r.missing else ""
            rows = ", ".join(f"{t} {n:,}" for t, n in r.rows.items() if t != "log")
            console.print(f"[bold]{r.stem}[/] {r.status}{missing}: {rows}", highlight=False)
            if r.skipped_lines:
                err_console.print(f"  skipped {len(r.skipped_lines)} bad lines, first:", highlight=False)
                for path, line, reason in r.skipped_lines[:5]:
                    err_console.print(f"    {path}:{line}: {reason}", highlight=False)
        if no_build:
            err_console.print(f"views not built: run `pylogmine build --db {db}`", highlight=False, soft_wrap=True)
            return
        from .build import build_with_progress

        report = build_with_progress(ws, log_ids=[r.log_id for r in results])
    matches = max(report.matches.values(), default=0)
    err_console.print(f"built {matches} match(es) in {report.seconds:.1f} s", highlight=False)
