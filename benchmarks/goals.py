"""How long the fast-forward goal views (sql/goals) take on one full match; the issue's budget is 5 s for all of them.

Usage: python benchmarks/goals.py [MATCH_STEM_PATH] [--db FILE]
Ingests the match (rcg + rcl) into a fresh database unless --db names one that already holds it, builds the goal
views, then materialises each view on its own (every view recomputes the views below it, as a query would) and all of
them one after another, and prints the wall-clock seconds. Views are not cached by DuckDB, so each time is a full
recomputation from the raw tables.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import argparse
import tempfile
import time

import pylogmine

DEFAULT_MATCH = ROOT.parent / "shared" / "data" / "robocup" / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"
GOAL_VIEWS = ["touch_attempt", "ball_touch", "touch_lookahead", "kick_outcome", "tackle_outcome", "team_summary"]
BUDGET_SECONDS = 5.0


def materialise(ws: pylogmine.Workspace, view: str) -> tuple[int, float]:
    """Rows and seconds to compute a view completely (into a temporary table, so nothing is pruned away)."""
    start = time.perf_counter()
    ws.con.execute(f"create or replace temp table _bench as select * from {view}")
    seconds = time.perf_counter() - start
    rows = ws.con.execute("select count(*) from _bench").fetchone()[0]
    ws.con.execute("drop table _bench")
    return rows, seconds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("match", nargs="?", default=str(DEFAULT_MATCH), help="match path without .rcg.gz/.rcl.gz")
    parser.add_argument("--db", help="an existing database that already holds the match")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.db) if args.db else Path(tmp) / "bench.duckdb"
        with pylogmine.open(path) as ws:
            if not args.db:
                match = Path(args.match)
                start = time.perf_counter()
                ws.ingest([match.with_name(match.name + ".rcg.gz"), match.with_name(match.name + ".rcl.gz")])
                print(f"ingest {match.name}: {time.perf_counter() - start:.2f} s")
            start = time.perf_counter()
            ws.build_views(GOAL_VIEWS)
            print(f"create goal views: {time.perf_counter() - start:.2f} s")
            shows = ws.con.execute("select count(*) from env_state").fetchone()[0]
            print(f"{shows} shows")
            for view in GOAL_VIEWS:
                rows, seconds = materialise(ws, view)
                print(f"  {view:<16} {rows:>7} rows  {seconds:6.2f} s")
            start = time.perf_counter()
            for view in GOAL_VIEWS:
                materialise(ws, view)
            total = time.perf_counter() - start
    verdict = "within" if total <= BUDGET_SECONDS else "OVER"
    print(f"all goal views, one after another: {total:.2f} s ({verdict} the {BUDGET_SECONDS:.0f} s budget)")
    return 0 if total <= BUDGET_SECONDS else 1


if __name__ == "__main__":
    raise SystemExit(main())
