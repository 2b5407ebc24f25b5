"""Reading the learning datasets from the database: every input of the flow is a dataset view and, for the
goal features, a fast-forward view (kick_outcome, tackle_outcome), joined and sampled in SQL.

One dataset per (team, role): a team's outfield players are merged into one agent (thesis 3.3.1) and the goalie,
whose policy differs, is its own dataset.
"""

from __future__ import annotations

from dataclasses import dataclass

import duckdb
import numpy as np
import pandas as pd

from ..errors import ViewError
from ..domain.sql import ident
from .config import ActionSpec, LearnConfig

KEYS = ["log_id", "cycle", "stopped", "side", "unum"]


def relation_exists(con: duckdb.DuckDBPyConnection, name: str) -> bool:
    found = con.execute(
        "select count(*) from information_schema.tables where table_name = ?", [name]
    ).fetchone()[0]
    return bool(found)


#: The omniscient views the `oracle` feature-set part reads (their columns are prefixed oracle_), joined to a
#: dataset on its identity columns only when a feature set asks for them.
ORACLE_VIEWS = ("agent_view_oracle", "belief_oracle")


def dataset_sql(con: duckdb.DuckDBPyConnection, spec: ActionSpec, config: LearnConfig,
                teams: list[str] | None = None, columns: list[str] | None = None,
                oracle: bool = False) -> tuple[str, list[object]]:
    """The query behind one action's learning rows, with its parameters.

    - the fast-forward label joins as `ff_label` when the action has a goal view in the database;
    - `same_cycle_as` keeps the rows whose player executed that other action at the same (cycle, stopped);
    - `sample` keeps up to N rows per (team, goalie flag), chosen by a seeded hash of the row's key, so the sample
      is the same on every run and on every machine, and independent of row order;
    - `oracle` joins the omniscient views' oracle_ columns (ORACLE_VIEWS) for the `oracle` comparison.

    Every name from the domain file (the dataset and goal views, the columns) is quoted by sqlglot.
    """
    select = "d.*" if columns is None else ", ".join(
        f"d.{ident(c)}" for c in dict.fromkeys(KEYS + ["team", "is_goalie"] + columns))
    params: list[object] = []
    joins, filters = "", []
    if spec.goal_view and relation_exists(con, spec.goal_view) and columns is None:
        joins += (f" left join (select log_id, cycle, stopped, side, unum, any_value(label) as ff_label"
                  f" from {ident(spec.goal_view)} group by all) as g using (log_id, cycle, stopped, side, unum)")
        select += ", g.ff_label"
    if spec.same_cycle_as:
        other = config.action(spec.same_cycle_as).dataset
        filters.append(f"exists (select 1 from {ident(other)} as o where o.log_id = d.log_id and o.cycle = d.cycle"
                       f" and o.stopped = d.stopped and o.side = d.side and o.unum = d.unum)")
    if teams:
        filters.append(f"d.team in ({', '.join('?' for _ in teams)})")
        params += list(teams)
    if oracle and columns is None:
        for i, view in enumerate(ORACLE_VIEWS):
            joins += f" inner join {view} as o{i} using (log_id, cycle, stopped, side, unum)"
            select += f", columns(o{i}.* exclude (log_id, cycle, stopped, side, unum))"
    where = f" where {' and '.join(filters)}" if filters else ""
    qualify = ""
    if spec.sample:
        qualify = (" qualify row_number() over (partition by d.team, d.is_goalie order by"
                   " hash(d.log_id, d.cycle, d.stopped, d.side, d.unum, ?::integer)) <= ?")
        params += [config.seed, int(spec.sample)]
    sql = (f"select {select} from {ident(spec.dataset)} as d{joins}{where}{qualify}"
           f" order by d.team, d.is_goalie, d.log_id, d.cycle, d.stopped, d.side, d.unum")
    return sql, params


def load_dataset(con: duckdb.DuckDBPyConnection, spec: ActionSpec, config: LearnConfig,
                 teams: list[str] | None = None, oracle: bool = False) -> pd.DataFrame:
    """All learning rows of an action (optionally some teams), in a fixed order; with `oracle` the omniscient
    columns too."""
    if not relation_exists(con, spec.dataset):
        raise ViewError(f"the database has no view {spec.dataset}: run `pylogmine build` first")
    sql, params = dataset_sql(con, spec, config, teams, oracle=oracle)
    frame = con.execute(sql, params).df()
    if "ff_label" in frame.columns:
        frame["ff_label"] = frame["ff_label"].fillna("none").astype(str)
    return frame


@dataclass(frozen=True)
class Group:
    """One dataset of the flow: a team's outfield players, or its goalie."""

    team: str
    role: str  # "outfield" or "goalie"
    frame: pd.DataFrame


def groups(frame: pd.DataFrame, roles: tuple[str, ...] = ("outfield",)) -> list[Group]:
    """Split an action's rows into per-(team, role) datasets, teams in name order."""
    out = []
    goalie = frame["is_goalie"].fillna(False).astype(bool) if "is_goalie" in frame.columns else \
        pd.Series(False, index=frame.index)
    for team in sorted(frame["team"].dropna().astype(str).unique()):
        for role in roles:
            mask = (frame["team"].astype(str) == team) & (goalie if role == "goalie" else ~goalie)
            part = frame[mask.to_numpy()].reset_index(drop=True)
            if len(part):
                out.append(Group(team, role, part))
    return out


def split_indices(n: int, test_size: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The 75/25 split (thesis 3.3.2) as sorted row positions; a seeded permutation, so fixed per seed."""
    order = np.random.default_rng(seed).permutation(n)
    n_test = int(round(n * test_size))
    return np.sort(order[n_test:]), np.sort(order[:n_test])
