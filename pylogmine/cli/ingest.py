"""`pylogmine ingest`: load match logs into a database."""

from __future__ import annotations

from pathlib import Path

import typer

from .app import app, open_workspace, print_plain

DB_OPTION = typer.Option(..., "--db", help="DuckDB database file (created if missing)")


@app.command()
def ingest(
    files: list[Path] = typer.Argument(..., help=".rcg/.rcl/.jsonl files, plain or .gz; paired by file stem"),
    db: Path = DB_OPTION,
    replace: bool = typer.Option(False, "--replace", help="reload matches that are already in the database"),
    lenient: bool = typer.Option(False, "--lenient", help="skip malformed lines (and report them) instead of failing"),
) -> None:
    """Load match logs, one transaction per match."""
    with open_workspace(db, must_exist=False) as ws:
        results = ws.ingest(files, replace=replace, lenient=lenient)
    for r in results:
        missing = f" (no {' and no '.join(r.missing)})" if r.missing else ""
        rows = ", ".join(f"{t} {n:,}" for t, n in r.rows.items() if t != "log")
        print_plain(f"{r.stem} {r.status}{missing}: {rows}")
        if r.skipped_lines:
            print_plain(f"  skipped {len(r.skipped_lines)} bad lines, first:", stderr=True)
            for path, line, reason in r.skipped_lines[:5]:
                print_plain(f"    {path}:{line}: {reason}", stderr=True)
