"""`pylogmine render` and `pylogmine features`: see the SQL a view is made of, and materialise the feature views.

`render` prints the SQL the renderer produced from the domain file, or its translation to Spark or Trino
(pylogmine.dialects), so a user can read, diff or port exactly what the views compute; `features` materialises
the feature chain (pylogmine.build).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table
from rich.text import Text

from .app import app, choices, console, fail, open_workspace

#: the engines of pylogmine.dialects.DIALECTS (named here so that `pylogmine -h` does not load sqlglot)
DIALECT_NAMES = ("duckdb", "spark", "trino")
Dialect = choices("Dialect", DIALECT_NAMES)

# sqlglot, the renderer and the domain checker are imported by the commands that use them: every other
# command (ingest above all) would pay ~0.1 s of start-up for them


@app.command()
def render(
    view: str = typer.Argument(..., help="view name, e.g. perception, agent_view, belief, kick_dataset"),
    dialect: Dialect = typer.Option("duckdb", "--dialect", help="the SQL dialect to print"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file (default: robocup)"),
) -> None:
    """Print the SQL of one view, rendered from the domain file."""
    from .. import views
    from ..dialects import DIALECTS
    from ..domain import load_domain

    rendered = views.render(view, load_domain(domain))
    views.check(rendered)
    # a construct the engine cannot compute as DuckDB does is refused here, never printed changed
    print(DIALECTS[dialect.value].translate(rendered.sql, rendered.name))


@app.command()
def features(
    db: Path = typer.Option(..., "--db", help="DuckDB database file with ingested matches"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file (default: robocup)"),
    schema: str = typer.Option("features", "--schema", help="schema the materialised tables are written to"),
    view: Optional[list[str]] = typer.Option(
        None, "--view", help="materialise only these (and what they need from the default chain); repeatable"
    ),
) -> None:
    """Create the feature views and store perception, agent_view, belief and the datasets as tables in SCHEMA."""
    from .. import db as database
    from .. import views
    from ..build import FEATURE_VIEWS, materialize

    database.identifier(schema, "schema", dotted=False)  # refused before the database is opened, never pasted into SQL
    with open_workspace(db, domain=domain) as ws:
        names = list(FEATURE_VIEWS)
        if view:
            unknown = [v for v in view if v not in views.catalog(ws.domain)]
            if unknown:
                raise fail(f"no view named {', '.join(unknown)}")
            needed = {v.name for v in views.render_all(ws.domain, view)}
            names = [n for n in names if n in needed] + [v for v in view if v not in names]
        ws.build_views(names)
        started = time.perf_counter()
        done = materialize(ws.con, names, into_schema=schema)
        total = time.perf_counter() - started
    table = Table(title=Text(f"{db} -> schema {schema}"))
    for column in ("view", "rows", "columns", "seconds"):
        table.add_column(column, justify="left" if column == "view" else "right")
    for m in done:
        table.add_row(m.name, f"{m.rows:,}", str(m.columns), f"{m.seconds:.2f}")
    table.add_row("total", "", "", f"{total:.2f}")
    console.print(table)
