"""The views on Apache Spark: the same rendered SQL, through the Spark dialect, on Parquet written by DuckDB.

`SparkRunner(spark)` takes a SparkSession (any master: local[2] here, a cluster elsewhere), registers the raw tables
of an export folder as temporary views, creates every view in dependency order, and with `out` writes each
materialised view as Parquet and reads it back before the next view uses it: that breaks the lineage, so a view is
computed once instead of once per view downstream (chaining cached views instead took ten times as long and ran out
of broadcast memory on two cores). DuckDB reads the output with read_parquet.

pyspark is an optional extra (`pip install 'pylogmine[spark]'`) and needs Java 17 (Debian: openjdk-17-jre-headless).
The runner registers the functions the Spark SQL calls and Spark lacks (`register_functions`: DuckDB's hash(), a
Python UDF whose workers import pylogmine).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Optional

from ..dialects import SparkDialect
from ..errors import PylogmineError, ViewError
from .parquet import read_schema

if TYPE_CHECKING:
    from pyspark.sql import SparkSession


class SparkUnavailable(PylogmineError):
    """pyspark or Java is missing: the message says what to install."""


def new_session(master: str = "local[2]", memory: str = "3g", ansi: bool = True) -> "SparkSession":
    """A SparkSession with the settings the runner was measured with (small shuffles, no UI, UTC)."""
    import shutil

    try:
        from pyspark.sql import SparkSession
    except ImportError as error:
        raise SparkUnavailable("pyspark is not installed: pip install 'pylogmine[spark]'") from error
    import os

    if shutil.which("java") is None and not os.environ.get("JAVA_HOME"):
        raise SparkUnavailable("Spark needs Java 17 (Debian: apt-get install openjdk-17-jre-headless)")
    builder = SparkSession.builder
    if master.startswith("local") and not os.environ.get("PYSPARK_PYTHON"):
        # the hash UDF's Python workers: this interpreter, which has pylogmine, not whatever python3 PATH finds
        import sys

        builder = builder.config("spark.pyspark.python", sys.executable)
    return (
        builder.master(master)
        .appName("pylogmine")
        .config("spark.driver.memory", memory)
        .config("spark.ui.enabled", "false")
        .config("spark.sql.shuffle.partitions", "4")
        .config("spark.sql.session.timeZone", "UTC")
        .config("spark.sql.ansi.enabled", "true" if ansi else "false")
        # partition folders are log_id=<text>: keep them text, whatever the text looks like
        .config("spark.sql.sources.partitionColumnTypeInference.enabled", "false")
        # see_event composes its send counters in ~14 chained CTE blocks: more than the analyzer's default 100 passes
        .config("spark.sql.analyzer.maxIterations", "1000")
        .config("spark.sql.optimizer.maxIterations", "1000")
        .getOrCreate()
    )


def register_functions(spark: "SparkSession") -> None:
    """The functions the Spark dialect calls that Spark lacks: DuckDB's hash() (a pandas UDF: a batch of rows at a
    time, in numpy; the port is checked against the installed DuckDB first, so a DuckDB that hashes otherwise stops
    here)."""
    from decimal import Decimal

    import pandas as pd
    from pyspark.sql.functions import pandas_udf
    from pyspark.sql.types import DecimalType

    from ..dialects import SPARK_HASH
    from .duckdb_hash import check, duckdb_hash_columns

    check()

    def hashed(*columns):  # type: ignore[no-untyped-def]  # the first column: the values' type names, every row
        kinds, values = columns[0], columns[1:]
        hashes = duckdb_hash_columns(list(kinds.iloc[0]), *values) if len(kinds) else []
        return pd.Series([Decimal(int(h)) for h in hashes], dtype=object)

    # the hints pandas_udf reads as objects (this module's annotations are strings)
    hashed.__annotations__ = {"columns": pd.Series, "return": pd.Series}
    spark.udf.register(SPARK_HASH, pandas_udf(hashed, DecimalType(20, 0)))


@dataclass(frozen=True)
class SparkBuilt:
    name: str
    rows: Optional[int]
    columns: int
    seconds: float


class SparkRunner:
    """Create pylogmine's views on a SparkSession, from the same templates DuckDB uses."""

    def __init__(self, spark: "SparkSession", domain: Any = None) -> None:
        from ..domain import load_domain

        self.spark = spark
        self.domain = domain if domain is not None else load_domain()
        self.dialect = SparkDialect()
        register_functions(spark)

    def register(self, folder: Path) -> list[str]:
        """Register each table of an export folder (pylogmine.engines.parquet) as a temporary view."""
        folder = Path(folder)
        self.spark.conf.set("spark.sql.sources.partitionColumnTypeInference.enabled", "false")
        names = []
        for table, columns in read_schema(folder).items():
            frame = self.spark.read.parquet(str(folder / table))
            present = set(frame.columns)
            missing = [n for n, _ in columns if n not in present]
            if missing:
                raise ViewError(f"{folder / table}: the Parquet files lack the columns {', '.join(missing)}")
            # a partition column is read back as text at the end of the row: give it its place and type
            frame = frame.selectExpr(*[f"`{n}`" if n != "log_id" else "cast(log_id as string) as log_id"
                                       for n, _ in columns])
            frame.createOrReplaceTempView(table)
            names.append(table)
        return names

    def sql(self, name: str) -> tuple[bool, str]:
        """The Spark SQL of one view and whether it is a statement of its own (a function) rather than a query."""
        from .. import views

        rendered = views.render(name, self.domain)
        # every relation is a session temp view under its own name here: a helper DuckDB keeps in another schema
        # (internal.touch_lookahead) is read by that name too
        return views._is_statement(rendered.sql), self.dialect.translate(rendered.resolve(lambda ref: ref), name)

    def build(
        self, names: Optional[Iterable[str]] = None, out: Optional[Path] = None, with_needed: bool = True
    ) -> list[SparkBuilt]:
        """Create the named views (default: all) and what they need, in dependency order.

        With `out`, each view is written to `<out>/<view>/` as Parquet and read back as the relation later views
        use; without it they stay lazy temporary views (fine for a few, slow for the chain). `with_needed=False`
        creates only the named views, in the order given, on what is registered already.
        """
        from .. import views

        if with_needed:
            chain = views.render_all(self.domain, names)
        else:
            chain = [views.render(name, self.domain) for name in names or ()]
        done = []
        for view in chain:
            started = time.perf_counter()
            statement, text = self.sql(view.name)
            if statement:
                self.spark.sql(text)
                done.append(SparkBuilt(view.name, None, 0, time.perf_counter() - started))
                continue
            try:
                frame = self.spark.sql(text)
            except Exception as error:  # pyspark's AnalysisException: name the view, keep the first line said
                said = next((line.strip() for line in str(error).splitlines() if line.strip()), type(error).__name__)
                raise ViewError(f"view {view.name} on Spark: {said}") from error
            rows = None
            if out is not None:
                target = Path(out) / view.name
                frame.write.mode("overwrite").parquet(str(target))
                frame = self.spark.read.parquet(str(target))
                rows = frame.count()
            frame.createOrReplaceTempView(view.name)
            done.append(SparkBuilt(view.name, rows, len(frame.columns), time.perf_counter() - started))
        return done
