"""The learning flow on frames built here with the dataset views' column names.

The synthetic truth is planted so each check can fail: p1 depends on a belief column and on the goal label, p2 on
another belief and on a perceived-agent slot, and the goal label is partly predictable from the beliefs.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pylogmine.domain import load_domain
from pylogmine.learn import ActionPolicy, FeaturePipeline, FeatureSet, LearnResult, evaluate_group, load_config
from pylogmine.learn.clustering import ALGORITHMS, ParamClusterer, run_all
from pylogmine.learn.data import Group, split_indices
from pylogmine.learn.features import Encoder, perceived_slot_columns, select_columns
from pylogmine.learn.models import SWEEP_REGRESSORS, discretise, make_model, sweep_models
from pylogmine.learn.states import transitions

LABELS = np.array(["pass", "dribble", "shot"])


def synthetic_frame(n: int = 600, team: str = "Alpha", seed: int = 1) -> pd.DataFrame:
    """A kick dataset with the contract's columns and a planted dependence of p1/p2 on b_ columns and the goal."""
    rng = np.random.default_rng(seed)
    goal_dist = rng.uniform(0, 60, n)
    goal_angle = rng.uniform(-90, 90, n)
    noise = rng.normal(0, 1, n)
    # the goal is mostly determined by the distance to goal, with some randomness the state cannot explain
    label_idx = np.where(goal_dist < 18, 2, np.where(noise > 0.3, 1, 0))
    flip = rng.random(n) < 0.15
    label_idx[flip] = rng.integers(0, 3, flip.sum())
    labels = LABELS[label_idx]
    tm_dist = np.where(rng.random(n) < 0.3, np.nan, rng.uniform(1, 40, n))
    p1 = np.clip(40 + 0.6 * goal_dist + np.select([label_idx == 0, label_idx == 1, label_idx == 2], [25, -30, 40])
                 + rng.normal(0, 4, n), 0, 100)
    p2 = np.clip(goal_angle * 1.5 + np.nan_to_num(tm_dist, nan=0.0) * 0.5 + rng.normal(0, 5, n), -180, 179)
    frame = pd.DataFrame({
        "log_id": "L" + pd.Series(np.arange(n) // 300).astype(str),
        "cycle": np.arange(n) % 300 * 10 + 1,
        "stopped": 0,
        "side": "l",
        "unum": rng.integers(2, 12, n),
        "team": team,
        "is_goalie": False,
        "s_self_x": rng.uniform(-52, 52, n),
        "s_self_stamina": rng.uniform(2000, 8000, n),
        "s_view_quality": rng.choice(["high", "low"], n),
        "s_tm_1_dist": tm_dist,
        "s_tm_1_dir": np.where(np.isnan(tm_dist), np.nan, rng.uniform(-180, 180, n)),
        "ord_tm_1_dist": np.where(np.isnan(tm_dist), np.nan, rng.uniform(1, 10, n)),
        "ord_tm_1_dir": np.where(np.isnan(tm_dist), np.nan, rng.uniform(-180, 180, n)),
        "b_goal_dist": goal_dist,
        "b_goal_angle": goal_angle,
        "b_ball_in_box": goal_dist < 18,
        "p1": p1,
        "p2": p2,
        "p2_mirror": np.abs(p2),
        "p2_sign": np.sign(p2),
        "p2_sin": np.sin(np.radians(p2)),
        "p2_cos": np.cos(np.radians(p2)),
        "ff_label": labels,
    })
    return frame


@pytest.fixture(scope="module")
def config():
    """Fits in this process (workers = 0): no worker start-up per call; test_worker_pool_gives_the_same_records
    checks the pool against it."""
    return load_config(load_domain(), seed=0, n_jobs=1, workers=0)


@pytest.fixture(scope="module")
def frame() -> pd.DataFrame:
    return synthetic_frame()


def r2_of(result, feature_set: str, model: str = "ExtraTreesRegressor") -> float:
    rows = [r for r in result.records if r["feature_set"] == feature_set and r["model"] == model]
    assert len(rows) == 1 and rows[0]["status"] == "ok", rows
    return rows[0]["r2"]


def test_feature_sets_parse_and_select_by_prefix(frame):
    columns = list(frame.columns)
    assert perceived_slot_columns(columns) == {"s_tm_1_dist", "s_tm_1_dir"}
    assert select_columns(columns, FeatureSet.parse("S")) == [
        "s_self_x", "s_self_stamina", "s_view_quality", "s_tm_1_dist", "s_tm_1_dir"]
    # order swaps the perceived-agent slots for their distance-ordered twins; own state stays
    assert select_columns(columns, FeatureSet.parse("S+order")) == [
        "s_self_x", "s_self_stamina", "s_view_quality", "ord_tm_1_dist", "ord_tm_1_dir"]
    assert select_columns(columns, FeatureSet.parse("S+B"))[-3:] == ["b_goal_dist", "b_goal_angle", "b_ball_in_box"]
    fs = FeatureSet.parse("S+order+B+FF-AUTO")
    assert (fs.order, fs.beliefs, fs.ff, fs.cluster, fs.base.name) == (True, True, "auto", None, "S+order+B")
    for bad in ("S+X", "S+FF-AUTO+FF-Perfect", "mirror", "", "S+S"):
        with pytest.raises(ValueError):
            FeatureSet.parse(bad)


def test_encoder_uses_training_statistics_only(frame):
    train, test = frame.iloc[:400], frame.iloc[400:].copy()
    columns = ["s_self_x", "s_view_quality", "s_tm_1_dist", "s_tm_1_dir", "b_ball_in_box"]
    encoder = Encoder(columns).fit(train)
    X_train = encoder.transform(train)
    assert np.allclose(X_train.mean(axis=0), 0, atol=1e-9)
    assert not np.isnan(X_train).any()
    # the two slot columns share one missing pattern, so they share one indicator
    assert [n for n in encoder.feature_names_ if n.startswith("missing(")] == ["missing(s_tm_1_dist)"]
    test.loc[:, "s_self_x"] = 1e6  # an extreme test value must not move the training statistics
    again = Encoder(columns).fit(train)
    assert np.array_equal(again.mean_, encoder.mean_)
    assert encoder.transform(test).shape[1] == X_train.shape[1]


def test_discretisation_follows_the_thesis_rounding_rule():
    # thesis 3.3.2: label = round(p / step) * step. Its P2 examples follow it (303 -> 300, 296 -> 300, 10 -> 0 with
    # step 30); its P1 examples (97 -> 100, 103 -> 100 with step 5) do not (the formula gives 95 and 105), so the
    # written formula is what is implemented, with Python's round (half to even: 12.5 / 5 -> 2 -> 10).
    bins = discretise(np.array([[97, 303], [103, 296], [2, 10], [12.5, 45]]), (5, 30))
    assert bins.tolist() == [[95, 300], [105, 300], [0, 0], [10, 60]]
    model = make_model("ExtraTreeClassifier[5, 30]", 2, seed=0)
    assert model.labels(np.array([[97, 303]])).tolist() == ["95|300"]


def test_sweep_has_at_least_thirty_estimators(config):
    names = sweep_models(config.action("kick").discretisations)
    assert len(names) >= 30 and len(set(names)) == len(names)
    assert "ExtraTreeClassifier[5, 30]" in names and len(SWEEP_REGRESSORS) >= 25


def test_goal_features_lift_the_score_and_beliefs_matter(frame, config):
    spec = config.action("kick")
    result = evaluate_group(Group("Alpha", "outfield", frame), spec, config,
                            ["S", "S+B", "S+B+FF-Perfect", "S+B+FF-AUTO"], ["ExtraTreesRegressor"])
    s, sb, perfect, auto = (r2_of(result, f) for f in ("S", "S+B", "S+B+FF-Perfect", "S+B+FF-AUTO"))
    assert sb > s + 0.2, (s, sb)  # p1 and p2 are planted on b_ columns
    assert perfect > sb + 0.05, (sb, perfect)
    assert sb - 0.05 <= auto <= perfect + 0.02, (sb, auto, perfect)
    record = next(r for r in result.records if r["feature_set"] == "S+B")
    assert record["n_train"] + record["n_test"] == len(frame) and record["n_test"] == 150
    assert {"r2", "rmse", "mae", "mse", "explained_variance"} <= set(record)
    goal = result.goal_classifiers[0]
    assert goal["goal"] == "FF" and goal["cross_fitted"]["f1"] > 0.5


def test_leakage_shuffling_test_goal_labels_leaves_ff_auto_unchanged(frame, config):
    spec = config.action("kick")
    _, test_idx = split_indices(len(frame), config.test_size, config.seed)
    shuffled = frame.copy()
    labels = shuffled["ff_label"].to_numpy().copy()
    labels[test_idx] = np.random.default_rng(7).permutation(labels[test_idx])
    shuffled["ff_label"] = labels
    assert (shuffled["ff_label"] != frame["ff_label"]).sum() > 30
    sets = ["S+B+FF-AUTO", "S+B+FF-Perfect"]
    a = evaluate_group(Group("Alpha", "outfield", frame), spec, config, sets, ["ExtraTreesRegressor"])
    b = evaluate_group(Group("Alpha", "outfield", shuffled), spec, config, sets, ["ExtraTreesRegressor"])
    assert r2_of(a, "S+B+FF-AUTO") == r2_of(b, "S+B+FF-AUTO")
    # the Perfect feature does read the test labels, so the same shuffle must hurt it: the test can fail
    assert r2_of(b, "S+B+FF-Perfect") < r2_of(a, "S+B+FF-Perfect") - 0.02


def test_policy_fit_predict_save_load(tmp_path, frame):
    train, test = frame.iloc[:450], frame.iloc[450:]
    policy = ActionPolicy("kick", feature_set="S+B+FF-AUTO", model="RandomForestRegressor").fit(train)
    predicted = policy.predict(test.drop(columns=["ff_label", "p1", "p2"]))
    assert list(predicted.columns) == ["p1", "p2"] and len(predicted) == len(test)
    again = ActionPolicy.load(policy.save(tmp_path / "kick.pkl"))
    # equal up to the order in which parallel trees add their predictions
    assert np.allclose(again.predict(test).to_numpy(), predicted.to_numpy(), rtol=1e-12, atol=0)
    mirrored = ActionPolicy("kick", feature_set="S+B+mirror", model="ExtraTreesRegressor").fit(train)
    assert list(mirrored.predict(test).columns) == ["p1", "p2_mirror"]
    assert (mirrored.predict(test)["p2_mirror"] >= 0).all()


def test_policy_reads_only_what_an_agent_has(frame):
    """predict's inputs are the fitted set's state columns (own state, world-model slots, beliefs); a missing one is
    named; a policy that reads the omniscient oracle_ columns or a Perfect label is refused at predict."""
    train, test = frame.iloc[:450], frame.iloc[450:]
    policy = ActionPolicy("kick", feature_set="S+B", model="ExtraTreesRegressor").fit(train)
    assert policy.input_columns_ == ["s_self_x", "s_self_stamina", "s_view_quality", "s_tm_1_dist", "s_tm_1_dir",
                                     "b_goal_dist", "b_goal_angle", "b_ball_in_box"]
    inputs_only = test[policy.input_columns_]  # no keys, targets or labels: still predicts
    # equal up to the order in which parallel trees add their predictions
    assert np.allclose(policy.predict(inputs_only).to_numpy(), policy.predict(test).to_numpy(), rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match=r"input columns b_goal_angle \(1 missing\)"):
        policy.predict(test.drop(columns=["b_goal_angle"]))
    ordered = ActionPolicy("kick", feature_set="S+order+B", model="ExtraTreesRegressor").fit(train)
    assert "ord_tm_1_dist" in ordered.input_columns_ and "s_tm_1_dist" not in ordered.input_columns_
    perfect = ActionPolicy("kick", feature_set="S+B+FF-Perfect", model="ExtraTreesRegressor").fit(train)
    with pytest.raises(ValueError, match="no agent has at run time"):
        perfect.predict(test)
    omniscient = frame.assign(**{f"oracle_{c}": frame[c] for c in policy.input_columns_})
    oracle = ActionPolicy("kick", feature_set="S+B+oracle", model="ExtraTreesRegressor").fit(omniscient.iloc[:450])
    assert oracle.input_columns_ == [f"oracle_{c}" for c in policy.input_columns_]
    with pytest.raises(ValueError, match="no agent has at run time"):
        oracle.predict(omniscient.iloc[450:])


def test_classifiers_on_bins_are_scored_like_regressors(frame, config):
    spec = config.action("kick")
    result = evaluate_group(Group("Alpha", "outfield", frame), spec, config, ["S+B"],
                            ["DecisionTreeClassifier[10, 45]", "LinearRegression"])
    by_model = {r["model"]: r for r in result.records}
    assert by_model["DecisionTreeClassifier[10, 45]"]["kind"] == "discretised"
    assert {"f1", "precision", "recall", "r2", "mse"} <= set(by_model["DecisionTreeClassifier[10, 45]"])
    assert by_model["LinearRegression"]["status"] == "ok"


def test_failures_and_timeouts_are_reported(frame, config):
    from pylogmine.learn.pool import WorkerPool

    spec = config.action("kick")
    with WorkerPool(1, budget=0.05) as pool:  # 100 trees cannot be fitted in 50 ms; the worker is restarted after it
        result = evaluate_group(Group("Alpha", "outfield", frame), spec, config, ["S"],
                                ["RandomForestRegressor", "DummyRegressor"], pool=pool)
    by_model = {r["model"]: r for r in result.records}
    assert by_model["RandomForestRegressor"]["status"] == "timeout" and "budget" in by_model[
        "RandomForestRegressor"]["error"]
    assert by_model["DummyRegressor"]["status"] == "ok" and abs(by_model["DummyRegressor"]["r2"]) < 0.05
    # RadiusNeighbors finds no neighbour within radius 1 in 5-D standardised space for some rows: NaN -> failed
    sparse = evaluate_group(Group("Alpha", "outfield", frame), spec, config, ["S+B"], ["RadiusNeighborsRegressor"])
    assert sparse.records[0]["status"] == "failed" and "NaN" in sparse.records[0]["error"]
    missing = evaluate_group(Group("Alpha", "outfield", frame.drop(columns=["ff_label"])), spec, config,
                             ["S+B+FF-Perfect"], ["ExtraTreesRegressor"])
    assert missing.records[0]["status"] == "skipped" and "fast-forward" in missing.records[0]["error"]


def test_clustering_runs_all_ten_and_reports_failures(frame, config):
    run = run_all(frame, ["p1", "p2_mirror"], config.clustering_params, 0, 1000, "Alpha", "outfield", "kick")
    assert set(run.labels) | set(run.errors) == set(ALGORITHMS)
    # Appendix B's min_samples = 512 with eps 4.5 leaves 600 scattered points as noise or fails: reported either way
    assert "GaussianMixture" in run.labels and run.n_clusters["GaussianMixture"] == 5
    assert run.n_clusters["Birch"] == 3 and run.n_clusters["Ward"] == 4
    for row in run.summary():
        assert row["status"] in ("ok", "failed") and (row["status"] == "ok" or row["error"])
    gm = ParamClusterer("GaussianMixture", {"n_components": 3}, 0).fit(frame[["p1", "p2_mirror"]].to_numpy())
    assert np.array_equal(gm.predict(frame[["p1", "p2_mirror"]].to_numpy()), gm.labels_)
    nearest = ParamClusterer("DBSCAN", {"eps": 10, "min_samples": 5}, 0).fit(frame[["p1"]].to_numpy())
    assert np.array_equal(nearest.predict(frame[["p1"]].to_numpy()), nearest.labels_)


def test_cluster_goal_features(frame, config):
    spec = config.action("kick")
    result = evaluate_group(Group("Alpha", "outfield", frame), spec, config,
                            ["S+B", "S+B+Cluster-Perfect", "S+B+Cluster-AUTO"], ["ExtraTreesRegressor"])
    assert r2_of(result, "S+B+Cluster-Perfect") > r2_of(result, "S+B")
    assert [g["goal"] for g in result.goal_classifiers] == ["Cluster"]


def test_transitions_count_consecutive_actions_of_one_player():
    states = pd.DataFrame({
        "log_id": ["a"] * 5, "side": ["l"] * 5, "unum": [2, 2, 2, 3, 3], "cycle": [1, 5, 9, 2, 4],
        "stopped": [0] * 5, "action": ["kick"] * 5, "state": ["kick:0", "kick:1", "kick:1", "kick:0", "kick:0"]})
    names, counts = transitions(states)
    assert names == ["kick:0", "kick:1"]
    assert counts.tolist() == [[1, 1], [0, 1]]


def test_same_seed_same_records(frame, config):
    spec = config.action("kick")
    sets = ["S+B+FF-AUTO", "S+B+Cluster-AUTO"]
    a = evaluate_group(Group("Alpha", "outfield", frame), spec, config, sets, "fast")
    b = evaluate_group(Group("Alpha", "outfield", frame), spec, config, sets, "fast")
    assert json.dumps(a.to_json(), sort_keys=True) == json.dumps(b.to_json(), sort_keys=True)
    other = evaluate_group(Group("Alpha", "outfield", frame), spec,
                           load_config(load_domain(), seed=1, n_jobs=1, workers=0), sets[:1], ["ExtraTreesRegressor"])
    assert other.records[0]["r2"] != next(r["r2"] for r in a.records if r["model"] == "ExtraTreesRegressor")
    assert other.records[0]["n_test"] == a.records[0]["n_test"]  # same sizes, other rows


def test_worker_pool_and_shared_fits_change_no_number(frame, config):
    """Fits in two worker processes, finishing in whatever order, write the records of the in-process run; and
    the feature sets sharing one encoder and one FF-AUTO classifier score as each one alone does."""
    from pylogmine.learn.pool import WorkerPool

    spec = config.action("kick")
    sets = ["S+B", "S+B+FF-AUTO", "S+B+mirror+FF-AUTO", "S+B+Cluster-Perfect"]
    models = ["ExtraTreesRegressor", "HistGradientBoostingRegressor"]
    group = Group("Alpha", "outfield", frame)
    inline = evaluate_group(group, spec, config, sets, models)
    with WorkerPool(2) as pool:
        pooled = evaluate_group(group, spec, config, sets, models, pool=pool)
    assert json.dumps(inline.to_json(), sort_keys=True) == json.dumps(pooled.to_json(), sort_keys=True)
    alone = LearnResult(meta={})
    for fs in sets:
        evaluate_group(group, spec, config, [fs], models, result=alone)
    assert json.dumps(alone.to_json(), sort_keys=True) == json.dumps(inline.to_json(), sort_keys=True)
    assert len(inline.goal_classifiers) == 2 and inline.goal_classifiers[0]["cross_fitted"] == \
        inline.goal_classifiers[1]["cross_fitted"]


def test_worker_pool_run_until_returns_once_the_queue_is_handed_out():
    """`run(until=...)` hands the caller back control when the last queued job has gone to a worker, not when
    it ends: the flow prepares the next team while the last fits run. A later `run()` waits for the rest."""
    import time

    from pylogmine.learn.pool import WorkerPool

    ended: list[float] = []
    with WorkerPool(2) as pool:
        pool.start()
        for _ in range(3):
            pool.submit(time.sleep, 1.0, done=lambda _none: ended.append(time.perf_counter()))
        asked: list[bool] = []
        pool.run(until=lambda: asked.append(True) or True)
        returned = time.perf_counter()
        assert asked and not pool._queue and pool.busy  # the third sleep is running
        assert len(ended) <= 2
        pool.run()
    assert len(ended) == 3 and ended[-1] > returned and not pool.busy


def test_worker_pool_says_what_runs_while_no_job_ends(monkeypatch):
    """A job of seconds leaves a progress bar standing still: every WAIT_REPORT_SECONDS with no job ending, the
    pool tells on_wait the running jobs' labels and how long each has run; a pool that ends jobs sooner says
    nothing."""
    import time

    from pylogmine.learn import pool as pool_module
    from pylogmine.learn.flow import running_text

    monkeypatch.setattr(pool_module, "WAIT_REPORT_SECONDS", 0.4)
    told: list[tuple[float, list[tuple[str, float]]]] = []
    with pool_module.WorkerPool(2) as pool:
        pool.start()
        while not all(worker.ready for worker in pool._pool):  # both take a job at once below
            pool._pump(0.1)
        pool.on_wait = lambda running: told.append((time.perf_counter(), running))
        pool.submit(time.sleep, 0.1, done=lambda _none: None, label="short")
        pool.run()  # the workers' start-up may report, the 0.1 s sleep alone cannot
        told.clear()
        pool.submit(time.sleep, 1.5, done=lambda _none: None, label="kick T: S+B long")
        pool.submit(time.sleep, 0.8, done=lambda _none: None)  # unlabelled: named by its function
        started = time.perf_counter()
        pool.run()
    # 1.5 s with a job ending at 0.8 s: told at ~0.4 s (both running), then ~1.2 s (the long one alone)
    assert 2 <= len(told) <= 3
    first_at, first = told[0]
    assert {label for label, _ in first} == {"kick T: S+B long", "sleep"}
    assert all(0.3 <= seconds <= 0.8 for _, seconds in first) and first_at - started < 0.8
    assert [label for label, _ in told[-1][1]] == ["kick T: S+B long"] and told[-1][1][0][1] >= 1.1
    assert running_text([("a", 1.2), ("b", 3.6)]) == "running b (4 s); a (1 s)"


def test_pipeline_rejects_missing_inputs(frame, config):
    spec = config.action("kick")
    pipeline = FeaturePipeline(spec, spec.tasks[0], "S+B+FF-Perfect", config)
    with pytest.raises(ValueError, match="fast-forward"):
        pipeline.fit_transform(frame.drop(columns=["ff_label"]))


def test_next_action_prior_becomes_prior_columns():
    """Part II's prior as a feature: the previous symbol in the segment is the prefix, the summary's tuples give
    P(next | prefix), and a row without a full prefix gets NaN (built on a tiny database with the views' names)."""
    import duckdb

    from pylogmine.learn.prior import attach_prior

    con = duckdb.connect()
    symbols = ["dash#A", "kick#X", "dash#A", "kick#X", "turn#B", "kick#Y", "kick#X"]
    con.execute("create table action_symbol (log_id varchar, team varchar, side varchar, unum integer, "
                "segment_id bigint, seq_no bigint, line_no integer, cmd_index integer, action varchar, "
                "symbol varchar)")
    for i, symbol in enumerate(symbols):
        segment = 1 if i < 6 else 2  # the last kick opens a new play segment: no prefix
        con.execute("insert into action_symbol values ('L', 'Alpha', 'l', 7, ?, ?, ?, 0, ?, ?)",
                    [segment, i, 100 + i, symbol.split("#")[0], symbol])
    con.execute("create table summary_run (run_id integer, team varchar, length integer)")
    con.execute("insert into summary_run values (1, 'Alpha', 2)")
    con.execute("create table summary_tuple (run_id integer, tuple_id integer, pattern varchar, cnt double)")
    con.execute("insert into summary_tuple values (1, 1, 'dash#A kick#X', 2), (1, 2, 'turn#B kick#Y', 1)")
    con.execute("create table taxonomy_closure (item varchar, ancestor varchar)")
    con.execute("create schema internal")
    con.execute("create table internal.summary_node_leaf (node varchar, leaf varchar)")
    kicks = pd.DataFrame({"log_id": "L", "line_no": [101, 103, 105, 106], "cmd_index": 0, "p1": [1.0, 2, 3, 4]})
    out, info = attach_prior(con, kicks, "kick", "Alpha")
    assert info["run_id"] == 1 and info["candidates"] == ["kick#X", "kick#Y"]
    assert out["prior_kick#X"].tolist()[:3] == [1.0, 1.0, 0.0]
    assert out["prior_kick#Y"].tolist()[:3] == [0.0, 0.0, 1.0]
    assert out.iloc[3][["prior_kick#X", "prior_kick#Y"]].isna().all()
    assert FeatureSet.parse("S+B+prior").prior


def test_transformers_follow_the_sklearn_conventions(frame):
    from sklearn.base import clone

    from pylogmine.learn.goals import GoalFeature

    train, test = frame.iloc[:450], frame.iloc[450:]
    columns = ["s_self_x", "s_view_quality", "s_tm_1_dist", "s_tm_1_dir", "b_ball_in_box"]
    encoder = clone(Encoder(columns))
    assert encoder.fit(train) is encoder and encoder.get_params() == {"columns": columns}
    X = encoder.transform(test)
    assert list(encoder.get_feature_names_out()) == encoder.feature_names_ and X.shape[1] == len(encoder.feature_names_)
    assert np.array_equal(Encoder(columns).fit_transform(train), encoder.transform(train))

    clusterer = ParamClusterer("GaussianMixture", {"n_components": 3}, 0)
    values = train[["p1", "p2_mirror"]].to_numpy()
    assert clusterer.fit(values) is clusterer
    assert np.array_equal(clusterer.transform(values)[:, 0], clusterer.labels_)
    assert list(clusterer.get_feature_names_out()) == ["GaussianMixture_cluster"]

    goal = GoalFeature("FF", "perfect")
    labels = train["ff_label"].to_numpy()
    assert goal.fit(encoder.transform(train), labels) is goal
    one_hot = goal.transform(X, test["ff_label"].to_numpy())
    assert one_hot.shape == (len(test), len(goal.get_feature_names_out()))
    assert (one_hot.sum(axis=1) <= 1).all()
    with pytest.raises(ValueError, match="labels"):
        goal.transform(X)


def test_policy_score_is_r2_over_the_targets(frame):
    train, test = frame.iloc[:450], frame.iloc[450:]
    policy = ActionPolicy("kick", feature_set="S+B", model="ExtraTreesRegressor").fit(train)
    predicted = policy.predict(test).to_numpy()
    truth = test[["p1", "p2"]].to_numpy(dtype="float64")
    # R^2 by hand: 1 - residual / total sum of squares, per target, averaged
    r2 = np.mean([1 - ((truth[:, j] - predicted[:, j]) ** 2).sum() / ((truth[:, j] - truth[:, j].mean()) ** 2).sum()
                  for j in range(2)])
    assert policy.score(test) == pytest.approx(r2, rel=1e-12)
    assert policy.score(train) > policy.score(test)  # trees fit their own rows almost exactly
