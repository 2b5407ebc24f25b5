"""`pylogmine info` and `pylogmine sql`: see what a database holds, and query it."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from .app import app, console, fail, open_workspace


@app.command()
def info(db: Path = typer.Option(..., "--db", help="DuckDB database file")) -> None:
    """List the matches in a database: teams, score, cycles, rows per table."""
    from ..ingest import TABLES

    with open_workspace(db) as ws:
        counts = ", ".join(
            f"format('{{:,}}', (select count(*) from {t} where log_id = l.log_id))" for t in TABLES if t != "log"
        )
        frame = ws.sql(
            f"""
            select l.log_id as id,
                   coalesce(l.team_l, '?') || ' vs ' || coalesce(l.team_r, '?') as teams,
                   coalesce(l.score_l::varchar, '?') || '-' || coalesce(l.score_r::varchar, '?') as score,
                   l.first_cycle || '-' || l.last_cycle as cycles,
                   concat_ws(' ', case when l.rcg_file is not null then 'rcg' || coalesce(l.rcg_version::varchar, '') end,
                             case when l.rcl_file is not null then 'rcl' end,
                             case when l.jsonl_file is not null then 'jsonl' end) as files,
                   concat_ws(' / ', {counts}) as rows
            from log as l order by l.stem
            """
        )
    table = Table(title=f"{db}: {len(frame)} matches", caption="rows: " + " / ".join(t for t in TABLES if t != "log"))
    for column in frame.columns:
        table.add_column(column)
    for row in frame.itertuples(index=False):
        table.add_row(*["" if _missing(v) else str(v) for v in row])
    console.print(table)


def _missing(value: object) -> bool:
    try:
        return value is None or value != value
    except (TypeError, ValueError):
        return False


@app.command()
def sql(
    query: str = typer.Argument(..., help="SQL to run on the database"),
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    csv: bool = typer.Option(False, "--csv", help="print CSV instead of a table"),
    limit: Optional[int] = typer.Option(None, "--limit", help="print at most this many rows"),
) -> None:
    """Run a SQL query on a database and print the result."""
    import duckdb

    with open_workspace(db) as ws:
        try:
            frame = ws.sql(query)
        except duckdb.Error as error:
            raise fail(str(error))
    if limit is not None:
        frame = frame.head(limit)
    if csv:
        frame.to_csv(sys.stdout, index=False)
        return
    table = Table(show_lines=False)
    for column in frame.columns:
        table.add_column(str(column))
    for row in frame.itertuples(index=False):
        table.add_row(*["NULL" if _missing(v) else str(v) for v in row])
    console.print(table)
