"""Database mode: count (or export) a pylogmine database's own action_symbol sequences.

A sequence is one player's symbols within one play segment (sql/sequences/action_symbol.sql), at least
`symbols.min_sequence_length` long. The taxonomy is sql/sequences/taxonomy_edge.sql over exactly the selected
commands (one team's, with --team), so the edges say what that selection's raw values reach. Results go to two
tables SQL users and later steps read:

  pattern_run  one row per counting run: settings, selection, sizes, time;
  pattern      one row per frequent pattern of a run: the pattern (items separated by spaces), its items as a list,
               length, support, and per item its level: the fewest coarsening steps from a logged symbol (0 = a
               symbol as logged, higher = more general).

On a database attached read-only the run is counted the same way but not stored (its run_id is None).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import duckdb
import pandas as pd

from .. import db
from ..build import create_views
from ..progress import BUILD, Progress, Steps, prefixed, tracking
from .counting import LOAD, MiningParams, MiningStats, PatternCounter
from .formats import InputError, find_cycle, open_text_out, write_patterns
from .session import closure_sql, render_with, tuned

SEQUENCE_VIEWS = ["action_symbol", "taxonomy_edge", "taxonomy_closure"]
#: Progress stages of database mode, besides the counting's own (pylogmine.sequences.counting)
SELECT = "select sequences"
STORE = "store patterns"


@dataclass
class DatabaseRun:
    """One counting run: its id in pattern_run (None: not stored, the database is read-only), its sizes, and its
    patterns sorted as in file mode."""

    run_id: int | None
    stats: MiningStats
    patterns: pd.DataFrame

    def write(self, out: str | Path) -> int:
        """Write `items<TAB>support` lines, as file mode does; return how many."""
        return write_patterns(zip(self.patterns["pattern"].tolist(), self.patterns["support"].tolist()), out)


@dataclass
class Exported:
    seq_path: Path
    tax_path: Path
    n_sequences: int
    n_items: int
    n_edges: int


def _select(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], team: str | None,
            progress: Progress | None = None) -> None:
    """Materialise the selected sequences and their taxonomy as temporary tables (_mine_selected, _mine_tax_edge).

    `progress` hears of SELECT (3 steps: the views, the sequences, the taxonomy) and, when the views are not built
    yet, of the build's stages as "build <stage>"."""
    steps = Steps(con, progress, {SELECT: 3})
    create_views(con, domain, SEQUENCE_VIEWS, progress=prefixed(progress, BUILD))
    steps.advance(SELECT)
    min_length = int(domain.symbols_sql.min_sequence_length)
    steps.run(
        SELECT,
        f"""
        create or replace temp table _mine_selected as
        select
            *,
            (dense_rank() over (order by log_id, segment_id, side, unum) - 1)::uinteger as sid,
        from action_symbol
        where sequence_length >= {min_length} and ($team::varchar is null or team = $team)
        """,
        {"team": team},
    )
    if con.execute("select count(*) from _mine_selected").fetchone()[0] == 0:
        teams = [r[0] for r in con.execute("select distinct team from action_symbol order by 1").fetchall()]
        which = f"team {team!r}" if team is not None else "the database"
        raise InputError(
            f"{which} has no action sequences of {min_length} or more symbols"
            + (f"; teams: {', '.join(map(str, teams))}" if teams else " (ingest an rcl first)")
        )
    edges = render_with("taxonomy_edge", domain, {"action_symbol": "_mine_selected"})
    steps.run(SELECT, f"create or replace temp table _mine_tax_edge as {edges}")


def _load(con: duckdb.DuckDBPyConnection, progress: Progress | None = None) -> int:
    """The engine's integer tables from the selection; return the number of nodes (stage LOAD, 4 tables)."""
    steps = Steps(con, progress, {LOAD: 4})
    steps.run(LOAD, """
        create or replace temp table _mine_node as
        select (row_number() over (order by name))::uinteger as id, name
        from (
            select symbol as name from _mine_selected
            union select child from _mine_tax_edge
            union select parent from _mine_tax_edge
        )
        """)
    steps.run(LOAD, """
        create or replace temp table _mine_seq as
        select s.sid, (s.seq_no - 1)::uinteger as pos, n.id as item
        from _mine_selected as s join _mine_node as n on n.name = s.symbol
        """)
    steps.run(LOAD, """
        create or replace temp table _mine_edge as
        select c.id as child, p.id as parent
        from _mine_tax_edge as e
        join _mine_node as c on c.name = e.child
        join _mine_node as p on p.name = e.parent
        """)
    cycle = find_cycle(con.execute("select child, parent from _mine_edge").fetchall())
    if cycle is not None:
        names = dict(con.execute("select id, name from _mine_node").fetchall())
        raise InputError(
            "the domain's levels make the taxonomy cyclic (two levels give the same label?): "
            + " -> ".join(names[i] for i in cycle)
        )
    steps.run(LOAD, f"""
        create or replace temp table _mine_anc as
        select i.id as item, a.id as ancestor
        from ({closure_sql('_mine_tax_edge')}) as c
        join _mine_node as i on i.name = c.item
        join _mine_node as a on a.name = c.ancestor
        union
        select id, id from _mine_node
        """)
    return con.execute("select count(*) from _mine_node").fetchone()[0]


def load_input(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], team: str | None = None,
               progress: Progress | None = None) -> int:
    """The selected sequences as the counting's integer tables (`_mine_seq`, `_mine_anc`, `_mine_edge`, with
    `_mine_node` naming the ids); return the number of nodes. Any engine counts from these (PatternCounter here,
    pylogmine.engines.spark_counting on Spark)."""
    _select(con, domain, team, progress)
    return _load(con, progress)


#: the decoded patterns (`_mine_decoded`) with each item's level (`_mine_level`): the columns of `pattern` after run_id
_PATTERNS = """
    with slot as (
        select pattern, unnest(items) as name, generate_subscripts(items, 1) as slot
        from _mine_decoded
    ),
    levelled as (
        select s.pattern, list(coalesce(l.level, 0) order by s.slot) as levels
        from slot as s left join _mine_level as l on l.name = s.name
        group by s.pattern
    )
    select d.pattern, d.items, d.length, d.support, v.levels
    from _mine_decoded as d join levelled as v on v.pattern = d.pattern
"""
_ORDER = "order by support desc, pattern"


def _store(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], params: MiningParams, team: str | None,
           stats: MiningStats, steps: Steps) -> int:
    """Write the run and its decoded patterns (`_mine_decoded`) in one transaction; return the run id."""
    con.execute("begin transaction")
    try:
        run_id = con.execute("select coalesce(max(run_id), 0) + 1 from pattern_run").fetchone()[0]
        con.execute(
            "insert into pattern_run values (?, current_timestamp, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            [run_id, team, params.min_support, params.gap, params.max_len, params.occurrences, params.closed,
             stats.n_sequences, stats.n_items, stats.n_nodes, stats.n_patterns, stats.seconds,
             str(domain.path)],
        )
        steps.run(STORE, f"insert into pattern select {int(run_id)}, * from ({_PATTERNS})")
        con.execute("commit")
    except Exception:
        con.execute("rollback")
        raise
    return run_id


def mine_connection(
    con: duckdb.DuckDBPyConnection,
    domain: dict[str, Any],
    params: MiningParams,
    team: str | None = None,
    threads: int | None = None,
    progress: Progress | None = None,
) -> DatabaseRun:
    """Count the selected sequences; store the run in pattern_run and its patterns in pattern (unless the
    database is read-only).

    `progress(stage, done, total)` (pylogmine.progress) hears of SELECT, LOAD, the counting's stages
    (PatternCounter.run) and STORE (the items' levels, the decoded patterns, the stored rows, reading them back)."""
    params.check()
    started = time.perf_counter()
    with tuned(con, threads), tracking(con, progress):
        n_nodes = load_input(con, domain, team, progress)
        counter = PatternCounter(con, n_nodes, params)
        stats = counter.run(progress)
        steps = Steps(con, progress, {STORE: 4})
        steps.run(STORE, f"""
            create or replace temp table _mine_level as
            select c.ancestor as name, min(c.distance)::integer as level
            from ({closure_sql('_mine_tax_edge')}) as c
            semi join _mine_selected as s on s.symbol = c.item
            group by c.ancestor
            """)
        steps.run(STORE, f"create or replace temp table _mine_decoded as {counter.decoded()}")
        stats.seconds = time.perf_counter() - started
        if db.is_read_only(con):
            run_id = None
            with steps.step(STORE):
                patterns = con.execute(
                    f"select pattern, length, support, items, levels from ({_PATTERNS}) {_ORDER}").df()
        else:
            run_id = _store(con, domain, params, team, stats, steps)
            with steps.step(STORE):
                patterns = con.execute(
                    f"select pattern, length, support, items, levels from pattern where run_id = ? {_ORDER}", [run_id]
                ).df()
    return DatabaseRun(run_id, stats, patterns)


def mine_database(path: str | Path, params: MiningParams, team: str | None = None,
                  threads: int | None = None, progress: Progress | None = None) -> DatabaseRun:
    """`pylogmine mine --db`: open the database with its default domain and count (read-only: not stored)."""
    from ..domain.stored import database_domain

    con = db.connect_reading(path)
    try:
        return mine_connection(con, database_domain(con), params, team=team, threads=threads, progress=progress)
    finally:
        con.close()


def export_connection(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], prefix: str | Path,
                      team: str | None = None) -> Exported:
    """Write PREFIX.seq (one sequence a line, symbols separated by spaces) and PREFIX.tax (`child parent` lines)."""
    prefix = Path(prefix)
    seq_path = prefix.with_name(prefix.name + ".seq")
    tax_path = prefix.with_name(prefix.name + ".tax")
    with tuned(con):
        _select(con, domain, team)
        lines = con.execute(
            "select string_agg(symbol, ' ' order by seq_no) from _mine_selected group by sid order by sid"
        ).fetchall()
        edges = con.execute("select child, parent from _mine_tax_edge order by child, parent").fetchall()
        n_items = con.execute("select count(*) from _mine_selected").fetchone()[0]
    with open_text_out(seq_path) as handle:
        for (line,) in lines:
            handle.write(line + "\n")
    with open_text_out(tax_path) as handle:
        for child, parent in edges:
            handle.write(f"{child} {parent}\n")
    return Exported(seq_path, tax_path, len(lines), int(n_items), len(edges))


def export_database(path: str | Path, prefix: str | Path, team: str | None = None) -> Exported:
    """`pylogmine export-sequences` (it only reads: a database this process may not write is opened read-only)."""
    from ..domain.stored import database_domain

    con = db.connect_reading(path)
    try:
        return export_connection(con, database_domain(con), prefix, team=team)
    finally:
        con.close()
