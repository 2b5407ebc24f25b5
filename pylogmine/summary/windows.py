"""Database mode: summarise a team's own action windows (``pylogmine summarize --db DB --team T --length L``).

D is every window of L consecutive symbols of one player within one play segment of the team
(sql/summary/summary_action_window.sql over issue 5's action_symbol), the taxonomy is the database's
``taxonomy_closure``. The run, D and the chosen summary are stored in summary_run, summary_element and
summary_tuple, so ``select * from summary_measure`` in the database shows the same measures the command
printed. Counting and selection run in a private in-memory copy (D and the closure only): the views
over the whole database are not re-evaluated for every candidate query.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .. import views
from ..workspace import Workspace
from ..sequences.session import close_private
from . import api, store


def prepare_run(ws: Workspace, team: str, length: int, log_id: str | None = None) -> int:
    """Create the summary views in the workspace, register a run and fill its D from the team's windows."""
    ws.con.execute("set enable_progress_bar = false")  # the command's stdout is JSON
    views.create_views(ws.con, ws.domain, store.summary_view_names())
    run_id = store.new_run(ws.con, None, source="db", log_id=log_id, team=team, length=length)
    ws.con.execute(
        "insert into summary_element select run_id, seq from summary_action_window where run_id = ?", [run_id]
    )
    n = ws.con.execute("select count(*) from summary_element where run_id = ?", [run_id]).fetchall()[0][0]
    if n == 0:
        teams = ws.con.execute("select distinct team || ' (' || side || ')' from action_symbol order by 1").fetchall()
        ws.con.execute("delete from summary_run where run_id = ?", [run_id])
        raise ValueError(
            f"team {team!r} has no window of {length} symbols"
            + (f"; teams: {', '.join(t for (t,) in teams)}" if teams else " (ingest an rcl first)")
        )
    return run_id


def summarize_workspace(ws: Workspace, team: str, length: int, log_id: str | None = None,
                        **options: Any) -> api.SummaryResult:
    """Choose a summary of the team's windows and store it (summary_run / summary_element / summary_tuple)."""
    api.check_options(**{k: options.get(k) for k in ("k", "budget", "min_accuracy", "time_limit")})
    run_id = prepare_run(ws, team, length, log_id)
    try:
        elements = [s for (s,) in ws.con.execute(
            "select seq from summary_element where run_id = ?", [run_id]).fetchall()]
        closure = ws.con.execute("select item, ancestor, distance from taxonomy_closure").df()
        mem = store.closure_connection(closure)
        try:
            mem_run = store.new_run(mem, elements, length=length)
            result = api.summarize_run(mem, mem_run, **options)
        finally:
            close_private(mem)
    except BaseException:  # refused as too large, failed, or Ctrl-C: the database keeps no half-made run
        for table in ("summary_tuple", "summary_element", "summary_run"):
            ws.con.execute(f"delete from {table} where run_id = ?", [run_id])
        raise
    frame = result.summary
    store.put_summary(ws.con, run_id, zip(frame["pattern"], frame["freq"]), gains=frame["gain"])
    sel = result.selection
    ws.con.execute(
        "update summary_run set method = ?, k = ?, budget = ?, min_accuracy = ?, accuracy = ?, "
        "optimum_bound = ? where run_id = ?",
        [sel.method, options.get("k"), options.get("budget"), options.get("min_accuracy"),
         result.measures["accuracy"],
         None if sel.optimum is None or options.get("min_accuracy") is not None else sel.optimum / sel.n, run_id],
    )
    return api.SummaryResult(run_id, frame, result.measures, sel)


def summarize_team(db_path: str | Path, team: str, length: int, log_id: str | None = None,
                   domain: str | Path | None = None, **options: Any) -> api.SummaryResult:
    """:func:`summarize_workspace` on a database file."""
    with Workspace(db_path, domain) as ws:
        return summarize_workspace(ws, team, length, log_id, **options)
