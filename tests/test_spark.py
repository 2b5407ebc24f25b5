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
from pylogmine.sequences.counting import MiningParams


#: the views behind the construct classes, with what they need (compared too): ASOF (executed_action, see_event),
#: the symbol levels and segments (action_symbol), lateral range, len and column subscripts (taxonomy_edge),
#: recursion (taxonomy_closure), DuckDB's hash (sighting), grade_up, list_select, sorted lists of structs and indexed
#: lambdas (agent_view), a dataset's chain on its decision shows (kick_dataset; the other four datasets are the
#: same blueprint: PYLOGMINE_SPARK_VIEWS=all adds them and every other view, benchmarks/spark.py times them), and the
#: goal labels, whose look-ahead helper DuckDB keeps in the internal schema (team_summary)
DEFAULT_VIEWS = ("executed_action", "action_symbol", "taxonomy_edge", "taxonomy_closure", "agent_view", "kick_dataset",
                 "team_summary")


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
def spark():
    """One local Spark for the module (a JVM takes 20-80 s to start on two shared cores)."""
    pytest.importorskip("pyspark", reason="pyspark is not installed (pip install 'pylogmine[spark]')")
    if shutil.which("java") is None and not os.environ.get("JAVA_HOME"):
        pytest.skip("Spark needs Java 17 (Debian: openjdk-17-jre-headless)")
    from pylogmine.engines.spark import new_session

    session = new_session(master="local[2]", memory="2g", ansi=True)
    session.sparkContext.setLogLevel("ERROR")
    try:
        yield session
    finally:
        session.stop()


@pytest.fixture(scope="module")
def spark_chain(spark, exported: Path, tmp_path_factory: pytest.TempPathFactory):
    from pylogmine.engines.spark import SparkRunner

    out = tmp_path_factory.mktemp("spark_out")
    runner = SparkRunner(spark)
    runner.register(exported)
    built = runner.build(_views(), out)
    return out, {b.name: b for b in built}


#: DuckDB expressions whose Spark forms are rewrites of the dialect, over random lists with ties and NULLs
LIST_QUERIES = {
    "grade_up": "list_grade_up(l)",
    "grade_up_structs": "list_grade_up(list_transform(l, lambda x, i: struct_pack(a := x % 3, b := -i)))",
    "sort_structs": "list_transform(list_sort(list_transform(l, lambda x: struct_pack(a := x % 3, b := x))), "
                    "lambda e: e.b)",
    "indexed_filter": "list_filter(l, lambda x, i: i % 2 = 1)",
    "picked": "list_select(l, [3, 1, 0, -1, 9])",
    "hashed": "hash(id, w, 7, id::bigint * -3, w is null)",
}


@pytest.mark.spark
def test_list_rewrites_and_hash_on_spark_give_duckdbs_values(spark) -> None:
    """The rewrites the agent_view chain needs, run on Spark, against DuckDB on the same 300 random rows."""
    import random

    from pylogmine.dialects import to_dialect
    from pylogmine.engines.spark import register_functions

    rng = random.Random(11)
    rows = [(i, None if i % 50 == 7 else [rng.choice([None, *range(6)]) for _ in range(rng.randint(0, 9))],
             None if i % 9 == 0 else rng.choice(["", "l", "r", "ü→ß", "20200428141309-HELIOS_base_2-vs-null"]))
            for i in range(300)]
    con = duckdb.connect()
    con.execute("create table t (id integer, l integer[], w varchar)")
    con.executemany("insert into t values (?, ?, ?)", rows)
    spark.createDataFrame(rows, "id int, l array<int>, w string").createOrReplaceTempView("t")
    register_functions(spark)
    sql = "select id, " + ", ".join(f"{e} as {n}" for n, e in LIST_QUERIES.items()) + " from t order by id"
    want = con.execute(sql).fetchall()
    got = [tuple(r) for r in spark.sql(to_dialect(sql, "spark")).collect()]
    assert len(got) == len(want) == 300
    for name, i in zip(LIST_QUERIES, range(1, len(LIST_QUERIES) + 1)):
        assert [r[i] for r in got] == [r[i] for r in want], name
    assert sum(r[1] is None for r in want) == 6 and len({r[-1] for r in want}) == 300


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
    if view in ("executed_action", "perception", "sighting", "agent_view", "action_symbol", "taxonomy_closure"):
        assert parity.rows > 100  # a comparison of two empty relations proves nothing
    if view == "kick_dataset":
        assert parity.rows > 10


@pytest.mark.spark
@pytest.mark.parametrize("params, text", [
    (MiningParams(3, 1, 3), False),
    (MiningParams(3, 0, 4, occurrences=True, closed=True), False),
    (MiningParams(3, 0, 4, closed=True), True),
], ids=["gap1-len3", "occurrences-closed", "text-keys"])
def test_counting_on_spark_gives_duckdbs_patterns(params: MiningParams, text: bool, spark, short_match_db: Path,
                                                  tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The apriori's SQL on Spark finds DuckDB's patterns with DuckDB's supports, on the short match's sequences;
    with `text`, Spark writes every key as text (what it does past 63 bits: the short match's 868 nodes would need
    lambda 7 for that, minutes of Spark)."""
    import pylogmine
    from pylogmine.engines.spark_counting import SparkPatternCounter, count_on_spark
    from pylogmine.sequences.counting import PatternCounter
    from pylogmine.sequences.from_database import load_input

    if text:
        monkeypatch.setattr(SparkPatternCounter, "key_types", ())

    copy = tmp_path / "short.duckdb"
    shutil.copy(short_match_db, copy)
    with pylogmine.open(copy) as ws:
        n_nodes = load_input(ws.con, ws.domain)
        counter = PatternCounter(ws.con, n_nodes, params)
        duck = counter.run()
        want = ws.con.execute(f"select pattern, length, support from ({counter.decoded()})").fetchall()
        stats, local = count_on_spark(ws.con, spark, n_nodes, params)
        got = ws.con.execute(f"select pattern, length, support from ({local.decoded()})").fetchall()
    assert stats.patterns_by_length == duck.patterns_by_length
    assert (stats.n_sequences, stats.frequent_items) == (duck.n_sequences, duck.frequent_items)
    assert sorted(got) == sorted(want)
    assert len(want) > 100 and {length for _, length, _ in want} >= {2, 3}
    # DuckDB decodes Spark's keys in their own form: text, or its own integer of the same item width
    assert (local.key_type, counter.key_type) == ("varchar" if text else "ubigint", "ubigint")


def test_parity_pairs_values_a_rounding_step_apart_and_counts_the_rest(tmp_path: Path) -> None:
    """Two values a last bit apart that round apart pair up; a real difference and an extra row still count."""
    from pylogmine.engines.parity import compare

    con = duckdb.connect()
    con.execute("create table v (k integer, a double, l double[])")
    con.execute("insert into v values (1, 114.0980708045, [1.0]), (2, 2.5, [0.1]), (3, 7.0, null), (3, 7.0, null)")
    other = tmp_path / "v"
    other.mkdir()
    # 1: a last bit above (rounds to ...805, not ...804); 2: the list a last bit off; 3: once, not twice; 4: extra
    con.execute(f"""copy (select * from (values
        (1, 114.09807080450001, [1.0]), (2, 2.5, [0.10000000000000002]), (3, 7.0, null), (4, 2.5, [0.1]))
        as t(k, a, l)) to '{other}/part.parquet'""")
    assert round(114.0980708045, 9) != round(114.09807080450001, 9)
    parity = compare(con, "v", other, digits=9)
    assert (parity.rows, parity.other_rows, parity.only_here, parity.only_there) == (4, 4, 1, 1)
    con.execute("update v set a = 3.5 where k = 1")
    assert compare(con, "v", other, digits=9).only_here == 2


def test_spark_counting_writes_keys_wider_than_63_bits_as_text() -> None:
    """Spark's keys are signed BIGINT: 5,077 nodes take 13 bits an item, so four items fit (52 bits); five are text,
    each node id in four digits, where DuckDB takes its 128-bit integer."""
    from pylogmine.engines.spark_counting import SparkPatternCounter
    from pylogmine.sequences.counting import PatternCounter

    assert SparkPatternCounter(None, 5077, MiningParams(100, 1, 4)).key_type == "bigint"
    wide = SparkPatternCounter(None, 5077, MiningParams(100, 1, 5))
    assert (wide.key_type, wide.digits, wide.item_type) == ("varchar", 4, "bigint")
    assert wide._key_concat(wide._key_of("i0"), wide._key_of("i1"), 1) == \
        "(lpad(i0::varchar, 4, '0') || lpad(i1::varchar, 4, '0'))"
    assert PatternCounter(None, 5077, MiningParams(100, 1, 5)).key_type == "uhugeint"
