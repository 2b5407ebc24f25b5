"""`pylogmine ingest`: load match logs into a database, then build the views for the matches it loaded."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional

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
    no_build: bool = typer.Option(False, "--no-build", help="only load: leave the views to `pylogmine build`"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file the build uses (default: robocup)"),
) -> None:
    """Load match logs, one transaction per match, then build the views for the new matches."""
    from ..ingest.load import group_by_match
    from .progress import stage_bars

    check_database(db)
    matches = group_by_match(files)  # every file is checked (exists, kind, pairing) before any is loaded
    with open_workspace(db, must_exist=False, domain=domain) as ws:
        results: list[IngestResult] = []
        with stage_bars() as on_progress:  # a bar per phase (read, parse, write), counting matches
            for i, group in enumerate(matches.values()):  # one match at a time, so each line prints when it loaded

                def this_match(stage: str, done: float, _total: int | None, before: int = i) -> None:
                    on_progress(stage, before + done, len(matches))

                try:
                    loaded = ws.ingest(list(group.values()), replace=replace, lenient=lenient, progress=this_match)
                except PylogmineError as error:  # the matches before this one stay loaded: say which
                    if not results:
                        raise
                    raise PylogmineError(f"{error} (loaded before it: {', '.join(r.stem for r in results)})") from error
                for r in loaded:
                    _report(r)
                results += loaded
        if no_build:
            print_plain(f"views not built: run `pylogmine build --db {db}`", stderr=True)
            return
        from .build import build_with_progress

        report = build_with_progress(ws, log_ids=[r.log_id for r in results])
    built = max(report.matches.values(), default=0)
    print_plain(f"built {built} match(es) in {report.seconds:.1f} s", stderr=True)


def _report(r: "IngestResult") -> None:
    missing = f" (no {' and no '.join(r.missing)})" if r.missing else ""
    rows = ", ".join(f"{t} {n:,}" for t, n in r.rows.items() if t != "log")
    print_plain(f"{r.stem} {r.status}{missing}: {rows}")
    if r.skipped_lines:
        print_plain(f"  skipped {len(r.skipped_lines)} bad lines, first:", stderr=True)
        for path, line, reason in r.skipped_lines[:5]:
            print_plain(f"    {path}:{line}: {reason}", stderr=True)
