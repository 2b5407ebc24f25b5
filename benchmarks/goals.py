"""How long the fast-forward goal labels (sql/goals) take on one full match; the budget is 5 s for all of them.

Usage: python benchmarks/goals.py [MATCH_STEM_PATH] [--db FILE] [--json]
Ingests the match (rcg + rcl, no build) into a fresh database unless --db names one that already holds it, then
builds the goal relations: that step computes every label, since touch_attempt, ball_touch, kick_outcome and
tackle_outcome are stored tables built match by match (touch_lookahead and team_summary stay views). Then it reads
each relation completely on its own (a stored table's rows are copied, a view is recomputed from what it reads,
as a query would) and all of them one after another. The steps go to benchmarks/results/goals.json with the table
`budget`: the build and the reading of every relation, each against the budget.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from harness import FULL_MATCH, Run, match_files, parser

import pylogmine
from pylogmine import views

GOAL_VIEWS = ["touch_attempt", "ball_touch", "touch_lookahead", "kick_outcome", "tackle_outcome", "team_summary"]
BUDGET_SECONDS = 5.0


def materialise(ws: pylogmine.Workspace, view: str) -> int:
    """Compute a relation completely (into a temporary table, so nothing is pruned away); return its rows."""
    ws.con.execute(f"create or replace temp table _bench as select * from {views.qualified(view)}")
    rows = ws.con.execute("select count(*) from _bench").fetchone()[0]
    ws.con.execute("drop table _bench")
    return rows


def budget_rows(measured: list[tuple[str, float]], budget: float = BUDGET_SECONDS) -> list[list[Any]]:
    """The `budget` table: each (what, wall seconds) against the budget, and whether it is within it."""
    return [[what, budget, wall, wall <= budget] for what, wall in measured]


def main() -> int:
    p = parser(__doc__)
    p.add_argument("match", nargs="?", default=str(FULL_MATCH), help="match path without .rcg.gz/.rcl.gz")
    p.add_argument("--db", help="an existing database that already holds the match")
    args = p.parse_args()
    run = Run("goals")
    catalog = views.catalog()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.db) if args.db else Path(tmp) / "bench.duckdb"
        with pylogmine.open(path) as ws:
            if not args.db:
                with run.measure(f"ingest {Path(args.match).name}"):
                    ws.ingest(match_files(Path(args.match)))
            with run.measure("build the goal relations (every label computed)") as build:
                ws.build(GOAL_VIEWS)
            for view in GOAL_VIEWS:
                with run.measure(f"read {view}", **{"kept as": catalog[view].build.kind}) as step:
                    step.extra["rows"] = materialise(ws, view)
            with run.measure("read all goal relations, one after another") as total:
                for view in GOAL_VIEWS:
                    materialise(ws, view)
    rows = budget_rows([("build the goal relations", build.wall),
                        ("read all goal relations, one after another", total.wall)])
    run.table("budget", [("what", ""), ("budget s", ".0f"), ("wall s", ".2f"), ("within", "")], rows)
    run.save(args.json, args.results)
    for what, limit, wall, within in rows:
        print(f"{what}: {wall:.2f} s wall ({'within' if within else 'OVER'} the {limit:.0f} s budget)")
    return 0 if all(row[3] for row in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
