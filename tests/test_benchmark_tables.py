"""The tables benchmarks/learn.py (fast, sweep) and benchmarks/goals.py keep for the README: the fast flow's floor
and wall / floor ratio, the sweep's per-estimator summary and the goal labels' budget, on figures made up here
(the benchmarks themselves are not run), and how benchmarks/readme.py prints them."""

from __future__ import annotations

import pandas as pd
import pytest
from benchmark_scripts import load

learn = load("learn")
goals = load("goals")
readme = load("readme")


def _rows(run: "learn.Run", name: str) -> list[str]:
    """The markdown rows readme.py makes of a kept table, the header line first."""
    return [line for line in readme.kept_table({"script": run.script, "tables": run.tables}, name)
            if "---" not in line]


def test_the_floor_is_the_fits_shared_by_the_workers_after_the_load() -> None:
    assert learn.flow_floor(120.0, 2, 7.0) == pytest.approx(67.0)
    assert learn.flow_floor(120.0, 3, 7.0) == pytest.approx(47.0)
    # no workers: the fits run one after another in the flow's own process
    assert learn.flow_floor(120.0, 0, 7.0) == pytest.approx(127.0)


def test_the_timing_row_says_the_ratio_and_whether_the_target_is_met() -> None:
    # 36 grid fits of 131.4 s and 21 other fits (partial policies, goal classifiers, clustering) of 20 s
    on_target = learn.timing_row(4, 36, 57, 2, wall=82.7, cpu=160.0, grid_seconds=131.4, fit_seconds=151.4,
                                 load_seconds=7.0)
    assert on_target[9] == pytest.approx(82.7) and on_target[10] == pytest.approx(1.0) and on_target[13] is True
    assert on_target[11] == pytest.approx(82.7 / 72.7)  # the grid's fits alone count the others as cost
    over = learn.timing_row(4, 36, 57, 2, wall=100.0, cpu=160.0, grid_seconds=131.4, fit_seconds=151.4,
                            load_seconds=7.0)
    assert over[10] == pytest.approx(100.0 / 82.7) and over[13] is False
    # exactly at the target still meets it
    assert learn.timing_row(4, 36, 57, 2, 1.15 * 82.7, 160.0, 131.4, 151.4, 7.0)[13] is True
    run = learn.Run("learn_fast")
    run.table("timing", learn.TIMING_COLUMNS, [over])
    header, row = _rows(run, "timing")
    assert header == ("| feature sets | grid fits | fits | workers | wall s | CPU s | load s | grid fits s | "
                      "fits s summed | floor s | wall / floor | wall / grid floor | target | met |")
    assert row == "| 4 | 36 | 57 | 2 | 100.0 | 160.0 | 7.0 | 131.4 | 151.4 | 82.7 | 1.21 | 1.38 | <= 1.15 | no |"


def _sweep_records() -> tuple[pd.DataFrame, pd.DataFrame]:
    records = pd.DataFrame([
        {"team": "A", "model": "RandomForestRegressor", "status": "ok", "r2": 0.30},
        {"team": "B", "model": "RandomForestRegressor", "status": "ok", "r2": 0.20},
        {"team": "A", "model": "ExtraTreesRegressor", "status": "ok", "r2": 0.10},
        {"team": "B", "model": "ExtraTreesRegressor", "status": "ok", "r2": 0.50},
        {"team": "A", "model": "TheilSenRegressor", "status": "timeout"},
        {"team": "B", "model": "TheilSenRegressor", "status": "timeout"},
        {"team": "A", "model": "RadiusNeighborsRegressor", "status": "failed"},
        {"team": "B", "model": "RadiusNeighborsRegressor", "status": "ok", "r2": float("nan")},
        {"team": "A", "model": "Lars", "status": "ok", "r2": -7.7e39},
        {"team": "B", "model": "Lars", "status": "ok", "r2": -1.0},
    ])
    seconds = [4.0, 3.0, 1.0, 2.0, 60.0, 60.0, 0.5, 0.25, 0.1, 0.2]
    return records, records[["team", "model"]].assign(seconds=seconds)


def test_the_sweep_table_ranks_estimators_by_median_r2_and_names_what_did_not_fit() -> None:
    table = learn.model_table(*_sweep_records())
    # best median first; estimators with no R^2 last, the quicker first
    assert list(table.index) == ["ExtraTreesRegressor", "RandomForestRegressor", "Lars", "RadiusNeighborsRegressor",
                                 "TheilSenRegressor"]
    assert table.loc["ExtraTreesRegressor", "median r2"] == pytest.approx(0.30)
    assert table.loc["RandomForestRegressor", "median r2"] == pytest.approx(0.25)
    assert table.loc["TheilSenRegressor", "seconds summed"] == pytest.approx(120.0)
    assert table.loc["TheilSenRegressor", "not ok"] == "timeout x2"
    assert table.loc["RadiusNeighborsRegressor", "not ok"] == "failed x1"
    assert table.loc["RandomForestRegressor", "not ok"] == ""
    run = learn.Run("learn_sweep")
    learn.keep_frame(run, "models", table, "model", formats=learn.MODEL_FORMATS)
    assert _rows(run, "models") == [
        "| model | teams | median r2 | seconds summed | not ok |",
        "| ExtraTreesRegressor | 2 | 0.3 | 3.0 |  |",
        "| RandomForestRegressor | 2 | 0.25 | 7.0 |  |",
        # an estimator that diverged on one team: three digits, however large
        "| Lars | 2 | -3.85e+39 | 0.3 |  |",
        "| RadiusNeighborsRegressor | 2 | - | 0.8 | failed x1 |",
        "| TheilSenRegressor | 2 | - | 120.0 | timeout x2 |",
    ]


def test_the_goal_budget_says_which_figure_is_within_it() -> None:
    rows = goals.budget_rows([("build", 4.2), ("read", 5.5), ("exactly", 5.0)])
    assert rows == [["build", 5.0, 4.2, True], ["read", 5.0, 5.5, False], ["exactly", 5.0, 5.0, True]]
    assert goals.budget_rows([("build", 4.2)], budget=4.0) == [["build", 4.0, 4.2, False]]


def _step(record: dict, prefix: str) -> dict:
    (step,) = [s for s in record["steps"] if s["label"].startswith(prefix)]
    return step


def test_the_committed_fast_run_sets_its_flow_step_against_its_floor() -> None:
    record = readme.load_results()["learn_fast"]
    (row,) = record["tables"]["timing"]["rows"]
    flow, load = _step(record, "fast flow"), _step(record, "kick dataset view")
    assert row == learn.timing_row(row[0], row[1], row[2], row[3], flow["wall"], flow["cpu"], row[7], row[8],
                                   load["wall"])
    assert row[0] == flow["extra"]["feature_sets"] == len(record["tables"]["r2"]["rows"])


def test_the_committed_goal_budget_is_the_build_and_the_reading_steps() -> None:
    record = readme.load_results()["goals"]
    build, read = _step(record, "build the goal relations"), _step(record, "read all goal relations")
    assert [row[2] for row in record["tables"]["budget"]["rows"]] == [build["wall"], read["wall"]]
    assert [row[3] for row in record["tables"]["budget"]["rows"]] == [build["wall"] <= 5.0, read["wall"] <= 5.0]


def test_the_feature_floor_looks_at_the_pairs_the_chain_keeps(full_match_db) -> None:
    """benchmarks/features.py's floor of kick_dataset from the raw tables is the geometry alone; it must look at
    the same (visual, object) pairs the chain keeps (sighting's ball and player rows of the kickers), or it
    would be the floor of some other computation."""
    import duckdb

    features = load("features")
    con = duckdb.connect(str(full_match_db), read_only=True)
    con.execute("create temp table floor_see_event as select * from see_event")
    (floor_rows,) = con.execute(features.VISIBILITY, [3.0]).fetchone()
    (kept,) = con.execute("""
        select count(*) from sighting
        where object_kind <> 'goal'
            and (observer_side, observer_unum) in (
                select (side, unum) from agent_action where sender = 'player' and action = 'kick')
        """).fetchone()
    con.close()
    assert floor_rows == kept > 500_000
