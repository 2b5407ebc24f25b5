"""The learning flow's memory bound on a generated league: each action's rows are computed one match per query
(data.StagedDataset) and the teams are fitted one after the other, with the numbers of fitting every team at once.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import replace
from pathlib import Path
from typing import Any

import duckdb
import pandas as pd
import pytest

import pylogmine
from pylogmine.learn import evaluate_groups, load_config, run_learning
from pylogmine.learn.data import StagedDataset, groups, load_dataset
from pylogmine.learn.pool import WorkerPool

SETS = ["S", "S+B", "S+B+FF-AUTO"]
MODELS = ["ExtraTreesRegressor", "DummyRegressor"]
ROLES = ("outfield", "goalie")


@pytest.fixture(scope="module")
def built_league(synthetic_league_db: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The generated league with every view built, once for the module (tests copy it before writing)."""
    path = tmp_path_factory.mktemp("memory") / "league.duckdb"
    shutil.copy(synthetic_league_db, path)
    with pylogmine.open(path) as ws:
        ws.build_views()
    return path


@pytest.fixture()
def league(built_league: Path, tmp_path: Path) -> Path:
    path = tmp_path / "league.duckdb"
    shutil.copy(built_league, path)
    return path


class Recording:
    """A connection that records every statement it runs (SQL, parameters), in order, among the pool's runs."""

    def __init__(self, con: duckdb.DuckDBPyConnection, events: list[tuple[str, Any]]) -> None:
        self._con, self.events = con, events

    def execute(self, sql: str, params: Any = None) -> duckdb.DuckDBPyConnection:
        self.events.append(("sql", (sql, list(params or []))))
        return self._con.execute(sql, params) if params is not None else self._con.execute(sql)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._con, name)


def test_a_team_read_from_its_matches_is_the_team_read_at_once(built_league: Path) -> None:
    """Every team's rows, staged one match per query, equal the whole-league query's: values, types, order, the
    fast-forward labels, and a seeded sample taken over the team's matches (kick sampled to 40 per role here)."""
    with pylogmine.open(built_league) as ws:
        config = load_config(ws.domain, seed=3)
        queries: list[list[str]] = []
        for spec, oracle in ((config.action("kick"), False), (config.action("kick"), True),
                             (replace(config.action("kick"), sample=40), False)):
            with StagedDataset(ws.con, ws.domain, spec, config, oracle=oracle, on_query=queries.append) as staged:
                found = staged.roles(ROLES)
                assert sorted(found) == ["Dribble_B", "Power_A"] and all(found.values())
                for team in found:
                    once = load_dataset(ws.con, spec, config, [team], oracle=oracle)
                    assert len(once) >= (40 if spec.sample else 50) and once["log_id"].nunique() == 2
                    pd.testing.assert_frame_equal(staged.team(team), once)
                    if spec.sample:  # the sample took rows from both matches and capped each role
                        assert once.groupby("is_goalie").size().max() == 40
            assert "ff_label" in once.columns and ("oracle_s_x" in once.columns) == oracle
        logs = [r[0] for r in ws.con.execute("select log_id from log order by log_id").fetchall()]
    assert queries == [[log] for log in logs] * 3  # one match per query


@pytest.mark.parametrize("workers", [0, 2])
def test_team_by_team_gives_the_records_of_every_team_at_once(league: Path, workers: int) -> None:
    """run_learning (one team after the other; with workers, the next team's jobs join the pool while the last
    fits of the one before run) and evaluate_groups on every team's datasets in one pool (the way the flow ran
    before) write the same records: same scores, sizes and order, goal classifiers included. (The whole
    results.json of a run with clustering and execution states, and param_cluster, were compared byte for byte
    against the flow before this change when it was made.)"""
    with pylogmine.open(league) as ws:
        result = run_learning(ws.con, ws.domain, ["kick"], feature_sets=SETS, models=MODELS, roles=ROLES,
                              seed=7, workers=workers, clustering=False, states=False)
        config = load_config(ws.domain, seed=7, workers=0)
        spec = config.action("kick")
        reference = evaluate_groups(groups(load_dataset(ws.con, spec, config), ROLES), spec, config, SETS, MODELS)
    ok = [(r["team"], r["role"]) for r in result.records if r["status"] == "ok"]
    assert sorted(set(ok)) == [("Dribble_B", "outfield"), ("Power_A", "outfield")]
    assert len(ok) == 2 * len(SETS) * len(MODELS)
    # the pool's tally: one fit_and_predict per grid fit (no clustering, no execution states here) and one AUTO
    # goal classifier per team that fits FF-AUTO, each with the seconds it took
    assert result.jobs["fit_and_predict"]["jobs"] == len(ok) and result.jobs["fit_and_predict"]["seconds"] > 0
    assert result.jobs["fit_goal"]["jobs"] == 2 and set(result.jobs) == {"fit_and_predict", "fit_goal"}
    assert ("Dribble_B", "goalie") in {(r["team"], r["role"]) for r in result.records}  # few rows: skipped
    # as results.json holds them (to 10 digits: a forest's threads sum its trees in any order)
    ours, theirs = result.to_json(), reference.to_json()
    assert ours["records"] == theirs["records"]
    assert ours["goal_classifiers"] == theirs["goal_classifiers"] and ours["goal_classifiers"]


def test_the_benchmark_check_stages_and_gives_the_records_of_every_team_at_once(built_league: Path) -> None:
    """benchmarks/learn.py check reads the league as the flow does (a match per query, a team at a time) and its
    records and kicks are those of its former whole-league load (load_dataset with the oracle columns, every
    team's datasets in one evaluate_groups), on all of its feature sets (S+order, FF-Perfect and oracle among them)."""
    from benchmark_scripts import load

    learn = load("learn")
    models = ["ExtraTreesRegressor", "DummyRegressor"]
    with pylogmine.open(built_league) as ws:
        config = load_config(ws.domain, seed=5, workers=0)
        spec = config.action("kick")
        queries: list[list[str]] = []
        with StagedDataset(ws.con, ws.domain, spec, config, oracle=True, on_query=queries.append) as staged:
            result, kicks = learn.check_fits(staged, list(staged.roles()), spec, config, models)
        whole = groups(load_dataset(ws.con, spec, config, oracle=True))
        reference = evaluate_groups(whole, spec, config, learn.CHECK_SETS, models)
    assert len(queries) == 2  # one per match
    assert kicks == {g.team: len(g.frame) for g in whole} and min(kicks.values()) >= 50
    ours, theirs = result.to_json()["records"], reference.to_json()["records"]
    assert ours == theirs
    assert {(r["feature_set"], r["status"]) for r in ours} == {(fs, "ok") for fs in learn.CHECK_SETS}
    assert len(ours) == len(kicks) * len(learn.CHECK_SETS) * len(models)


def test_each_team_is_read_after_the_previous_teams_fits(league: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The dataset is only ever read or computed one match per query (never the whole league), each team's rows
    are read by one query of that team alone, and (fitting in this process) the pool has run the previous team's
    fits before the next team is read. Loading every team before fitting fails the order check."""
    events: list[tuple[str, Any]] = []
    run = WorkerPool.run

    def recorded_run(pool: WorkerPool, until: Any = None) -> None:
        events.append(("run", len(pool._queue)))
        run(pool, until)

    monkeypatch.setattr(WorkerPool, "run", recorded_run)
    with pylogmine.open(league) as ws:
        logs = [r[0] for r in ws.con.execute("select log_id from log order by log_id").fetchall()]
        result = run_learning(Recording(ws.con, events), ws.domain, ["kick"], feature_sets=["S"],
                              models=["DummyRegressor"], roles=ROLES, workers=0, states=True)
    assert len(result.states) == 3 and len(result.clustering) == 3 * 10  # (team, role) with rows, 10 algorithms
    statements = [value for kind, value in events if kind == "sql"]
    staged = [sql for sql, _params in statements if "temp table __learn_kick as" in sql
              or "insert into temp.__learn_kick" in sql]
    assert len(staged) == len(logs) == 2
    for sql, log in zip(staged, logs):  # every raw or stored relation it reads is restricted to that one match
        assert set(re.findall(r"where log_id in \('([0-9a-f]+)'\)", sql)) == {log}
    # never whole: the rows of the stored kick_dataset are read one match at a time too (a whole read is the flow's
    # unscoped `from kick_dataset as d`); only its team and log_id columns are scanned whole (the teams, the build's
    # check for rows of removed matches)
    assert not any(re.search(r'from "?kick_dataset"? as d\b', sql) for sql, _params in statements)
    assert sum(bool(re.search(r'from "?kick_dataset"? where log_id in \(', sql)) for sql, _ in statements) == 2
    order = []  # the team reads and the pool's runs, in the order they happened
    for kind, value in events:
        if kind == "run":
            order.append(("run", None))
        elif "from temp.__learn_kick where team = ?" in value[0]:
            order.append(("read", value[1][0]))
    assert [team for kind, team in order if kind == "read"] == ["Dribble_B", "Power_A"]
    first, second = order.index(("read", "Dribble_B")), order.index(("read", "Power_A"))
    assert ("run", None) in order[first:second]  # Dribble_B's fits ran before Power_A's rows were read


def test_release_memory_evicts_duckdbs_cache_and_puts_the_cap_back(tmp_path: Path) -> None:
    """The table blocks a query cached leave DuckDB's memory, and the cap is what it was: the string the connection
    was opened with exactly, or one set since as DuckDB shows it."""
    from pylogmine.db import release_memory

    def cached(con: duckdb.DuckDBPyConnection) -> int:
        return con.execute("select memory_usage_bytes from duckdb_memory() where tag = 'BASE_TABLE'").fetchone()[0]

    def cap(con: duckdb.DuckDBPyConnection) -> str:
        return con.execute("select current_setting('memory_limit')").fetchone()[0]

    path = tmp_path / "cache.duckdb"
    with pylogmine.open(path) as ws:
        ws.con.execute("create table numbers as select random() as x from range(4000000)")  # no compression
        ws.con.execute("checkpoint")
    with pylogmine.open(path) as ws:
        opened = cap(ws.con)
        assert ws.con.execute("select count(x), sum(x) > 0 from numbers").fetchone() == (4000000, True)
        assert cached(ws.con) > 20 * 2**20  # 32 MB of doubles read
        release_memory(ws.con)
        assert cached(ws.con) < 2 * 2**20 and cap(ws.con) == opened
        ws.con.execute("set memory_limit = '1500MB'")
        shown = cap(ws.con)
        for _ in range(2):  # put back where it reads the same, every time (not 1.3 GiB, then 1.2 GiB)
            release_memory(ws.con)
            assert cap(ws.con) == shown
