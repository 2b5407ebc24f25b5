"""How long the fast-forward goal views (sql/goals) take on one full match; the budget is 5 s for all of them.

Usage: python benchmarks/goals.py [MATCH_STEM_PATH] [--db FILE] [--json]
Ingests the match (rcg + rcl) into a fresh database unless --db names one that already holds it, builds the goal
views, then materialises each view on its own (every view recomputes the views below it, as a query would) and all of
them one after another. Views are not cached by DuckDB, so each time is a full recomputation from the raw tables.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from harness import FULL_MATCH, Run, match_files, parser

import pylogmine

GOAL_VIEWS = ["touch_attempt", "ball_touch", "touch_lookahead", "kick_outcome", "tackle_outcome", "team_summary"]
BUDGET_SECONDS = 5.0


def materialise(ws: pylogmine.Workspace, view: str) -> int:
    """Compute a view completely (into a temporary table, so nothing is pruned away); return its rows."""
    ws.con.execute(f"create or replace temp table _bench as select * from {view}")
    rows = ws.con.execute("select count(*) from _bench").fetchone()[0]
    ws.con.execute("drop table _bench")
    return rows


def main() -> int:
    p = parser(__doc__)
    p.add_argument("match", nargs="?", default=str(FULL_MATCH), help="match path without .rcg.gz/.rcl.gz")
    p.add_argument("--db", help="an existing database that already holds the match")
    args = p.parse_args()
    run = Run("goals")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.db) if args.db else Path(tmp) / "bench.duckdb"
        with pylogmine.open(path) as ws:
            if not args.db:
                with run.measure(f"ingest {Path(args.match).name}"):
                    ws.ingest(match_files(Path(args.match)))
            with run.measure("create goal views"):
                ws.build_views(GOAL_VIEWS)
            for view in GOAL_VIEWS:
                with run.measure(view) as step:
                    step.extra["rows"] = materialise(ws, view)
            with run.measure("all goal views, one after another") as total:
                for view in GOAL_VIEWS:
                    materialise(ws, view)
    run.save(args.json, args.results)
    verdict = "within" if total.wall <= BUDGET_SECONDS else "OVER"
    print(f"all goal views: {total.wall:.2f} s ({verdict} the {BUDGET_SECONDS:.0f} s budget)")
    return 0 if total.wall <= BUDGET_SECONDS else 1


if __name__ == "__main__":
    raise SystemExit(main())
