"""`pylogmine info` and `pylogmine sql`: see what a database holds, and query it."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.table import Table
from rich.text import Text

from .app import app, console, fail, open_workspace, print_plain

if TYPE_CHECKING:
    from ..workspace import Workspace


@app.command()
def info(
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    as_json: bool = typer.Option(False, "--json", help="print JSON instead of a table"),
    views: bool = typer.Option(False, "--views", help="also list every table and view: what one row is, and "
                                                      "whether it is built and current"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file the views are checked against "
                                                                 "(default: robocup)"),
) -> None:
    """List the matches in a database: teams, score, cycles, rows per table; and the views that are not built."""
    from ..ingest import TABLES

    tables = [t for t in TABLES if t != "log"]
    with open_workspace(db, writes=False, domain=domain) as ws:
        states = _view_states(ws)
        domain_file = str(ws.domain.path)
        counts = ", ".join(f"(select count(*) from {t} where log_id = l.log_id) as {t}" for t in tables)
        frame = ws.sql(
            f"""
            select l.log_id as id, l.stem, l.team_l, l.team_r, l.score_l, l.score_r, l.first_cycle, l.last_cycle,
                   concat_ws(' ', case when l.rcg_file is not null then 'rcg' || coalesce(l.rcg_version::varchar, '') end,
                             case when l.rcl_file is not null then 'rcl' end,
                             case when l.jsonl_file is not null then 'jsonl' end) as files,
                   {counts}
            from log as l order by l.stem
            """
        )
        built = {s.name for s in states}
        raw = [(n, c) for n, c in ws.con.execute(
            "select table_name, comment from duckdb_tables() where database_name = current_database() "
            "and schema_name = 'main' and not temporary order by table_name").fetchall() if n not in built]
    if as_json:
        matches = [{**{k: _plain(row[k]) for k in frame.columns if k not in tables},
                    "rows": {t: int(row[t]) for t in tables}} for _, row in frame.iterrows()]
        relations = [{"name": s.name, "schema": s.schema, "kind": s.kind, "state": s.state} for s in states]
        print(json.dumps({"database": str(db), "domain": domain_file, "matches": matches,
                          "views": relations}, indent=2))
        return
    table = Table(title=Text(f"{db}: {len(frame)} matches"), caption=Text("rows: " + " / ".join(tables)))
    for column in ("id", "teams", "score", "cycles", "files", "rows"):
        table.add_column(column)
    for _, row in frame.iterrows():
        table.add_row(*map(Text, (
            str(row["id"]),
            f"{_text(row['team_l'], '?')} vs {_text(row['team_r'], '?')}",
            f"{_text(row['score_l'], '?')}-{_text(row['score_r'], '?')}",
            f"{_text(row['first_cycle'], '?')}-{_text(row['last_cycle'], '?')}",
            _text(row["files"], ""),
            " / ".join(f"{int(row[t]):,}" for t in tables),
        )))
    console.print(table)
    if views:
        console.print(_relations_table(raw, states))
    print_plain(f"domain file: {domain_file}")
    bad = [s for s in states if s.state != "fresh"]
    if bad:
        listed = ", ".join(f"{s.name} ({s.state})" for s in bad)
        print_plain(f"{len(bad)} of {len(states)} views not built or stale: {listed}; "
                    f"run `pylogmine build --db {db}`")
    else:
        print_plain(f"all {len(states)} views built and current")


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
    """A query that names a view which is not built or is stale is refused with the command that builds it.

    Which words could be views is read from sql/'s file names, so a query that names none ("select 1", a raw
    table) loads no domain and no renderer; the others are looked up in the catalog of the database's domain
    (its actions give the dataset views)."""
    from ..view_files import words_naming_views

    words = words_naming_views(query)
    if not words:
        return
    from ..views import catalog

    named = sorted(words & set(catalog(ws.domain)))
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


def _plain(value: object) -> object:
    """A value JSON can hold: numpy scalars as Python numbers, missing as null."""
    if _missing(value):
        return None
    return value.item() if hasattr(value, "item") else value


def _text(value: object, missing: str) -> str:
    return missing if _missing(value) else str(_plain(value))


@app.command()
def sql(
    query: str = typer.Argument(..., help="SQL to run on the database"),
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    csv: bool = typer.Option(False, "--csv", help="print CSV instead of a table"),
    as_json: bool = typer.Option(False, "--json", help="print the rows as a JSON list of objects"),
    limit: Optional[int] = typer.Option(None, "--limit", min=0,
                                        help="at most this many rows (the query stops there: no more are read)"),
) -> None:
    """Run a SQL query on a database and print the result."""
    import duckdb

    if csv and as_json:
        raise typer.BadParameter("give --csv or --json, not both", param_hint="--json")
    with open_workspace(db, writes=False) as ws:
        _refuse_stale(ws, query, db)
        try:
            relation = ws.con.sql(query)
            if relation is None:  # a statement without rows (create, insert, set ...)
                return
            if limit is not None:
                relation = relation.limit(limit)
            # CSV and JSON are pandas' writers; the table needs only the rows, and not importing pandas
            # (numpy with it) is most of what a small query costs
            frame = relation.df() if csv or as_json else None
            columns, rows = relation.columns, relation.fetchall() if frame is None else []
        except duckdb.Error as error:
            raise fail(str(error))
    if csv:
        frame.to_csv(sys.stdout, index=False)
        return
    if as_json:
        print(frame.to_json(orient="records", date_format="iso", default_handler=str, indent=2))
        return
    table = Table(show_lines=False)
    for column in columns:
        table.add_column(Text(str(column)))
    for row in rows:
        table.add_row(*[Text("NULL" if _missing(v) else str(v)) for v in row])
    console.print(table)
