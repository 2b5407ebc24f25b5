"""The whole view chain on Spark beside DuckDB, one match: seconds per view on each engine, and whether the rows agree.

Steps, each timed by the harness (wall and CPU seconds, the JVM's included while it runs, load, ratio to the
reference loop): DuckDB ingest and views; DuckDB computes every view once, chained (each view a temp table the
next reads, as pylogmine.build does); export-parquet; the Spark session; the Spark runner (each view written as
Parquet and read back); then each view's rows compared (EXCEPT ALL both ways, floats to 1e-9). The JVM's peak
resident memory is read from /proc at the end. Results: benchmarks/results/spark.json.

    nice python benchmarks/spark.py                       # the first full match
    nice python benchmarks/spark.py --match real/20200428141309-HELIOS_base_2-vs-null --json out.json
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import duckdb
from harness import ROBOCUP, Run, match_files, parser

DEFAULT_MATCH = "full/20261212192240-HELIOS_base_2-vs-HeliosB_1"


def _peak_rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def _first_line(error: BaseException) -> str:
    return (str(error).splitlines() or [type(error).__name__])[0]


def duckdb_chain(run: Run, con: duckdb.DuckDBPyConnection, domain: dict, chain: list[str]) -> dict[str, dict]:
    """Each view of the chain computed once by DuckDB, as a temp table the next reads (as pylogmine.build does)."""
    from pylogmine import views as view_files

    per_view: dict[str, dict] = {}
    for name in chain:
        entry = per_view.setdefault(name, {})
        if view_files._is_statement(view_files.render(name, domain).sql):
            continue  # a macro: nothing to materialise
        with run.measure(f"duckdb {name}") as step:
            try:
                con.execute(f'create or replace temp table "{name}" as select * from {view_files.qualified(name)}')
            except duckdb.Error as error:
                entry["duckdb_error"] = step.extra["error"] = _first_line(error)
        entry["duckdb_s"] = None if "duckdb_error" in entry else step.wall
        entry["duckdb_cpu"] = None if "duckdb_error" in entry else step.cpu
    return per_view


def spark_chain(run: Run, runner, chain: list[str], con: duckdb.DuckDBPyConnection, out: Path,
                per_view: dict[str, dict]) -> None:
    """Each view of the chain on Spark, written as Parquet under `out` and read back; its rows compared with
    DuckDB's temp table of the same name (EXCEPT ALL both ways, floats to 1e-9)."""
    from pylogmine.engines.parity import compare

    for name in chain:
        entry = per_view.setdefault(name, {})
        with run.measure(f"spark {name}") as step:
            try:
                built = runner.build([name], out, with_needed=False)[0]
            except Exception as error:  # a view Spark refuses: report it and go on
                entry["spark_error"] = step.extra["error"] = _first_line(error)
                built = None
        if built is None:
            continue
        entry["spark_s"], entry["spark_cpu"] = built.seconds, step.cpu
        if built.rows is None or "duckdb_error" in entry:
            continue
        parity = compare(con, name, out / name)
        entry.update(rows=parity.rows, equal=parity.equal, only_duckdb=parity.only_here,
                     only_spark=parity.only_there)


def jvm_peak_mb(spark) -> float | None:
    """The JVM's peak resident memory so far (the driver, which runs the executors of local[N])."""
    proc = getattr(spark.sparkContext._gateway, "proc", None)
    return _peak_rss_mb(proc.pid) if proc is not None else None


def benchmark(run: Run, files: list[Path], views: list[str] | None, ansi: bool, memory: str) -> dict:
    """Time both engines view by view; per view: DuckDB's and Spark's seconds, rows, whether they agree."""
    import pylogmine
    from pylogmine import views as view_files
    from pylogmine.engines.parquet import export_parquet
    from pylogmine.engines.spark import SparkRunner, new_session

    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        db = tmp_path / "bench.duckdb"
        with run.measure("DuckDB: ingest and build"), pylogmine.open(db) as ws:
            ws.ingest(files)
            ws.build_views()
            domain = ws.domain
        chain = [v.name for v in view_files.render_all(domain, views)]
        con = duckdb.connect(str(db))
        per_view = duckdb_chain(run, con, domain, chain)
        with run.measure("DuckDB: export-parquet"):
            export_parquet(con, tmp_path / "parquet")

        with run.measure("Spark: session") as step:
            spark = new_session(memory=memory, ansi=ansi)
            spark.sparkContext.setLogLevel("ERROR")
            step.extra.update(version=spark.version, ansi="on" if ansi else "off")
        version = spark.version
        runner = SparkRunner(spark, domain)
        runner.register(tmp_path / "parquet")
        spark_chain(run, runner, chain, con, tmp_path / "spark", per_view)
        jvm_rss = jvm_peak_mb(spark)
        spark.stop()
        con.close()
    print(f"{len(files)} log files on Spark {version} local[2], ANSI {'on' if ansi else 'off'}"
          f"; JVM peak RSS {'?' if jvm_rss is None else f'{jvm_rss:,.0f} MB'}")
    return per_view


def verdict(entry: dict) -> str:
    return entry.get("spark_error") or entry.get("duckdb_error") or (
        "yes" if entry.get("equal") else "function" if entry.get("rows") is None else
        f"NO ({entry['only_duckdb']} only in DuckDB, {entry['only_spark']} only in Spark)")


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--match", default=DEFAULT_MATCH, help="a stem under shared/data/robocup")
    p.add_argument("--view", action="append", help="only these views and what they need (default: all)")
    p.add_argument("--ansi-off", action="store_true", help="run Spark with spark.sql.ansi.enabled=false")
    p.add_argument("--driver-memory", default="3g")
    args = p.parse_args()
    run = Run("spark")
    files = match_files(ROBOCUP / args.match)
    if not files:
        sys.exit(f"error: no log files for {ROBOCUP / args.match}")
    per_view = benchmark(run, files, args.view, not args.ansi_off, args.driver_memory)
    print(f"{'view':28} {'rows':>9} {'duckdb s':>9} {'spark s':>9}  rows equal")
    for name, entry in per_view.items():
        rows, duck, spark = entry.get("rows"), entry.get("duckdb_s"), entry.get("spark_s")
        print(f"{name:28} {'' if rows is None else f'{rows:,}':>9} {'' if duck is None else f'{duck:.2f}':>9} "
              f"{'' if spark is None else f'{spark:.1f}':>9}  {verdict(entry)}")
    duck_total = sum(e.get("duckdb_s") or 0.0 for e in per_view.values())
    spark_total = sum(e.get("spark_s") or 0.0 for e in per_view.values())
    print(f"DuckDB views {duck_total:.1f} s, Spark views {spark_total:.1f} s in all")
    equal = sum(1 for e in per_view.values() if e.get("equal"))
    compared = sum(1 for e in per_view.values() if "equal" in e)
    print(f"views with DuckDB's rows: {equal} of {compared} compared")
    run.table("views", [("view", ""), ("rows", ","), ("duckdb s", ".2f"), ("spark s", ".1f"), ("rows equal", "")],
              [[name, e.get("rows"), e.get("duckdb_s"), e.get("spark_s"), verdict(e)] for name, e in per_view.items()])
    run.save(args.json, args.results)


if __name__ == "__main__":
    main()
