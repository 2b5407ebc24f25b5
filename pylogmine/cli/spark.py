"""`pylogmine export-parquet` and `pylogmine spark build`: the views on Apache Spark (the optional extra).

DuckDB ingests each match; export-parquet writes the raw tables as Parquet partitioned by log_id; spark build runs
every view on a local (or configured) Spark from the same templates and writes each view back as Parquet, which
DuckDB reads with read_parquet.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from .app import app, console, fail, open_workspace

spark_app = typer.Typer(
    help="Run the views on Apache Spark (needs the spark extra: pyspark and Java 17).", no_args_is_help=True
)
app.add_typer(spark_app, name="spark")


@app.command("export-parquet")
def export_parquet(
    db: Path = typer.Option(..., "--db", help="DuckDB database file with ingested matches"),
    out: Path = typer.Option(..., "--out", help="folder for the Parquet tables (one subfolder per table)"),
) -> None:
    """Write the raw tables as Parquet partitioned by log_id: the input of `pylogmine spark build`."""
    from ..engines.parquet import export_parquet as export
    from ..errors import PylogmineError

    try:
        with open_workspace(db) as ws:
            done = export(ws.con, out)
    except PylogmineError as error:
        raise fail(str(error))
    table = Table(title=f"{db} -> {out}")
    for column in ("table", "rows", "partitioned by log_id", "seconds"):
        table.add_column(column, justify="left" if column == "table" else "right")
    for e in done:
        table.add_row(e.table, f"{e.rows:,}", "yes" if e.partitioned else "no", f"{e.seconds:.2f}")
    console.print(table)


@spark_app.command("build")
def build(
    parquet: Path = typer.Option(..., "--parquet", help="folder written by `pylogmine export-parquet`"),
    out: Path = typer.Option(..., "--out", help="folder for the views as Parquet (one subfolder per view)"),
    view: Optional[list[str]] = typer.Option(None, "--view", help="only these views and what they need; repeatable"),
    master: str = typer.Option("local[2]", "--master", help="Spark master URL"),
    memory: str = typer.Option("3g", "--driver-memory", help="Spark driver memory"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file (default: robocup)"),
) -> None:
    """Create every view (or the chosen ones) on Spark and write each as Parquet under OUT."""
    from ..domain import load_domain
    from ..engines.spark import SparkRunner, new_session
    from ..errors import PylogmineError

    if not parquet.is_dir():
        raise fail(f"{parquet}: no such folder")
    try:
        runner = SparkRunner(new_session(master=master, memory=memory), load_domain(domain))
        runner.register(parquet)
        done = runner.build(view or None, out)
    except PylogmineError as error:
        raise fail(str(error))
    except KeyError as error:
        raise fail(str(error.args[0]))
    table = Table(title=f"{parquet} -> {out} on Spark {runner.spark.version} ({master})")
    for column in ("view", "rows", "columns", "seconds"):
        table.add_column(column, justify="left" if column == "view" else "right")
    for b in done:
        table.add_row(b.name, "function" if b.rows is None else f"{b.rows:,}", str(b.columns), f"{b.seconds:.1f}")
    table.add_row("total", "", "", f"{sum(b.seconds for b in done):.1f}")
    console.print(table)
