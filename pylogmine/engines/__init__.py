"""Engines the views run on: DuckDB (the default, pylogmine.views) and Spark (an optional extra, pylogmine[spark]).

One object chooses the engine: `SparkRunner(spark)` runs the same rendered views on a SparkSession, through the
Spark dialect (pylogmine.dialects). The data path between them is Parquet: DuckDB ingests each match and writes the
raw tables partitioned by log_id (pylogmine.engines.parquet); Spark registers them, creates every view in dependency
order and writes each materialised view back as Parquet, which DuckDB reads with read_parquet.
"""
