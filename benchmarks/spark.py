"""The whole view chain on Spark beside DuckDB, one match: seconds per view on each engine, and whether the rows agree.

Steps, each timed: DuckDB ingest and views; DuckDB computes every view once, chained (each view a temp table the
next reads, as pylogmine.build does); export-parquet; the Spark session; the Spark runner (each view written as
Parquet and read back); then each view's rows compared (EXCEPT ALL both ways, floats to 1e-9). The JVM's peak
resident memory is read from /proc at the end.

    nice python benchmarks/spark.py                       # the first full match
    nice python benchmarks/spark.py --match real/20200428141309-HELIOS_base_2-vs-null --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import duckdb

ROOT = Path(__file__).resolve().parents[1]
ROBOCUP = ROOT.parent / "shared" / "data" / "robocup"
DEFAULT_MATCH = "full/20261212192240-HELIOS_base_2-vs-HeliosB_1"


def _peak_rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def run(match: str, views: list[str] | None, ansi: bool, memory: str) -> dict:
    import pylogmine
    from pylogmine import views as view_files
    from pylogmine.engines.parity import compare
    from pylogmine.engines.parquet import export_parquet
    from pylogmine.engines.spark import SparkRunner, new_session

    stem = ROBOCUP / match
    files = [p for p in (stem.with_suffix(".rcg.gz"), stem.with_suffix(".rcl.gz")) if p.exists()]
    if not files:
        sys.exit(f"error: no log files for {stem}")
    figures: dict = {"match": match, "ansi": ansi, "views": {}}
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        db = tmp_path / "bench.duckdb"
        started = time.perf_counter()
        with pylogmine.open(db) as ws:
            ws.ingest(files)
            ws.build_views()
            domain = ws.domain
        figures["duckdb_ingest_s"] = time.perf_counter() - started
        chain = [v.name for v in view_files.render_all(domain, views)]
        con = duckdb.connect(str(db))
        duck_total = 0.0
        for name in chain:
            if view_files._is_statement(view_files.render(name, domain).sql):
                continue
            started = time.perf_counter()
            try:
                con.execute(f'create or replace temp table "{name}" as select * from main."{name}"')
                seconds = time.perf_counter() - started
            except duckdb.Error as error:
                seconds = None
                figures["views"].setdefault(name, {})["duckdb_error"] = str(error).splitlines()[0]
            figures["views"].setdefault(name, {})["duckdb_s"] = seconds
            duck_total += seconds or 0.0
        figures["duckdb_views_s"] = duck_total
        started = time.perf_counter()
        export_parquet(con, tmp_path / "parquet")
        figures["export_parquet_s"] = time.perf_counter() - started

        started = time.perf_counter()
        spark = new_session(memory=memory, ansi=ansi)
        spark.sparkContext.setLogLevel("ERROR")
        figures["spark_session_s"] = time.perf_counter() - started
        figures["spark_version"] = spark.version
        runner = SparkRunner(spark, domain)
        runner.register(tmp_path / "parquet")
        out = tmp_path / "spark"
        spark_total = 0.0
        for name in chain:
            entry = figures["views"].setdefault(name, {})
            try:
                built = runner.build([name], out, with_needed=False)[0]
            except Exception as error:  # a view Spark refuses: report it and go on
                entry["spark_error"] = str(error).splitlines()[0]
                continue
            entry["spark_s"] = built.seconds
            spark_total += built.seconds
            if built.rows is None or "duckdb_error" in entry:
                continue
            parity = compare(con, name, out / name)
            entry.update(rows=parity.rows, equal=parity.equal, only_duckdb=parity.only_here,
                         only_spark=parity.only_there)
        figures["spark_views_s"] = spark_total
        proc = getattr(spark.sparkContext._gateway, "proc", None)
        figures["jvm_peak_rss_mb"] = _peak_rss_mb(proc.pid) if proc is not None else None
        spark.stop()
        con.close()
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--match", default=DEFAULT_MATCH, help="a stem under shared/data/robocup")
    parser.add_argument("--view", action="append", help="only these views and what they need (default: all)")
    parser.add_argument("--ansi-off", action="store_true", help="run Spark with spark.sql.ansi.enabled=false")
    parser.add_argument("--driver-memory", default="3g")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args()
    figures = run(args.match, args.view, not args.ansi_off, args.driver_memory)
    print(f"{figures['match']} on Spark {figures['spark_version']} local[2], ANSI {'on' if figures['ansi'] else 'off'}")
    print(f"{'view':28} {'rows':>9} {'duckdb s':>9} {'spark s':>9}  rows equal")
    for name, entry in figures["views"].items():
        rows = entry.get("rows")
        duck = entry.get("duckdb_s")
        spark = entry.get("spark_s")
        verdict = entry.get("spark_error") or entry.get("duckdb_error") or (
            "yes" if entry.get("equal") else "function" if rows is None else
            f"NO ({entry['only_duckdb']} only in DuckDB, {entry['only_spark']} only in Spark)")
        print(f"{name:28} {'' if rows is None else f'{rows:,}':>9} {'' if duck is None else f'{duck:.2f}':>9} "
              f"{'' if spark is None else f'{spark:.1f}':>9}  {verdict}")
    print(f"DuckDB: ingest {figures['duckdb_ingest_s']:.1f} s, views {figures['duckdb_views_s']:.1f} s; "
          f"export-parquet {figures['export_parquet_s']:.1f} s")
    rss = figures["jvm_peak_rss_mb"]
    print(f"Spark: session {figures['spark_session_s']:.1f} s, views {figures['spark_views_s']:.1f} s, "
          f"JVM peak RSS {'?' if rss is None else f'{rss:,.0f} MB'}")
    equal = sum(1 for e in figures["views"].values() if e.get("equal"))
    compared = sum(1 for e in figures["views"].values() if "equal" in e)
    print(f"views with DuckDB's rows: {equal} of {compared} compared")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")


if __name__ == "__main__":
    main()
