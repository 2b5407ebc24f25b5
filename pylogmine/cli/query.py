"""`pylogmine info` and `pylogmine sql`: see what a database holds, and query it."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.table import Table

from .app import app, console, fail, open_workspace

if TYPE_CHECKING:
    from ..workspace import Workspace


@app.command()
def info(
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    views: bool = typer.Option(False, "--views", help="also list every table and view: what one row is, and "
                                                      "whether it is built and current"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file the views are checked against "
                                                                 "(default: robocup)"),
) -> None:
    """List the matches in a database: teams, score, cycles, rows per table; and the views that are not built."""
    from ..ingest import TABLES

    with open_workspace(db, domain=domain) as ws:
        states = _view_states(ws)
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
        built = {s.name for s in states}
        raw = [(n, c) for n, c in ws.con.execute(
            "select table_name, comment from duckdb_tables() where database_name = current_database() "
            "and schema_name = 'main' and not temporary order by table_name").fetchall() if n not in built]
    table = Table(title=f"{db}: {len(frame)} matches", caption="rows: " + " / ".join(t for t in TABLES if t != "log"))
    for column in frame.columns:
        table.add_column(column)
    for row in frame.itertuples(index=False):
        table.add_row(*["" if _missing(v) else str(v) for v in row])
    console.print(table)
    if views:
        console.print(_relations_table(raw, states))
    bad = [s for s in states if s.state != "fresh"]
    if bad:
        listed = ", ".join(f"{s.name} ({s.state})" for s in bad)
        console.print(f"{len(bad)} of {len(states)} views not built or stale: {listed}; "
                      f"run `pylogmine build --db {db}`", highlight=False, soft_wrap=True)
    else:
        console.print(f"all {len(states)} views built and current", highlight=False)


def _view_states(ws: "Workspace") -> list:
    """Every view's build status, or a clean error when the domain file cannot be rendered."""
    from ..build import status
    from ..errors import PylogmineError

    try:
        return status(ws.con, ws.domain)
    except PylogmineError as error:
        raise fail(str(error))


def _relations_table(raw: list[tuple[str, str]], states: list) -> Table:
    """Raw tables and the views of sql/, each with what one row is (its COMMENT) and its build state."""
    from rich.markup import escape

    table = Table(title="relations")
    for column in ("relation", "kept as", "state", "one row per ..."):
        table.add_column(column)
    for name, comment in raw:
        table.add_row(name, "raw table", "", escape(comment or ""))
    for s in sorted(states, key=lambda s: (s.schema != "main", s.name)):
        name = s.name if s.schema == "main" else f"{s.schema}.{s.name}"
        kind = {"table": "table by log_id", "statement": "macro"}.get(s.kind, s.kind)
        table.add_row(name, kind, s.state + (f": {s.detail}" if s.state == "partial" else ""), escape(s.comment))
    return table


def _refuse_stale(ws: "Workspace", query: str, db: Path) -> None:
    """A query that names a view which is not built or is stale is refused with the command that builds it."""
    import re

    from ..views import catalog

    words = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", query))
    named = sorted(words & set(catalog()))
    if not named:
        return
    from ..build import require_fresh
    from ..errors import PylogmineError

    try:
        require_fresh(ws.con, ws.domain, named, f"pylogmine build --db {db}")
    except PylogmineError as error:
        raise fail(str(error))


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
        _refuse_stale(ws, query, db)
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
