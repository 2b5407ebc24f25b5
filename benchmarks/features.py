"""The build of one full match: the stored tables (agent_view, belief, the datasets, the goal tables, action_symbol)
and the views they read, as `pylogmine ingest` ends and `pylogmine build` does it.

    python benchmarks/features.py [--match STEM] [--repeat N] [--json]

Ingests the match into a fresh database (timed apart), then builds it from scratch `--repeat` times (each time in
a copy of the ingested file). Each build is a step of benchmarks/harness.py (wall and CPU seconds of all DuckDB
threads, peak RSS, load average, beside the reference loop, so figures from days with other load compare); per
stored table it prints its rows, the CPU and wall seconds of its part of the build (from the previous table's end
to its own, so the views it alone needs, such as perception for agent_view, count with it) and the MB it occupies
in the database file. Then it times SHELL_QUERIES in the duckdb CLI on the built file (target: under 1 s each),
and kick_dataset read from the raw tables with every relation a view (nothing stored; target: <= 1 s).
Results go to benchmarks/results/features.json.
"""

from __future__ import annotations

import re
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import duckdb

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import FULL_MATCH, Run, cpu_seconds, match_files, parser  # noqa: E402

import pylogmine  # noqa: E402
from pylogmine.build import _TEMP, build  # noqa: E402

#: DuckDB's block size: a table's stored MB is its blocks (pragma storage_info) times this
BLOCK_BYTES = 262144
TARGETS = "targets: <= 28 s CPU (1.5x the chain before the world model), then <= 5 s CPU and <= 3 s wall; " \
          "< 150 MB stored per real match"


class TimedConnection:
    """The build's connection, with every statement timed: a one-match build computes each view it needs as a temp
    table (`create ... temp table "__build_<name>"`) and each stored table's rows into it (`insert into <name>`), so
    the statements say which relation the seconds went to; the commits (where DuckDB writes the rows) and all other
    statements (creating the relations, the catalog queries) are counted apart."""

    _COMPUTE = re.compile(r'^create or replace temp table "' + re.escape(_TEMP) + r'(\w+)"')
    _STORE = re.compile(r"^insert into (?:\w+\.)?(\w+) by name")

    def __init__(self, con: duckdb.DuckDBPyConnection) -> None:
        self._con = con
        #: relation -> {"compute": [cpu, wall], "store": [cpu, wall]}
        self.spent: dict[str, dict[str, list[float]]] = {}

    def execute(self, sql: str, *args: Any) -> Any:
        found = self._COMPUTE.match(sql) or self._STORE.match(sql)
        if found is not None:
            name, part = found.group(1), "compute" if found.re is self._COMPUTE else "store"
        elif sql.startswith("commit"):
            name, part = "(commits)", "store"
        else:
            name, part = "(other statements)", "compute"
        wall, cpu = time.perf_counter(), cpu_seconds()
        result = self._con.execute(sql, *args)
        figures = self.spent.setdefault(name, {}).setdefault(part, [0.0, 0.0])
        figures[0] += cpu_seconds() - cpu
        figures[1] += time.perf_counter() - wall
        return result

    def __getattr__(self, name: str) -> Any:
        return getattr(self._con, name)


def stored_mb(con, name: str) -> float:
    """MB of the database file's blocks that hold the table's rows."""
    blocks = con.execute(
        f"""
        select count(distinct b) from (
            select block_id as b from pragma_storage_info('{name}') where persistent
            union all
            select unnest(additional_block_ids) from pragma_storage_info('{name}') where persistent
        )
        """).fetchone()[0]
    return blocks * BLOCK_BYTES / 1e6


def print_relations(relations: dict[str, dict[str, Any]]) -> None:
    """Stored tables first (their query and the writing of their rows), then the views only the build computes."""
    print(f"  {'stored table':18s} {'rows':>9s} {'CPU s':>7s} {'wall s':>7s} {'MB':>7s}")
    for name, r in relations.items():
        if r["stored"]:
            print(f"  {name:18s} {r['rows']:>9,} {spent(r, 'cpu'):7.2f} {spent(r, 'wall'):7.2f} {r['mb']:7.1f}")
    print(f"  {'view (not stored)':18s} {'':>9s} {'CPU s':>7s} {'wall s':>7s}")
    for name, r in relations.items():
        if not r["stored"]:
            print(f"  {name:18s} {'':>9s} {spent(r, 'cpu'):7.2f} {spent(r, 'wall'):7.2f}")


def spent(relation: dict[str, Any], what: str) -> float:
    """CPU or wall seconds of a relation: its query and the copy of its rows into the table, as the build ran them."""
    return relation.get(f"compute_{what}", 0.0) + relation.get(f"store_{what}", 0.0)


#: shell reads of the built file, each timed as a whole `duckdb -readonly FILE -c QUERY` (the CLI's start-up included)
SHELL_QUERIES = ("select * from kick_dataset limit 5", "select count(*) from perception")
SHELL_TARGET_S = 1.0
#: kick_dataset of one full match read with nothing stored
FROM_RAW_TARGET_S = 1.0


#: The least SQL that says what each of the kickers' visuals showed: every object at every show with a visual, its
#: distance and direction from the observer's face, kept where inside the cone or within the visible distance
#: (perception's rule, without the identity, quantisation and velocity that follow)
VISIBILITY = """
    with kickers as (
        select distinct side, unum from agent_action where sender = 'player' and action = 'kick'
    ),
    observers as (
        select a.cycle, a.stopped, a.side, a.unum, a.x, a.y, a.body + a.neck as face, a.view_width
        from agent_state as a
        semi join floor_see_event as v using (log_id, cycle, stopped, side, unum)
        semi join kickers as k using (side, unum)
    ),
    objects as (
        select cycle, stopped, side, unum, x, y from agent_state where is_alive
        union all
        select cycle, stopped, null, null, ball_x, ball_y from env_state
    ),
    pairs as (
        select
            sqrt((b.x - o.x) * (b.x - o.x) + (b.y - o.y) * (b.y - o.y)) as distance,
            degrees(atan2(b.y - o.y, b.x - o.x)) - o.face as raw_direction,
            o.view_width,
        from observers as o
        inner join objects as b using (cycle, stopped)
        where b.side is distinct from o.side or b.unum <> o.unum
    )
    select count(*) from pairs
    where abs(raw_direction - 360.0 * floor((raw_direction + 180.0) / 360.0)) < view_width / 2.0
        or distance <= ?
"""


def floor_from_raw(run: Run, ws: pylogmine.Workspace) -> None:
    """What kick_dataset from the raw tables cannot skip, however written: which shows carried a visual to each
    kicker (see_event: the server's send counter runs over every step since the player connected, so no show can be
    left out) and what each of those visuals showed (the memory has no horizon: an object a kicker last saw at
    kick-off is still in its world model, so every visual counts). Both timed on the same plain database."""
    with run.measure("floor from raw: see_event (the visual counter over every step)") as counter:
        ws.con.execute("create temp table floor_see_event as select * from see_event")
    counter.extra.update(rows=ws.con.execute("select count(*) from floor_see_event").fetchone()[0])
    with run.measure("floor from raw: what the kickers' visuals showed (geometry only)") as seen:
        rows = ws.con.execute(VISIBILITY, [ws.domain["perception"]["visible_distance"]]).fetchone()[0]
    seen.extra.update(rows=rows)
    total = counter.wall + seen.wall
    print(f"  floor of kick_dataset from the raw tables: {total:.2f} s wall ({counter.wall:.2f} + {seen.wall:.2f}), "
          f"{counter.cpu + seen.cpu:.2f} s CPU; target {FROM_RAW_TARGET_S} s")


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--match", type=Path, default=FULL_MATCH, help="match file stem (.rcg.gz and .rcl.gz)")
    p.add_argument("--repeat", type=int, default=1, help="build this many times from scratch, report the best")
    args = p.parse_args()
    run = Run("features")
    with tempfile.TemporaryDirectory() as tmp:
        raw = Path(tmp) / "raw.duckdb"
        with pylogmine.open(raw) as ws:
            with run.measure(f"ingest {args.match.name} (not counted)"):
                ws.ingest(match_files(args.match))
                ws.con.execute("checkpoint")
        raw_mb = raw.stat().st_size / 1e6
        for number in range(args.repeat):
            path = Path(tmp) / f"built{number}.duckdb"
            shutil.copy(raw, path)
            with pylogmine.open(path) as ws:
                ws.domain  # the domain file is read and checked before the clock starts
                timed = TimedConnection(ws.con)
                with run.measure(f"build {number + 1}") as step:
                    report = build(timed, ws.domain)
                    checkpoint = time.perf_counter(), cpu_seconds()
                    ws.con.execute("checkpoint")
                    timed.spent["(checkpoint)"] = {"store": [cpu_seconds() - checkpoint[1],
                                                             time.perf_counter() - checkpoint[0]]}
                relations = {}
                for name, parts in timed.spent.items():
                    stored = name in report.matches
                    rows = ws.con.execute(f"select count(*) from {name}").fetchone()[0] if stored else None
                    relations[name] = {"stored": stored, "rows": rows, "mb": stored_mb(ws.con, name) if stored else 0.0,
                                       **{f"{part}_{what}": round(figures[i], 3) for part, figures in parts.items()
                                          for i, what in enumerate(("cpu", "wall"))}}
            built_mb = path.stat().st_size / 1e6
            step.extra.update(raw_mb=round(raw_mb, 1), stored_mb=round(built_mb - raw_mb, 1), relations=relations)
            print(f"  database {raw_mb:.0f} MB raw -> {built_mb:.0f} MB built (+{built_mb - raw_mb:.0f} MB)")
            print_relations(relations)
        shell = shutil.which("duckdb") or str(Path(sys.executable).parent / "duckdb")
        for query in SHELL_QUERIES:  # what a user types first in the duckdb shell on the built file
            step, _ = run.command(f"duckdb shell: {query}", [shell, "-readonly", path, "-c", query], repeat=3)
            print(f"  [{'ok' if step.wall <= SHELL_TARGET_S else 'OVER TARGET'}: <= {SHELL_TARGET_S} s]")
        plain = Path(tmp) / "plain.duckdb"  # nothing stored: the chain below kick_dataset computed at the read
        shutil.copy(raw, plain)
        with pylogmine.open(plain) as ws:
            build(ws.con, ws.domain, plain=True)
            with run.measure("kick_dataset from the raw tables (every relation a view)") as step:
                ws.con.execute("create temp table kicks as select * from kick_dataset")
            step.extra.update(rows=ws.con.execute("select count(*) from kicks").fetchone()[0])
            print(f"  [{'ok' if step.wall <= FROM_RAW_TARGET_S else 'OVER TARGET'}: <= {FROM_RAW_TARGET_S} s]")
            floor_from_raw(run, ws)
    builds = [s for s in run.steps if s.label.startswith("build")]
    best = min(builds, key=lambda s: s.cpu)
    print(f"\nbest build of one full match: {best.wall:.2f} s wall, {best.cpu:.2f} s CPU, "
          f"+{best.extra['stored_mb']:.0f} MB stored, peak RSS {best.rss_mb:.0f} MB; "
          f"reference loop {run.reference:.2f} s; {TARGETS}")
    run.save(as_json=args.json)


if __name__ == "__main__":
    main()
