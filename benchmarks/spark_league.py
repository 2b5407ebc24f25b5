"""A generated league through the Spark runner beside DuckDB: seconds per match per stage, and whether the rows agree.

    nice python benchmarks/spark_league.py [--matches 16] [--cycles 6000] [--seed 0] [--view kick_dataset ...]
                                           [--support-per-match 50] [--driver-memory 8g] [--duckdb-memory 4GB]
                                           [--workdir DIR]

The league is the one benchmarks/league.py measures (`python -m pylogmine.synth`, 4 teams, seeded; the first N
matches of a longer league are the league of N). Stages, each timed by the harness (wall and CPU seconds, the
JVM's included while it runs):

    DuckDB ingest       every match's rcg + rcl into one database (pylogmine's ingest, nothing built)
    DuckDB views        each view of the chain computed once from the raw tables, a temp table the next reads
    export-parquet      the raw tables as Parquet partitioned by log_id (the Spark runner's input)
    Spark views         the same chain through the Spark runner, each view written as Parquet and read back
    counting            the league's action symbols counted by DuckDB's PatternCounter, then on Spark
                        (sigma SUPPORT_PER_MATCH * N, gamma 1, lambda 3: benchmarks/league.py's mining)

Each Spark view's rows are compared with DuckDB's (EXCEPT ALL both ways, floats to 1e-9), and the patterns with
their supports. The default chain is the one the full-match figures use (kick_dataset, team_summary,
action_symbol and what they need). Results: benchmarks/results/spark_league.json, and through
benchmarks/readme.py the README's table.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import duckdb
from harness import Run, parser
from league import even_cycles, generate
from spark import duckdb_chain, jvm_peak_mb, spark_chain, verdict
from spark_mine import count_both

DEFAULT_VIEWS = ("kick_dataset", "team_summary", "action_symbol")


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--matches", type=int, default=16, help="matches in the league (default: 16)")
    p.add_argument("--cycles", type=even_cycles, default=6000, help="cycles per match (default: 6000, a full match)")
    p.add_argument("--seed", type=int, default=0, help="the league's seed (default: 0)")
    p.add_argument("--view", action="append", help=f"only these views and what they need (default: "
                                                   f"{', '.join(DEFAULT_VIEWS)})")
    p.add_argument("--support-per-match", type=int, default=50, help="counting's sigma is this times N")
    p.add_argument("--driver-memory", default="8g")
    p.add_argument("--duckdb-memory", default="4GB", help="DuckDB's memory limit for the chain (default: 4GB)")
    p.add_argument("--workdir", type=Path, help="keep the generated logs here (reused by a later run)")
    args = p.parse_args()
    if args.matches < 1:
        p.error("--matches must be at least 1")

    import pylogmine
    from pylogmine import views as view_files
    from pylogmine.build import build
    from pylogmine.engines.parquet import export_parquet
    from pylogmine.engines.spark import SparkRunner, new_session
    from pylogmine.sequences.counting import MiningParams
    from pylogmine.sequences.from_database import load_input

    run = Run("spark_league")
    n = args.matches
    with tempfile.TemporaryDirectory(prefix="pylogmine-spark-league-") as tmp:
        tmp_path = Path(tmp)
        work = args.workdir or tmp_path
        league = generate(run, work / f"logs-seed{args.seed}-{args.cycles}",
                          argparse.Namespace(matches=[n], cycles=args.cycles, seed=args.seed))
        files = [f for m in league for f in m.files]
        db = tmp_path / "league.duckdb"
        with run.measure(f"DuckDB: ingest {n} matches") as ingest, pylogmine.open(db) as ws:
            ws.ingest(files)
            domain = ws.domain
        with pylogmine.open(db) as ws:
            build(ws.con, domain, plain=True)  # every relation a view: the chain below computes each from raw
        chain = [v.name for v in view_files.render_all(domain, args.view or list(DEFAULT_VIEWS))]
        # DuckDB's share of the machine while the JVM runs beside it (the chain's temp tables spill past it)
        con = duckdb.connect(str(db), config={"memory_limit": args.duckdb_memory})
        per_view = duckdb_chain(run, con, domain, chain)
        with run.measure("DuckDB: export-parquet") as export:
            export_parquet(con, tmp_path / "parquet")
        with run.measure("Spark: session") as session:
            spark = new_session(memory=args.driver_memory)
            spark.sparkContext.setLogLevel("ERROR")
            session.extra["version"] = spark.version
        try:
            runner = SparkRunner(spark, domain)
            runner.register(tmp_path / "parquet")
            spark_chain(run, runner, chain, con, tmp_path / "spark", per_view)
            shutil.rmtree(tmp_path / "spark", ignore_errors=True)
            params = MiningParams(args.support_per_match * n, 1, 3)
            for name in chain:  # the views' temp tables: counting's input is built as `pylogmine mine` builds it
                con.execute(f'drop table if exists temp."{name}"')
            with run.measure("DuckDB: counting's input (action_symbol stored, sequences encoded)") as encode:
                n_nodes = load_input(con, domain)
            counted = count_both(run, con, n_nodes, params, spark)
            jvm_rss = jvm_peak_mb(spark)
        finally:
            spark.stop()
            con.close()

    def per_match(seconds: float | None) -> float | None:
        return None if seconds is None else seconds / n

    views = [name for name, e in per_view.items() if "duckdb_s" in e or "spark_s" in e]
    duck_views = sum(per_view[v].get("duckdb_s") or 0.0 for v in views)
    spark_views = sum(per_view[v].get("spark_s") or 0.0 for v in views)
    equal = sum(1 for v in views if per_view[v].get("equal"))
    compared = sum(1 for v in views if "equal" in per_view[v])
    stats = counted["stats"]
    rows = [
        ["ingest (DuckDB: both engines' input)", per_match(ingest.wall), per_match(ingest.wall), None, ""],
        ["export-parquet", None, per_match(export.wall), None, ""],
        *[[f"view {v}", per_match(per_view[v].get("duckdb_s")), per_match(per_view[v].get("spark_s")),
           per_view[v].get("rows"), verdict(per_view[v])] for v in views],
        ["views in all", per_match(duck_views), per_match(spark_views), None, f"{equal} of {compared} views equal"],
        ["counting's input (DuckDB: action_symbol stored, encoded)", per_match(encode.wall), per_match(encode.wall),
         stats.n_items, ""],
        [f"counting (sigma {params.min_support}, {stats.n_patterns:,} patterns)", per_match(counted["duckdb"].wall),
         per_match(counted["spark"].wall), stats.n_patterns, "yes" if counted["equal"] else "NO"],
    ]
    run.table("stages", [("stage", ""), ("DuckDB s per match", ".2f"), ("Spark s per match", ".2f"),
                         ("rows", ","), ("rows equal", "")], rows)
    run.note = (f"{n} generated matches of {args.cycles} cycles (seed {args.seed}); Spark {session.extra['version']} "
                f"local[2], ANSI on, driver memory {args.driver_memory}; JVM peak RSS "
                f"{'?' if jvm_rss is None else f'{jvm_rss:,.0f} MB'}; the Spark session's start "
                f"({session.wall:.0f} s) is paid once, not per match")
    print(f"{'stage':52} {'DuckDB s/match':>15} {'Spark s/match':>14}  rows equal")
    for stage, duck, spark_s, _, said in rows:
        print(f"{stage:52} {'' if duck is None else f'{duck:.2f}':>15} "
              f"{'' if spark_s is None else f'{spark_s:.2f}':>14}  {said}")
    print(run.note)
    run.save(args.json, args.results)


if __name__ == "__main__":
    main()
