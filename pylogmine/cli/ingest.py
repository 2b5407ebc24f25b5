"""`pylogmine ingest`: load match logs into a database."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ..errors import PylogmineError
from .app import app, check_database, open_workspace, print_plain

if TYPE_CHECKING:
    from ..ingest import IngestResult

DB_OPTION = typer.Option(..., "--db", help="DuckDB database file (created if missing)")


@app.command()
def ingest(
    files: list[Path] = typer.Argument(..., help=".rcg/.rcl/.jsonl files, plain or .gz; paired by file stem"),
    db: Path = DB_OPTION,
    replace: bool = typer.Option(False, "--replace", help="reload matches that are already in the database"),
    lenient: bool = typer.Option(False, "--lenient", help="skip malformed lines (and report them) instead of failing"),
) -> None:
    """Load match logs, one transaction per match."""
    from ..ingest.load import group_by_match

    check_database(db)
    matches = group_by_match(files)  # every file is checked (exists, kind, pairing) before any is loaded
    with open_workspace(db, must_exist=False) as ws:
        done: list[str] = []
        for group in matches.values():
            try:
                results = ws.ingest(list(group.values()), replace=replace, lenient=lenient)
            except PylogmineError as error:  # the matches before this one stay loaded: say which
                if not done:
                    raise
                raise PylogmineError(f"{error} (loaded before it: {', '.join(done)})") from error
            for r in results:
                _report(r)
                done.append(r.stem)


def _report(r: "IngestResult") -> None:
    missing = f" (no {' and no '.join(r.missing)})" if r.missing else ""
    rows = ", ".join(f"{t} {n:,}" for t, n in r.rows.items() if t != "log")
    print_plain(f"{r.stem} {r.status}{missing}: {rows}")
    if r.skipped_lines:
        print_plain(f"  skipped {len(r.skipped_lines)} bad lines, first:", stderr=True)
        for path, line, reason in r.skipped_lines[:5]:
            print_plain(f"    {path}:{line}: {reason}", stderr=True)
