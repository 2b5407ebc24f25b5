"""Reading the learning datasets from the database: every input of the flow is a dataset view and, for the
goal features, a fast-forward view (kick_outcome, tackle_outcome), joined and sampled in SQL.

One dataset per (team, role): a team's outfield players are merged into one agent (thesis 3.3.1) and the goalie,
whose policy differs, is its own dataset.
The flow reads a league match by match and fits the teams one after the other, at most two in memory
(StagedDataset), so its memory does not grow with the number of teams or matches.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import duckdb
import numpy as np
import pandas as pd

from ..domain.sql import ident, literal
from ..errors import ViewError
from ..ingest.load import TABLES as RAW_TABLES
from .config import ActionSpec, LearnConfig

KEYS = ["log_id", "cycle", "stopped", "side", "unum"]
#: matches per query of StagedDataset: DuckDB's memory grows with it, and each query costs ~1 s of planning
MATCHES_PER_QUERY = 1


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
    """The query behind one action's learning rows, with its parameters (`rows_sql`, sampled and ordered)."""
    return _sampled_and_ordered(*rows_sql(con, spec, config, teams, columns, oracle), spec, config)


def rows_sql(con: duckdb.DuckDBPyConnection, spec: ActionSpec, config: LearnConfig,
             teams: list[str] | None = None, columns: list[str] | None = None, oracle: bool = False,
             log_ids: list[str] | None = None, scope: "MatchScope | None" = None) -> tuple[str, list[object]]:
    """The query behind one action's learning rows before their sample, in no order, with its parameters.

    - the fast-forward label joins as `ff_label` when the action has a goal view in the database;
    - `same_cycle_as` keeps the rows whose player executed that other action at the same (cycle, stopped);
    - `oracle` joins the omniscient views' oracle_ columns (ORACLE_VIEWS) for the `oracle` comparison;
    - `log_ids` with `scope`: those matches' rows only, every relation read for those matches alone (MatchScope).

    Every name from the domain file (the dataset and goal views, the columns) is quoted by sqlglot.
    """
    def source(name: str) -> str:
        return scope.sql(name, log_ids) if scope is not None and log_ids else str(ident(name))

    select = "d.*" if columns is None else ", ".join(
        f"d.{ident(c)}" for c in dict.fromkeys(KEYS + ["team", "is_goalie"] + columns))
    params: list[object] = []
    joins, filters = "", []
    if spec.goal_view and relation_exists(con, spec.goal_view) and columns is None:
        joins += (f" left join (select log_id, cycle, stopped, side, unum, any_value(label) as ff_label"
                  f" from {source(spec.goal_view)} group by all) as g using (log_id, cycle, stopped, side, unum)")
        select += ", g.ff_label"
    if spec.same_cycle_as:
        other = config.action(spec.same_cycle_as).dataset
        filters.append(f"exists (select 1 from {source(other)} as o where o.log_id = d.log_id and o.cycle = d.cycle"
                       f" and o.stopped = d.stopped and o.side = d.side and o.unum = d.unum)")
    if log_ids:
        filters.append(f"d.log_id in ({', '.join('?' for _ in log_ids)})")
        params += list(log_ids)
    if teams:
        filters.append(f"d.team in ({', '.join('?' for _ in teams)})")
        params += list(teams)
    if oracle and columns is None:
        for i, view in enumerate(ORACLE_VIEWS):
            joins += f" inner join {source(view)} as o{i} using (log_id, cycle, stopped, side, unum)"
            select += f", columns(o{i}.* exclude (log_id, cycle, stopped, side, unum))"
    where = f" where {' and '.join(filters)}" if filters else ""
    return f"select {select} from {source(spec.dataset)} as d{joins}{where}", params


def _sampled_and_ordered(sql: str, params: list[object], spec: ActionSpec,
                         config: LearnConfig) -> tuple[str, list[object]]:
    """A dataset's rows in the flow's order; `sample` keeps up to N rows per (team, goalie flag), chosen by a seeded
    hash of the row's key, so the sample is the same on every run and on every machine, independent of row order
    and of whether the rows were computed in one query or match by match."""
    qualify = ""
    if spec.sample:
        qualify = (" qualify row_number() over (partition by d.team, d.is_goalie order by"
                   " hash(d.log_id, d.cycle, d.stopped, d.side, d.unum, ?::integer)) <= ?")
        params = params + [config.seed, int(spec.sample)]
    return (f"select * from ({sql}) as d{qualify}"
            f" order by d.team, d.is_goalie, d.log_id, d.cycle, d.stopped, d.side, d.unum"), params


def load_dataset(con: duckdb.DuckDBPyConnection, spec: ActionSpec, config: LearnConfig,
                 teams: list[str] | None = None, oracle: bool = False) -> pd.DataFrame:
    """All learning rows of an action (optionally some teams), in a fixed order; with `oracle` the omniscient
    columns too. One query over the whole database: `StagedDataset` reads a league match by match instead."""
    if not relation_exists(con, spec.dataset):
        raise ViewError(f"the database has no view {spec.dataset}: run `pylogmine build` first")
    sql, params = dataset_sql(con, spec, config, teams, oracle=oracle)
    return _with_labels(con.execute(sql, params).df())


def _with_labels(frame: pd.DataFrame) -> pd.DataFrame:
    if "ff_label" in frame.columns:
        frame["ff_label"] = frame["ff_label"].fillna("none").astype(str)
    return frame


class MatchScope:
    """How to read a relation for some matches only: the database's stored tables and the raw tables restricted
    to their log_ids, a view computed match by match written out with everything it reads so restricted (the rule
    of the build's per-match SQL), any other relation read whole (the outer query's filter still holds).

    Exact because every view of sql/ computes a match from that match's rows alone (the build relies on it)."""

    def __init__(self, con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: list[str]) -> None:
        from ..build import plan
        from ..views import catalog

        self.plan = plan(domain, [n for n in names if n in catalog(domain)])
        self.views = self.plan.by_name
        self.stored = {name for (name,) in con.execute(
            "select table_name from information_schema.tables where table_type = 'BASE TABLE'").fetchall()}

    def sql(self, name: str, log_ids: list[str]) -> str:
        matches = ", ".join(map(str, map(literal, log_ids)))

        def resolve(ref: str) -> str:
            view = self.views.get(ref)
            qualified = view.qualified if view is not None else str(ident(ref))
            if ref in RAW_TABLES or ref in self.stored:
                return f"(select * from {qualified} where log_id in ({matches}))"
            if view is not None and ref in self.plan.per_log:
                return f"({view.resolve(resolve)})"
            return qualified

        return resolve(name)


class StagedDataset:
    """An action's learning rows computed once, `per_query` matches per query, into a temp table, then read one
    team at a time (`team`): the rows `load_dataset(teams=[team])` returns, in the same order and with the same
    types. Why: a dataset view runs the agent_view chain when it is read and that chain's CTEs are materialised,
    so a filter on the view's team or match stops at its top and DuckDB computes the whole league's chain in one
    query (9 GB for six full matches); match by match its memory is one match's chain, and the flow holds one
    team's rows. The temp table is DuckDB's (evicted to its spill folder under the memory cap); `close` drops it."""

    def __init__(self, con: duckdb.DuckDBPyConnection, domain: dict[str, Any], spec: ActionSpec,
                 config: LearnConfig, teams: list[str] | None = None, oracle: bool = False,
                 per_query: int = MATCHES_PER_QUERY, on_query: Callable[[list[str]], None] | None = None) -> None:
        if not relation_exists(con, spec.dataset):
            raise ViewError(f"the database has no view {spec.dataset}: run `pylogmine build` first")
        self.con, self.spec, self.config = con, spec, config
        self.table = f"__learn_{spec.name}"
        other = [config.action(spec.same_cycle_as).dataset] if spec.same_cycle_as else []
        scope = MatchScope(con, domain, [spec.dataset, *other, *([spec.goal_view] if spec.goal_view else []),
                                         *(ORACLE_VIEWS if oracle else ())])
        logs = [log_id for (log_id,) in con.execute("select log_id from log order by log_id").fetchall()] \
            if relation_exists(con, "log") else []
        batches = [logs[i:i + per_query] for i in range(0, len(logs), per_query)]
        con.execute(f"drop table if exists temp.{self.table}")
        try:  # with no match in the database (a dataset stored without its raw rows), one query of all its rows
            for i, batch in enumerate(batches or [None]):
                sql, params = rows_sql(con, spec, config, teams, oracle=oracle, log_ids=batch, scope=scope)
                if on_query is not None:
                    on_query(batch or [])
                verb = f"create temp table {self.table} as" if i == 0 else f"insert into temp.{self.table}"
                con.execute(f"{verb} {sql}", params)
        except BaseException:
            self.close()
            raise

    def roles(self, roles: tuple[str, ...] = ("outfield",)) -> dict[str, list[str]]:
        """Per team in name order, the roles of `roles` it has rows for: the datasets `groups` makes of its rows
        (a null goalie flag counts as outfield, as there)."""
        found: dict[str, list[str]] = {}
        for team, outfield, goalie in self.con.execute(
                f"select team, bool_or(is_goalie is not true), bool_or(is_goalie) from temp.{self.table}"
                f" where team is not null group by team").fetchall():
            has = {"outfield": bool(outfield), "goalie": bool(goalie)}
            found[str(team)] = [r for r in roles if has[r]]
        return {team: found[team] for team in sorted(found) if found[team]}

    def team(self, team: str) -> pd.DataFrame:
        sql, params = _sampled_and_ordered(f"select * from temp.{self.table} where team = ?", [team], self.spec,
                                           self.config)
        return _with_labels(self.con.execute(sql, params).df())

    def close(self) -> None:
        self.con.execute(f"drop table if exists temp.{self.table}")

    def __enter__(self) -> "StagedDataset":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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
