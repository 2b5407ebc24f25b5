"""Hierarchical sequence counting on Spark beside DuckDB, on the real 2018 log: seconds, and whether the patterns agree.

Ingests ../shared/data/robocup/real/20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz into a fresh database, selects
and encodes its sequences in DuckDB (pylogmine.sequences.from_database.load_input), counts them with DuckDB's
PatternCounter, then with the same SQL on Spark (pylogmine.engines.spark_counting; local[2], ANSI on) and compares
the decoded patterns and supports (every pattern, EXCEPT ALL both ways). Default setting: the README's sigma 100,
gamma 1, lambda 3. Results: benchmarks/results/spark_mine.json.

    nice python benchmarks/spark_mine.py
    nice python benchmarks/spark_mine.py --min-support 200 --gap 0 --max-len 4
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from harness import REAL_2018, Run, parser


def count_both(run: Run, con, n_nodes: int, params, spark, label: str = "") -> dict:
    """Count the input DuckDB has loaded with DuckDB's PatternCounter, then on Spark; compare every decoded pattern
    and support (EXCEPT ALL both ways). Returns both engines' stats and steps and whether they agree."""
    from pylogmine.engines.spark_counting import count_on_spark
    from pylogmine.sequences.counting import PatternCounter

    with run.measure(f"DuckDB: count{label}") as duck:
        counter = PatternCounter(con, n_nodes, params)
        stats = counter.run()
        duck.extra.update(patterns=stats.n_patterns, sequences=stats.n_sequences, items=stats.n_items)
    con.execute(f"create or replace temp table _bench_duckdb as {counter.decoded()}")
    with run.measure(f"Spark: count{label} (inputs shipped, result back in DuckDB)") as on_spark:
        spark_stats, local = count_on_spark(con, spark, n_nodes, params)
        on_spark.extra["patterns"] = spark_stats.n_patterns
    con.execute(f"create or replace temp table _bench_spark as {local.decoded()}")
    only = {
        side: con.execute(
            f"select count(*) from (select pattern, length, support from _bench_{a} except all "
            f"select pattern, length, support from _bench_{b})").fetchone()[0]
        for side, a, b in (("duckdb", "duckdb", "spark"), ("spark", "spark", "duckdb"))
    }
    equal = only == {"duckdb": 0, "spark": 0} and spark_stats.patterns_by_length == stats.patterns_by_length
    return {"stats": stats, "spark_stats": spark_stats, "duckdb": duck, "spark": on_spark, "equal": equal,
            "only": only}


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--min-support", type=int, default=100)
    p.add_argument("--gap", type=int, default=1)
    p.add_argument("--max-len", type=int, default=3)
    p.add_argument("--driver-memory", default="3g")
    args = p.parse_args()

    import pylogmine
    from pylogmine.engines.spark import new_session
    from pylogmine.sequences.counting import MiningParams
    from pylogmine.sequences.from_database import load_input
    from pylogmine.sequences.session import tuned

    params = MiningParams(args.min_support, args.gap, args.max_len)
    run = Run("spark_mine")
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "r2018.duckdb"
        with run.measure("DuckDB: ingest the real 2018 log"), pylogmine.open(db) as ws:
            ws.ingest([REAL_2018])
        with pylogmine.open(db) as ws, tuned(ws.con):
            con = ws.con
            with run.measure("DuckDB: select and encode the sequences") as step:
                n_nodes = load_input(con, ws.domain)
                step.extra["nodes"] = n_nodes
            with run.measure("Spark: session") as step:
                spark = new_session(memory=args.driver_memory)
                spark.sparkContext.setLogLevel("ERROR")
                step.extra["version"] = spark.version
            try:
                both = count_both(run, con, n_nodes, params, spark)
            finally:
                spark.stop()
    stats, spark_stats, only = both["stats"], both["spark_stats"], both["only"]
    print(f"real 2018 log, sigma {params.min_support} gamma {params.gap} lambda {params.max_len}: "
          f"{stats.n_sequences:,} sequences, {stats.n_items:,} items, {n_nodes:,} nodes")
    print(f"patterns by length: DuckDB {stats.patterns_by_length}, Spark {spark_stats.patterns_by_length}")
    print(f"DuckDB count {both['duckdb'].wall:.1f} s, Spark count {both['spark'].wall:.1f} s; patterns equal: "
          f"{'yes' if both['equal'] else 'NO'} ({only['duckdb']} only in DuckDB, {only['spark']} only in Spark)")
    run.table("count", [("engine", ""), ("patterns", ","), ("wall s", ".1f"), ("CPU s", ".1f"), ("equal", "")], [
        ["DuckDB", stats.n_patterns, both["duckdb"].wall, both["duckdb"].cpu, None],
        ["Spark local[2]", spark_stats.n_patterns, both["spark"].wall, both["spark"].cpu,
         "yes" if both["equal"] else "NO"],
    ])
    run.save(args.json, args.results)


if __name__ == "__main__":
    main()
