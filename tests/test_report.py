"""The reports' pieces, each on inputs built here whose answer is known: the learning report's best-model plots and
importances (on a frame with planted dependences), points instead of boxes for few teams, all-noise clusterings
said in words, and the demo report's symbol legend read from a taxonomy."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from test_learn import synthetic_frame

import pylogmine
from pylogmine.learn.clustering import ALGORITHMS, ClusteringRun
from pylogmine.learn.explain import feature_groups, permutation_importance
from pylogmine.report import render_report
from pylogmine.report.demo import taxonomy_legend
from pylogmine.report.figures import box_over_teams, cluster_grid
from pylogmine.report.learn import _noise_notes


@pytest.fixture(scope="module")
def explained_run(tmp_path_factory: pytest.TempPathFactory):
    """The flow on two synthetic teams, fitting in this process, with the best model of each team explained."""
    frame = pd.concat([synthetic_frame(300, "Alpha", seed=1), synthetic_frame(300, "Beta", seed=2)],
                      ignore_index=True)
    path = tmp_path_factory.mktemp("report") / "synthetic.duckdb"
    with pylogmine.open(path) as ws:
        ws.con.register("frame", frame)
        ws.con.execute("create table kick_dataset as select * exclude (ff_label) from frame")
        ws.con.execute("create table kick_outcome as select log_id, cycle, stopped, side, unum, ff_label as label "
                       "from frame")
        return ws.learn(("kick",), feature_sets=["S", "S+B"], models=["ExtraTreesRegressor", "DummyRegressor"],
                        clustering=False, states=False, workers=0, explain=True)


def test_best_model_is_explained_with_the_flow_s_own_predictions(explained_run):
    result = explained_run
    assert sorted(e["team"] for e in result.explained) == ["Alpha", "Beta"]
    for e in result.explained:
        records = [r for r in result.records if r["team"] == e["team"] and r["status"] == "ok"]
        best = max(records, key=lambda r: r["r2"])
        assert (e["feature_set"], e["model"]) == (best["feature_set"], best["model"]) == ("S+B", "ExtraTreesRegressor")
        # refitted on the same split and seed: the very predictions the flow scored
        assert e["score"] == pytest.approx(best["r2"], abs=1e-9)
        assert e["predicted"].shape == e["y_test"].shape == (best["n_test"], 2)
        names = [row["feature"] for row in e["importances"]]
        # planted: p2 = 1.5 b_goal_angle + noise (p2's spread dominates the mean R^2), so shuffling that column
        # costs most of the score; the pure-noise columns cost next to nothing
        importance = {row["feature"]: row["importance"] for row in e["importances"]}
        assert names[0] == "b_goal_angle" and importance["b_goal_angle"] > 0.5, e["importances"]
        assert all(abs(importance.get(c, 0.0)) < 0.05 for c in ("s_self_x", "s_self_stamina", "s_view_quality"))
        assert not any("=" in n or n.startswith("missing(") for n in names)  # dataset columns, not encoded ones


def test_learning_report_has_the_best_model_plots_points_and_the_command(explained_run):
    html = render_report(explained_run, command="pylogmine learn --db x.duckdb --out y")
    assert html.count('alt="predicted vs actual"') == 2 and html.count('alt="feature importances"') == 2
    assert "pylogmine learn --db x.duckdb --out y" in html
    default = render_report(explained_run)
    assert "pylogmine learn --db DB --action kick --feature-sets S,S+B" in default
    assert "split 75/25" in default
    # two teams: the sweep draws a point per team, and the heading says so; neither clustering nor states ran
    assert "2 models on S, one point per team</h3>" in html and "box over teams" not in html
    assert html.count("Not computed in this run.") == 2 and "param_cluster" not in html


def test_few_teams_are_points_and_five_are_boxes(monkeypatch):
    drawn = []
    import matplotlib.axes

    real = matplotlib.axes.Axes.boxplot
    monkeypatch.setattr(matplotlib.axes.Axes, "boxplot", lambda self, *a, **k: drawn.append(len(a[0])) or
                        real(self, *a, **k))
    scores = pd.DataFrame({"team": [f"T{i}" for i in range(5) for _ in range(2)],
                           "model": ["A", "B"] * 5, "r2": np.linspace(0.1, 0.9, 10)})
    assert box_over_teams(scores[scores["team"].isin(["T0", "T1"])], "model", "r2", "two teams")
    assert drawn == []
    assert box_over_teams(scores, "model", "r2", "five teams")
    assert drawn == [2]


def test_all_noise_clustering_is_said(explained_run):
    values = np.random.default_rng(0).normal(size=(50, 2))
    labels = {a: np.full(50, -1) if a == "DBSCAN" else np.arange(50) % 3 for a in ALGORITHMS}
    run = ClusteringRun("Alpha", "outfield", "kick", ["p1", "p2_mirror"], values, labels, {},
                        {a: 0 if a == "DBSCAN" else 3 for a in ALGORITHMS},
                        {a: 50 if a == "DBSCAN" else 0 for a in ALGORITHMS})
    assert _noise_notes([run]) == ["kick: Alpha (outfield): DBSCAN put all 50 rows in noise (no cluster)"]
    assert cluster_grid(run)
    explained_run.cluster_runs.append(run)
    explained_run.clustering.extend(run.summary())
    try:
        html = render_report(explained_run)
    finally:
        explained_run.cluster_runs.remove(run)
        del explained_run.clustering[-len(ALGORITHMS):]
    assert html.count("every point is noise") == 2  # the table's note and the list under it
    assert html.count("Not computed in this run.") == 1 and "param_cluster" in html  # the states did not run
    assert "DBSCAN put all 50 rows in noise" in html


def test_feature_groups_join_encoded_columns():
    names = ["s_x", "missing(s_tm_1_dist)", "s_tm_1_dist", "s_view=high", "s_view=low", "FF-perfect=pass"]
    assert feature_groups(names) == {"s_x": [0], "s_tm_1_dist": [1, 2], "s_view": [3, 4], "FF-perfect": [5]}


def test_permutation_importance_is_zero_for_ignored_columns():
    class FirstColumn:
        def predict(self, X):
            return X[:, 0]

    X = np.random.default_rng(3).normal(size=(200, 4))
    rows = permutation_importance(FirstColumn(), X, X[:, 0].copy(), ["a", "b", "c=1", "c=2"], seed=0, top=3)
    assert rows[0]["feature"] == "a" and rows[0]["importance"] > 1.5  # shuffled, R^2 drops from 1 to about -1
    assert [r["importance"] for r in rows[1:]] == [0.0, 0.0] and {r["feature"] for r in rows[1:]} == {"b", "c"}


def test_taxonomy_legend_reads_levels_from_the_edges():
    edges = pd.DataFrame([
        ("kick#10#0", "kick#Low#0"), ("kick#30#0", "kick#Low#0"), ("kick#100#0", "kick#Top#0"),
        ("kick#10#0", "kick#10#Fwd"), ("kick#10#Fwd", "kick#10#?"), ("kick#Low#0", "kick#?#0"),
        ("kick#Low#?", "kick#Any#?"), ("kick#10#?", "kick#Low#?"), ("turn#30", "turn#R"), ("turn#R", "turn#?"),
    ], columns=["child", "parent"])
    symbols = {"separator": "#", "wildcard": "?", "actions": {
        "kick": [{"column": "p1", "scale": "power"}, {"column": "p2", "scale": "angle"}],
        "turn": [{"column": "p1", "scale": "angle"}],
        "move": [{"column": "p1", "scale": "position"}, {"column": "p2", "scale": "position"}]}}
    edges = pd.concat([edges, pd.DataFrame([("move#10#20", "move#?#20")], columns=["child", "parent"])])
    legend = {a["action"]: a for a in taxonomy_legend(edges, symbols)}
    assert [s["scale"] for s in legend["move"]["scales"]] == ["position (p1)", "position (p2)"]
    assert legend["move"]["shape"] == "move#position#position"
    assert legend["kick"]["shape"] == "kick#power#angle" and legend["turn"]["shape"] == "turn#angle"
    power, angle = legend["kick"]["scales"]
    assert [(lv["name"], lv["covers"]) for lv in power["levels"]] == [("Low", "10 30"), ("Any", "10 30"),
                                                                      ("Top", "100")]
    assert [(lv["name"], lv["covers"]) for lv in angle["levels"]] == [("Fwd", "0")]
    assert [(lv["name"], lv["covers"]) for lv in legend["turn"]["scales"][0]["levels"]] == [("R", "30")]
    assert not re.search(r"\?", " ".join(lv["name"] for a in legend.values() for s in a["scales"]
                                         for lv in s["levels"]))


def test_a_level_of_two_ranges_is_written_as_two_runs():
    # Fwd joins FwdR (0-89) and FwdL (270-359); BwdR's values lie between them, so Fwd is two runs, not 0 .. 359
    values = {"FwdR": range(0, 90, 10), "BwdR": range(90, 180, 10), "FwdL": range(270, 360, 10)}
    edges = [(f"turn#{v}", f"turn#{name}") for name, vs in values.items() for v in vs]
    edges += [("turn#FwdR", "turn#Fwd"), ("turn#FwdL", "turn#Fwd"), ("turn#BwdR", "turn#Bwd"), ("turn#Fwd", "turn#?")]
    symbols = {"separator": "#", "wildcard": "?", "actions": {"turn": [{"column": "p1", "scale": "angle"}]}}
    (turn,) = taxonomy_legend(pd.DataFrame(edges, columns=["child", "parent"]), symbols)
    levels = {lv["name"]: lv["covers"] for lv in turn["scales"][0]["levels"]}
    assert levels == {"FwdR": "0 .. 80 (9 values)", "Fwd": "0 .. 80, 270 .. 350 (18 values)",
                      "BwdR": "90 .. 170 (9 values)", "Bwd": "90 .. 170 (9 values)",
                      "FwdL": "270 .. 350 (9 values)"}
    assert list(levels) == ["FwdR", "Fwd", "BwdR", "Bwd", "FwdL"]  # by the smallest value each covers
