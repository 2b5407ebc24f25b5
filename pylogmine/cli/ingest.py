"""`pylogmine ingest`: load match logs into a database."""

from __future__ import annotations

from pathlib import Path

import typer

from .app import app, console, err_console, fail, open_workspace

DB_OPTION = typer.Option(..., "--db", help="DuckDB database file (created if missing)")


@app.command()
def ingest(
    files: list[Path] = typer.Argument(..., help=".rcg/.rcl/.jsonl files, plain or .gz; paired by file stem"),
    db: Path = DB_OPTION,
    replace: bool = typer.Option(False, "--replace", help="reload matches that are already in the database"),
    lenient: bool = typer.Option(False, "--lenient", help="skip malformed lines (and report them) instead of failing"),
) -> None:
    """Load match logs, one transaction per match."""
    from ..ingest import IngestError, LogFormatError

    with open_workspace(db, must_exist=False) as ws:
        try:
            results = ws.ingest(files, replace=replace, lenient=lenient)
        except (LogFormatError, IngestError) as error:
            raise fail(str(error))
    for r in results:
        missing = f" (no {' and no '.join(r.missing)})" if r.missing else ""
        rows = ", ".join(f"{t} {n:,}" for t, n in r.rows.items() if t != "log")
        console.print(f"[bold]{r.stem}[/] {r.status}{missing}: {rows}", highlight=False)
        if r.skipped_lines:
            err_console.print(f"  skipped {len(r.skipped_lines)} bad lines, first:", highlight=False)
            for path, line, reason in r.skipped_lines[:5]:
                err_console.print(f"    {path}:{line}: {reason}", highlight=False)
