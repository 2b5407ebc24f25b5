"""The Part II next-action prior as a Part I feature (`prior` in a feature-set name; thesis ch. 10's plan).

For each dataset row, the player's previous L - 1 action symbols in the same play segment (view action_symbol,
joined on the command's rcl line and position) are the prefix; a stored summary run (pylogmine.summary,
`Workspace.summarize`) gives P(next symbol | prefix), and the probabilities of the action's most frequent symbols
become `prior_<symbol>` columns (NaN when the prefix is too short or no summary tuple covers it).

The prefix is history only, but the summary's counts come from whatever windows its run was built on: a run over the
same logs as the test rows has seen their windows. For a clean estimate build the run on other matches (its log_id).
"""

from __future__ import annotations

import duckdb
import pandas as pd

from ..errors import NotFoundError
from .data import relation_exists


def latest_run(con: duckdb.DuckDBPyConnection, team: str) -> int | None:
    """The team's most recent stored summary run, if any."""
    if not relation_exists(con, "summary_run"):
        return None
    row = con.execute("select max(run_id) from summary_run where team = ? and length >= 2", [team]).fetchone()
    return None if row is None or row[0] is None else int(row[0])


def attach_prior(con: duckdb.DuckDBPyConnection, frame: pd.DataFrame, action: str, team: str,
                 run_id: int | None = None, top: int = 20) -> tuple[pd.DataFrame, dict]:
    """The frame with `prior_*` columns from a summary run (the team's latest when run_id is None)."""
    from ..summary.priors import NextActionPrior, prior_features

    run_id = run_id if run_id is not None else latest_run(con, team)
    if run_id is None:
        raise NotFoundError(f"no stored summary run for team {team!r}: run `pylogmine summarize` (or "
                          f"Workspace.summarize) first")
    length = con.execute("select length from summary_run where run_id = ?", [run_id]).fetchone()[0]
    lags = ", ".join(f"lag(symbol, {k}) over w as h{k}" for k in range(length - 1, 0, -1))
    prefixes = con.execute(f"""
        select log_id, line_no, cmd_index, {lags}
        from action_symbol
        where team = ?
        window w as (partition by log_id, side, unum, segment_id order by seq_no)
    """, [team]).df()
    candidates = [s for (s,) in con.execute(
        "select symbol from action_symbol where team = ? and action = ? group by symbol "
        "order by count(*) desc, symbol limit ?", [team, action, top]).fetchall()]
    keyed = frame[["log_id", "line_no", "cmd_index"]].merge(prefixes, how="left", on=["log_id", "line_no",
                                                                                       "cmd_index"])
    history = [f"h{k}" for k in range(length - 1, 0, -1)]
    rows = keyed[history].to_numpy(dtype=object)
    complete = [all(isinstance(v, str) for v in row) for row in rows]
    tuples = con.execute("select pattern, cnt from summary_tuple where run_id = ? order by tuple_id",
                         [run_id]).fetchall()
    prior = NextActionPrior.from_connection(con, tuples)
    features = prior_features(prior, [tuple(r) if ok else ("",) * (length - 1) for r, ok in zip(rows, complete)],
                              candidates)
    features.loc[[not ok for ok in complete], :] = float("nan")
    features.index = frame.index
    out = pd.concat([frame, features.add_prefix("")], axis=1)
    info = {"team": team, "action": action, "run_id": run_id, "length": int(length), "candidates": candidates,
            "covered": float(features.notna().any(axis=1).mean()) if len(features) else 0.0}
    return out, info
