"""The views on Spark give DuckDB's rows: one short real match (conftest's short_match_db), exported as Parquet,
chained on local[2] with ANSI on.

Each view is computed on Spark from the Parquet Spark wrote for the views before it (the runner's own path), and
compared with DuckDB's view on the same match: order-insensitive, NULLs equal, floats to 1e-9. Spark is slow to
start and to plan (session 10-80 s, a view 5-100 s on two shared cores), so the default set is bounded;
PYLOGMINE_SPARK_VIEWS=all runs every view (benchmarks/spark.py times the whole chain).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import duckdb
import pytest

from pylogmine.engines.parquet import RAW_TABLES, export_parquet


#: the views behind the construct classes, with what they need (compared too): ASOF (executed_action), the symbol
#: levels and segments (action_symbol), lateral range, len and column subscripts (taxonomy_edge), recursion
#: (taxonomy_closure). agent_view (list_position, filtered and sorted lists of structs) adds 2-8 minutes of a cold JVM
#: on two shared cores: PYLOGMINE_SPARK_VIEWS=agent_view,kick_dataset or =all adds it, and benchmarks/spark.py
#: compares every view.
DEFAULT_VIEWS = ("executed_action", "action_symbol", "taxonomy_edge", "taxonomy_closure")


def _views() -> list[str]:
    """The chosen views and every view they need, in creation order."""
    from pylogmine import views
    from pylogmine.domain import load_domain

    chosen = os.environ.get("PYLOGMINE_SPARK_VIEWS", "")
    names = None if chosen == "all" else [v for v in chosen.split(",") if v] or list(DEFAULT_VIEWS)
    return [v.name for v in views.render_all(load_domain(), names)]


@pytest.fixture(scope="module")
def exported(short_match_db: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("parquet")
    with duckdb.connect(str(short_match_db), read_only=True) as con:
        export_parquet(con, out)
    return out


def test_export_writes_each_match_as_a_log_id_partition(short_match_db: Path, exported: Path) -> None:
    with duckdb.connect(str(short_match_db), read_only=True) as con:
        log_id = con.execute("select log_id from log").fetchone()[0]
        counts = {t: con.execute(f"select count(*) from {t}").fetchone()[0] for t in RAW_TABLES}
        # DuckDB reads the export back: the same rows, log_id from the folder name
        for table in ("agent_state", "agent_action", "env_state"):
            back = con.execute(
                f"select count(*), min(log_id), max(log_id) from read_parquet('{exported}/{table}/**/*.parquet', "
                "hive_partitioning = true)"
            ).fetchone()
            assert back == (counts[table], log_id, log_id)
    assert (exported / "agent_state" / f"log_id={log_id}").is_dir()
    assert counts["summary_run"] == 0 and (exported / "summary_run" / "data.parquet").is_file()
    schema = json.loads((exported / "_schema.json").read_text())
    assert list(schema) == list(RAW_TABLES) and schema["log"][0] == ["log_id", "VARCHAR"]


@pytest.fixture(scope="module")
def spark_chain(exported: Path, tmp_path_factory: pytest.TempPathFactory):
    pytest.importorskip("pyspark", reason="pyspark is not installed (pip install 'pylogmine[spark]')")
    if shutil.which("java") is None and not os.environ.get("JAVA_HOME"):
        pytest.skip("Spark needs Java 17 (Debian: openjdk-17-jre-headless)")
    from pylogmine.engines.spark import SparkRunner, new_session

    spark = new_session(master="local[2]", memory="2g", ansi=True)
    spark.sparkContext.setLogLevel("ERROR")
    out = tmp_path_factory.mktemp("spark_out")
    try:
        runner = SparkRunner(spark)
        runner.register(exported)
        built = runner.build(_views(), out)
        yield out, {b.name: b for b in built}
    finally:
        spark.stop()


@pytest.mark.spark
@pytest.mark.parametrize("view", _views())
def test_view_on_spark_gives_duckdbs_rows(view: str, spark_chain, short_match_db: Path) -> None:
    from pylogmine.engines.parity import compare

    out, built = spark_chain
    if built[view].rows is None:
        pytest.skip(f"{view} is a function on Spark, compared through the views that call it")
    with duckdb.connect(str(short_match_db), read_only=True) as con:
        parity = compare(con, view, out / view, digits=9)
    assert parity.columns_equal, f"{view}: the columns differ"
    assert (parity.rows, parity.only_here, parity.only_there) == (parity.other_rows, 0, 0), parity
    assert parity.rows == built[view].rows
    if view in ("executed_action", "perception", "agent_view", "action_symbol", "taxonomy_closure"):
        assert parity.rows > 100  # a comparison of two empty relations proves nothing
