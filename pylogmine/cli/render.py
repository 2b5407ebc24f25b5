"""`pylogmine render` and `pylogmine features`: see the SQL a view is made of, and materialise the feature views.

`render` prints the SQL the renderer produced from the domain file (or sqlglot's transpilation to Spark or Trino,
with the few DuckDB functions sqlglot leaves untranslated mapped by hand), so a user can read, diff or port exactly
what the views compute. `features` materialises the perception -> agent_view / belief -> *_dataset chain once:
each view is computed from the already materialised one before it (a temp table of the same name shadows the view
inside DuckDB), which is what makes a full match take seconds instead of recomputing perception for every dataset.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional

import duckdb
import typer
from rich.table import Table

from .app import app, console, fail, open_workspace

# sqlglot, the renderer and the domain checker are imported by the commands that use them: every other
# command (ingest above all) would pay ~0.1 s of start-up for them

DIALECTS = ("duckdb", "spark", "trino")

#: DuckDB functions sqlglot 30 passes through by name, and what each target engine calls them. round_even is
#: half-to-even like the server's rint; Trino has no such rounding, so there exact ties round away from zero.
_FUNCTION_NAMES: dict[str, dict[str, str]] = {
    "spark": {"list_position": "array_position", "round_even": "bround"},
    "trino": {"list_position": "array_position", "round_even": "round"},
}

#: The views `features` materialises by default, in dependency order: the chain the learning flow reads.
FEATURE_VIEWS: tuple[str, ...] = (
    "perception",
    "agent_view",
    "belief_context",
    "belief",
    "action_target",
    "kick_dataset",
    "dash_dataset",
    "turn_dataset",
    "turn_neck_dataset",
    "tackle_dataset",
)


def to_dialect(sql: str, dialect: str) -> str:
    """Transpile one view's DuckDB SQL to another engine's dialect."""
    if dialect == "duckdb":
        return sql
    if dialect not in DIALECTS:
        raise ValueError(f"unknown dialect {dialect!r}; choose one of {', '.join(DIALECTS)}")
    import sqlglot
    from sqlglot import exp

    renames = _FUNCTION_NAMES.get(dialect, {})

    def rename(node: exp.Expression) -> exp.Expression:
        if isinstance(node, exp.Anonymous) and str(node.name).lower() in renames:
            node.set("this", renames[str(node.name).lower()])
        return node

    statements = sqlglot.parse(sql, read="duckdb")
    return ";\n".join(
        s.transform(rename).sql(dialect=dialect, pretty=True) for s in statements if s is not None
    )


@dataclass(frozen=True)
class Materialised:
    name: str
    rows: int
    columns: int
    seconds: float
    #: process CPU seconds (all DuckDB threads): comparable across runs when other work shares the machine
    cpu_seconds: float


def materialize(
    con: duckdb.DuckDBPyConnection,
    names: Iterable[str] = FEATURE_VIEWS,
    into_schema: Optional[str] = None,
) -> list[Materialised]:
    """Compute each named view once, in the given (dependency) order, as a temp table that shadows the view.

    Later views in the chain read the earlier temp tables instead of recomputing them. With `into_schema` each
    result is also stored as a table `<schema>.<name>` in the database file. Temp tables vanish with the connection;
    the views themselves are untouched.
    """
    done: list[Materialised] = []
    catalog = con.execute("select current_database()").fetchone()[0]
    # Row order carries no meaning in these tables; not preserving it lets DuckDB write them in parallel.
    preserve = con.execute("select current_setting('preserve_insertion_order')").fetchone()[0]
    con.execute("set preserve_insertion_order = false")
    try:
        target = f'"{catalog}"."{into_schema}"' if into_schema is not None else None
        if target is not None:
            con.execute(f"create schema if not exists {target}")
        for name in names:
            start, cpu = time.perf_counter(), time.process_time()
            con.execute(f'create or replace temp table "{name}" as select * from "{catalog}".main."{name}"')
            if target is not None:
                con.execute(f'create or replace table {target}."{name}" as select * from temp."{name}"')
            seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
            rows = con.execute(f'select count(*) from temp."{name}"').fetchone()[0]
            columns = len(con.execute(f'select * from temp."{name}" limit 0').description)
            done.append(Materialised(name, rows, columns, seconds, cpu))
    finally:
        con.execute(f"set preserve_insertion_order = {'true' if preserve else 'false'}")
    return done


def drop_materialised(con: duckdb.DuckDBPyConnection, names: Iterable[str]) -> None:
    """Drop the temp tables materialize() made, so the names resolve to the views again."""
    for name in names:
        con.execute(f'drop table if exists temp."{name}"')


@app.command()
def render(
    view: str = typer.Argument(..., help="view name, e.g. perception, agent_view, belief, kick_dataset"),
    dialect: str = typer.Option("duckdb", "--dialect", help="duckdb, spark or trino"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file (default: robocup)"),
) -> None:
    """Print the SQL of one view, rendered from the domain file."""
    from .. import views
    from ..domain import DomainError, load_domain

    if dialect not in DIALECTS:
        raise fail(f"unknown dialect {dialect!r}; choose one of {', '.join(DIALECTS)}")
    try:
        rendered = views.render(view, load_domain(domain))
        views.check(rendered)
    except (KeyError, DomainError, ValueError) as error:
        raise fail(str(error.args[0] if isinstance(error, KeyError) else error))
    print(to_dialect(rendered.sql, dialect))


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
    from .. import views
    from ..domain import DomainError

    try:
        with open_workspace(db, domain=domain) as ws:
            names = list(FEATURE_VIEWS)
            if view:
                unknown = [v for v in view if v not in views.catalog()]
                if unknown:
                    raise fail(f"no view named {', '.join(unknown)}")
                needed = {v.name for v in views.render_all(ws.domain, view)}
                names = [n for n in names if n in needed] + [v for v in view if v not in names]
            ws.build_views(names)
            started = time.perf_counter()
            done = materialize(ws.con, names, into_schema=schema)
            total = time.perf_counter() - started
    except DomainError as error:
        raise fail(str(error))
    table = Table(title=f"{db} -> schema {schema}")
    for column in ("view", "rows", "columns", "seconds"):
        table.add_column(column, justify="left" if column == "view" else "right")
    for m in done:
        table.add_row(m.name, f"{m.rows:,}", str(m.columns), f"{m.seconds:.2f}")
    table.add_row("total", "", "", f"{total:.2f}")
    console.print(table)
