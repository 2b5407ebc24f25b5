"""`pylogmine info` and `pylogmine sql`: see what a database holds, and query it."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table
from rich.text import Text

from .app import app, console, fail, open_workspace


@app.command()
def info(
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    as_json: bool = typer.Option(False, "--json", help="print JSON instead of a table"),
) -> None:
    """List the matches in a database: teams, score, cycles, rows per table."""
    from ..ingest import TABLES

    tables = [t for t in TABLES if t != "log"]
    with open_workspace(db, writes=False) as ws:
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
    if as_json:
        matches = [{**{k: _plain(row[k]) for k in frame.columns if k not in tables},
                    "rows": {t: int(row[t]) for t in tables}} for _, row in frame.iterrows()]
        print(json.dumps({"database": str(db), "matches": matches}, indent=2))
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
        try:
            relation = ws.con.sql(query)
            if relation is None:  # a statement without rows (create, insert, set ...)
                return
            if limit is not None:
                relation = relation.limit(limit)
            frame = relation.df()
        except duckdb.Error as error:
            raise fail(str(error))
    if csv:
        frame.to_csv(sys.stdout, index=False)
        return
    if as_json:
        print(frame.to_json(orient="records", date_format="iso", default_handler=str, indent=2))
        return
    table = Table(show_lines=False)
    for column in frame.columns:
        table.add_column(Text(str(column)))
    for row in frame.itertuples(index=False):
        table.add_row(*[Text("NULL" if _missing(v) else str(v)) for v in row])
    console.print(table)
