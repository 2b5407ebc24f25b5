"""Hierarchical sequence counting on Spark: the same SQL as DuckDB's PatternCounter, through the Spark dialect.

PatternCounter (pylogmine.sequences.counting) writes each step of its apriori as one query over work tables;
SparkPatternCounter runs those queries on a SparkSession instead, each work table a locally checkpointed
temporary view (computed once, its lineage cut, as the view runner does with Parquet). The packed keys and the
bitmap words are BIGINT here: Spark has no unsigned integers, and a key of up to 63 bits keeps its highest bit clear,
so every shift, mask and comparison means what it means on DuckDB's UBIGINT. A wider key (more items, or more
taxonomy nodes) is written as text, each node id in a fixed number of digits (PatternCounter's text keys), where
DuckDB would use its 128-bit integer. The bitmap words use all 64 bits: only bit_or and bit_count read them, which
do not care about the sign.

The encoded input (`_mine_seq`, `_mine_anc`, `_mine_edge`) is made by DuckDB (pylogmine.sequences.from_database's
selection and load: the node dictionary is small and global); `count_on_spark` ships it, counts, and writes the
result back into DuckDB's `_mine_result`, where `PatternCounter.decoded` turns the keys into patterns as usual.
"""

from __future__ import annotations

from contextlib import AbstractContextManager, nullcontext
from typing import TYPE_CHECKING

import duckdb
import pandas as pd

from ..dialects import to_dialect
from ..progress import Progress, Steps
from ..sequences.counting import MiningParams, MiningStats, PatternCounter

if TYPE_CHECKING:
    from pyspark.sql import DataFrame, SparkSession

#: the input tables counting reads: their columns, with the Spark types they are shipped as
INPUTS = {
    "_mine_seq": "sid int, pos int, item bigint",
    "_mine_anc": "item bigint, ancestor bigint",
    "_mine_edge": "child bigint, parent bigint",
}


class SparkPatternCounter(PatternCounter):
    """PatternCounter on a SparkSession; the input tables are temporary views of that session."""

    key_types = ((63, "bigint"),)
    text_past_widest = True
    word_type = "bigint"
    small_type = "integer"

    def __init__(self, spark: "SparkSession", n_nodes: int, params: MiningParams) -> None:
        super().__init__(None, n_nodes, params)  # type: ignore[arg-type]  # no DuckDB connection: Spark runs it
        self.spark = spark
        self._frames: dict[str, "DataFrame"] = {}

    def _create(self, name: str, query: str, steps: Steps | None = None, stage: str = "") -> None:
        frame = self.spark.sql(to_dialect(query, "spark", name)).localCheckpoint(eager=True)
        frame.createOrReplaceTempView(name)
        old = self._frames.pop(name, None)
        if old is not None:
            old.unpersist()
        self._frames[name] = frame
        if steps is not None:
            steps.advance(stage)

    def _rows(self, sql: str) -> list[tuple]:
        return [tuple(row) for row in self.spark.sql(to_dialect(sql, "spark")).collect()]

    def _drop(self, name: str) -> None:
        self.spark.catalog.dropTempView(name)
        frame = self._frames.pop(name, None)
        if frame is not None:
            frame.unpersist()

    def _tracking(self, progress: Progress | None) -> AbstractContextManager[None]:
        return nullcontext()

    def _steps(self, progress: Progress | None, totals: dict[str, int | None]) -> Steps:
        return Steps(None, progress, totals)

    def drop_work_tables(self) -> None:
        """Drop every view this count made (the inputs stay)."""
        for name in list(self._frames):
            self._drop(name)


def ship_inputs(con: duckdb.DuckDBPyConnection, spark: "SparkSession") -> None:
    """Register DuckDB's encoded input tables as temporary views of the Spark session (integers: a few MB)."""
    for name, schema in INPUTS.items():
        columns = ", ".join(column.split()[0] for column in schema.split(","))
        rows = con.execute(f"select {columns} from {name}").fetchall()
        spark.createDataFrame(rows, schema).createOrReplaceTempView(name)


def count_on_spark(
    con: duckdb.DuckDBPyConnection, spark: "SparkSession", n_nodes: int, params: MiningParams,
    progress: Progress | None = None,
) -> tuple[MiningStats, PatternCounter]:
    """Count the patterns of the input DuckDB has loaded (`_mine_seq`, `_mine_anc`, `_mine_edge`) on Spark.

    Afterwards DuckDB's `_mine_result` holds Spark's result with DuckDB's key type, and the returned counter's
    `decoded()` reads it there, as after a count on DuckDB.
    """
    ship_inputs(con, spark)
    counter = SparkPatternCounter(spark, n_nodes, params)
    try:
        stats = counter.run(progress)
        result = pd.DataFrame(
            [tuple(r) for r in counter._frames["_mine_result"].collect()], columns=["key", "length", "support"]
        ).astype({"key": "str" if counter.text else "int64", "length": "int64", "support": "int64"})
    finally:
        counter.drop_work_tables()
        for name in INPUTS:
            spark.catalog.dropTempView(name)
    # the same item width on DuckDB (an integer key narrower than DuckDB's widest, or the same text), so decoded()
    # reads the items where Spark put them
    local = PatternCounter(con, n_nodes, params, key_type=counter.key_type if counter.text else None)
    con.register("_mine_spark_result", result)
    try:
        con.execute(
            f"create or replace temp table _mine_result as select key::{local.key_type} as key, "
            "length::integer as length, support::ubigint as support from _mine_spark_result"
        )
    finally:
        con.unregister("_mine_spark_result")
    return stats, local
