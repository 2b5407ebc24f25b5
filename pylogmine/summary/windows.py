"""Database mode: summarise a team's own action windows (``pylogmine summarize --db DB --team T --length L``).

D is every window of L consecutive symbols of one player within one play segment of the team
(sql/summary/summary_action_window.sql over the action_symbol view), the taxonomy is the database's
``taxonomy_closure``. The run, D and the chosen summary are stored in summary_run, summary_element and
summary_tuple, so ``select * from summary_measure`` in the database shows the same measures the command
printed. Counting and selection run in a private in-memory copy (D and the closure only): the views
over the whole database are not re-evaluated for every candidate query.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import duckdb

from .. import db
from ..build import create_views
from ..errors import NotFoundError
from ..progress import BUILD, Progress, Steps, prefixed, tracking
from ..sequences.session import close_private
from . import api, store

#: The progress stages of collecting D from the database (prepare_run) and copying it to a private database
WINDOWS = "select windows"
PRIVATE = "copy D to a private database"


def prepare_run(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], team: str, length: int,
                log_id: str | None = None, progress: Progress | None = None) -> int:
    """Create the summary views in the database, register a run and fill its D from the team's windows.

    `progress` hears of WINDOWS (2 steps: the views, the windows) and, when views are not built yet, of the
    build's stages as "build <stage>"."""
    steps = Steps(con, progress, {WINDOWS: 2})
    create_views(con, domain, store.summary_view_names(), progress=prefixed(progress, BUILD))
    steps.advance(WINDOWS)
    run_id = store.new_run(con, None, source="db", log_id=log_id, team=team, length=length)
    with tracking(con, progress):
        steps.run(WINDOWS, "insert into summary_element select run_id, seq from summary_action_window "
                  "where run_id = ?", [run_id])
    n = con.execute("select count(*) from summary_element where run_id = ?", [run_id]).fetchall()[0][0]
    if n == 0:
        teams = con.execute("select distinct team || ' (' || side || ')' from action_symbol order by 1").fetchall()
        con.execute("delete from summary_run where run_id = ?", [run_id])
        raise NotFoundError(
            f"team {team!r} has no window of {length} symbols"
            + (f"; teams: {', '.join(t for (t,) in teams)}" if teams else " (ingest an rcl first)")
        )
    return run_id


def summarize_connection(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], team: str, length: int,
                         log_id: str | None = None, progress: Progress | None = None,
                         **options: Any) -> api.SummaryResult:
    """Choose a summary of the team's windows and store it (summary_run / summary_element / summary_tuple).

    `progress(stage, done, total)` (pylogmine.progress) hears of WINDOWS (prepare_run), PRIVATE (one step), then
    of api.summarize_run's stages."""
    api.check_options(**{k: options.get(k) for k in ("k", "budget", "min_accuracy", "time_limit")})
    run_id = prepare_run(con, domain, team, length, log_id, progress)
    copy = Steps(None, progress, {PRIVATE: 1})
    try:
        elements = [s for (s,) in con.execute(
            "select seq from summary_element where run_id = ?", [run_id]).fetchall()]
        closure = con.execute("select item, ancestor, distance from taxonomy_closure").df()
        mem = store.closure_connection(closure)
        try:
            mem_run = store.new_run(mem, elements, length=length)
            copy.advance(PRIVATE)
            result = api.summarize_run(mem, mem_run, progress=progress, **options)
        finally:
            close_private(mem)
    except BaseException:  # refused as too large, failed, or Ctrl-C: the database keeps no half-made run
        for table in ("summary_tuple", "summary_element", "summary_run"):
            con.execute(f"delete from {table} where run_id = ?", [run_id])
        raise
    frame = result.summary
    store.put_summary(con, run_id, zip(frame["pattern"], frame["freq"]), gains=frame["gain"])
    sel = result.selection
    con.execute(
        "update summary_run set method = ?, k = ?, budget = ?, min_accuracy = ?, accuracy = ?, "
        "optimum_bound = ? where run_id = ?",
        [sel.method, options.get("k"), options.get("budget"), options.get("min_accuracy"),
         result.measures["accuracy"],
         None if sel.optimum is None or options.get("min_accuracy") is not None else sel.optimum / sel.n, run_id],
    )
    return api.SummaryResult(run_id, frame, result.measures, sel)


def summarize_team(db_path: str | Path, team: str, length: int, log_id: str | None = None,
                   domain: str | Path | None = None, progress: Progress | None = None,
                   **options: Any) -> api.SummaryResult:
    """:func:`summarize_connection` on a database file."""
    from ..domain import load_domain

    chosen = load_domain(domain)
    con = db.connect(db_path)
    try:
        return summarize_connection(con, chosen, team, length, log_id, progress=progress, **options)
    finally:
        con.close()
