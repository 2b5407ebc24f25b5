"""Database mode: summarise a team's own action windows (``pylogmine summarize --db DB --team T --length L``).

D is every window of L consecutive symbols of one player within one play segment of the team
(sql/summary/summary_action_window.sql over the action_symbol view), the taxonomy is the database's
``taxonomy_closure``. The run, D and the chosen summary are stored in summary_run, summary_element and
summary_tuple, so ``select * from summary_measure`` in the database shows the same measures the command
printed. Counting and selection run in a private in-memory copy (D and the closure only): the views
over the whole database are not re-evaluated for every candidate query. A database attached read-only gives the
same summary from the same D, not stored.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import duckdb

from .. import db
from ..build import create_views
from ..errors import NotFoundError
from ..progress import BUILD, Progress, Steps, prefixed, tracking
from ..sequences.session import close_private, render_with
from . import api, store

#: The progress stages of collecting D from the database (prepare_run) and copying it to a private database
WINDOWS = "select windows"
PRIVATE = "copy D to a private database"


def _no_windows(con: duckdb.DuckDBPyConnection, team: str, length: int, log_id: str | None) -> NotFoundError:
    if log_id is not None and not con.execute("select count(*) from log where log_id = ?", [log_id]).fetchone()[0]:
        logs = [l for (l,) in con.execute("select log_id from log order by log_id").fetchall()]
        return NotFoundError(f"no match with log id {log_id!r}; log ids: {', '.join(logs) or 'none'}")
    teams = con.execute("select distinct team || ' (' || side || ')' from action_symbol order by 1").fetchall()
    return NotFoundError(
        f"team {team!r} has no window of {length} symbols"
        + (f" in match {log_id}" if log_id is not None else "")
        + (f"; teams: {', '.join(t for (t,) in teams)}" if teams else " (ingest an rcl first)")
    )


def prepare_run(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], team: str, length: int,
                log_id: str | None = None, progress: Progress | None = None) -> int:
    """Create the summary views in the database, then register a run and fill its D from the team's windows in
    a transaction the caller ends: commit once the summary is stored, rollback on any failure (a refused or
    stopped run leaves the file byte for byte as it was, which deleting the rows again would not).

    `progress` hears of WINDOWS (2 steps: the views, the windows) and, when views are not built yet, of the
    build's stages as "build <stage>"."""
    steps = Steps(con, progress, {WINDOWS: 2})
    create_views(con, domain, store.summary_view_names(), progress=prefixed(progress, BUILD))
    steps.advance(WINDOWS)
    con.execute("begin transaction")
    try:
        run_id = store.new_run(con, None, source="db", log_id=log_id, team=team, length=length)
        with tracking(con, progress):
            steps.run(WINDOWS, "insert into summary_element select run_id, seq from internal.summary_action_window "
                      "where run_id = ?", [run_id])
        n = con.execute("select count(*) from summary_element where run_id = ?", [run_id]).fetchall()[0][0]
        if n == 0:
            raise _no_windows(con, team, length, log_id)
    except BaseException:
        con.execute("rollback")
        raise
    return run_id


def read_windows(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], team: str, length: int,
                 log_id: str | None = None) -> list[str]:
    """The team's windows without registering a run (a read-only database cannot hold one): the SQL of
    summary_action_window over a one-row request in place of summary_run."""
    create_views(con, domain, store.summary_view_names())  # on a read-only file: checks they are fresh
    con.execute("create or replace temp table _summary_request as select 0 as run_id, ?::varchar as team, "
                "?::integer as length, ?::varchar as log_id", [team, length, log_id])
    try:
        windows = render_with("summary_action_window", domain, {"summary_run": "temp._summary_request"})
        elements = [seq for (seq,) in con.execute(f"select seq from ({windows})").fetchall()]
    finally:
        con.execute("drop table if exists temp._summary_request")
    if not elements:
        raise _no_windows(con, team, length, log_id)
    return elements


def _choose(con: duckdb.DuckDBPyConnection, elements: list[str], length: int, options: dict[str, Any],
            progress: Progress | None = None) -> api.SummaryResult:
    """Count and select in a private in-memory database holding D and the database's taxonomy closure."""
    copy = Steps(None, progress, {PRIVATE: 1})
    closure = con.execute("select item, ancestor, distance from taxonomy_closure").df()
    mem = store.closure_connection(closure)
    try:
        run = store.new_run(mem, elements, length=length)
        copy.advance(PRIVATE)
        return api.summarize_run(mem, run, progress=progress, **options)
    finally:
        close_private(mem)


def summarize_connection(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], team: str, length: int,
                         log_id: str | None = None, progress: Progress | None = None,
                         **options: Any) -> api.SummaryResult:
    """Choose a summary of the team's windows and store it (summary_run / summary_element / summary_tuple); on a
    database attached read-only the same summary, not stored (run_id None).

    `progress(stage, done, total)` (pylogmine.progress) hears of WINDOWS (prepare_run), PRIVATE (one step), then
    of api.summarize_run's stages."""
    api.check_options(**{k: options.get(k) for k in ("k", "budget", "min_accuracy", "time_limit")})
    if db.is_read_only(con):
        result = _choose(con, read_windows(con, domain, team, length, log_id), length, options, progress)
        return api.SummaryResult(None, result.summary, result.measures, result.selection)
    run_id = prepare_run(con, domain, team, length, log_id, progress)
    try:  # refused as too large, failed, or Ctrl-C: the database keeps no half-made run
        elements = [s for (s,) in con.execute(
            "select seq from summary_element where run_id = ?", [run_id]).fetchall()]
        result = _choose(con, elements, length, options, progress)
        frame = result.summary
        store.put_summary(con, run_id, zip(frame["pattern"], frame["freq"]), gains=frame["gain"])
        sel = result.selection
        con.execute(
            "update summary_run set method = ?, k = ?, budget = ?, min_accuracy = ?, accuracy = ?, "
            "optimum_bound = ? where run_id = ?",
            [sel.method, options.get("k"), options.get("budget"), options.get("min_accuracy"),
             result.measures["accuracy"],
             None if sel.optimum is None or options.get("min_accuracy") is not None else sel.optimum / sel.n,
             run_id],
        )
        con.execute("commit")
    except BaseException:
        con.execute("rollback")
        raise
    return api.SummaryResult(run_id, frame, result.measures, sel)


def summarize_team(db_path: str | Path, team: str, length: int, log_id: str | None = None,
                   domain: str | Path | None = None, progress: Progress | None = None,
                   **options: Any) -> api.SummaryResult:
    """:func:`summarize_connection` on a database file."""
    from ..domain.stored import database_domain

    con = db.connect_reading(db_path)
    try:
        chosen = database_domain(con, domain)
        return summarize_connection(con, chosen, team, length, log_id, progress=progress, **options)
    finally:
        con.close()
