"""The Part I flow (thesis 3.3, 5.1, 6): per (team, action), the baseline sweep or the fast models over the
feature sets of Fig. 6-1, parameter clustering, goal features without leakage, and the execution-state model.

Everything is seeded; results.json holds only what is reproducible (timings go to timings.json), so two runs with
the same seed write the same file.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import duckdb
import numpy as np
import pandas as pd
from sklearn.metrics import (explained_variance_score, mean_absolute_error, mean_squared_error, r2_score)

from .. import __version__
from .budget import BudgetRunner
from .clustering import ALGORITHMS, ClusteringRun, clustering_columns, run_all, write_labels
from .config import ActionSpec, LearnConfig, Task, load_config
from .data import Group, groups, load_dataset, split_indices
from .features import FeatureSet
from .goals import label_scores
from .models import CLASSIFIERS, limited_threads, model_kind, sweep_models
from .policy import FF_LABEL, PRIOR_PREFIX, FeaturePipeline

Progress = Callable[[int, str], None]


def regression_scores(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, Any]:
    """MSE, RMSE, MAE, explained variance and R^2 (thesis Figs 3-2 to 3-5), averaged over the targets; R^2 per
    target too, since P1 (power) and P2 (direction) are learned very differently."""
    y_true = np.asarray(y_true, dtype="float64").reshape(len(y_true), -1)
    y_pred = np.asarray(y_pred, dtype="float64").reshape(len(y_pred), -1)
    mse = float(mean_squared_error(y_true, y_pred))
    return {
        "r2": float(r2_score(y_true, y_pred)),
        "explained_variance": float(explained_variance_score(y_true, y_pred)),
        "mse": mse,
        "rmse": math.sqrt(mse),
        "mae": float(mean_absolute_error(y_true, y_pred)),
        "r2_per_target": [float(v) for v in r2_score(y_true, y_pred, multioutput="raw_values")],
    }


def models_for(task: Task, spec: ActionSpec, config: LearnConfig, models: str | Iterable[str]) -> list[str]:
    """`fast`: thesis 5.1's three; `all`: the >= 30-model sweep of thesis 3.3.2; or an explicit list."""
    if isinstance(models, str) and models in ("fast", "all"):
        if task.kind == "classification":
            return list(config.fast_classifiers) if models == "fast" else list(CLASSIFIERS)
        return list(config.fast_models) if models == "fast" else sweep_models(spec.discretisations)
    names = [models] if isinstance(models, str) else list(models)
    for name in names:
        model_kind(name)  # raises on an unknown name before any fitting starts
    return names


def _clean(value: Any) -> Any:
    """JSON-safe, and rounded so a last-bit difference in a BLAS sum cannot change the file."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return None if not math.isfinite(value) else float(f"{value:.10g}")
    return value


@dataclass
class LearnResult:
    """What a run produced: one record per (team, role, action, task, feature set, model), plus the clustering,
    goal-classifier and execution-state summaries; `cluster_runs` keeps the values for the report's plots."""

    meta: dict[str, Any]
    records: list[dict[str, Any]] = field(default_factory=list)
    clustering: list[dict[str, Any]] = field(default_factory=list)
    goal_classifiers: list[dict[str, Any]] = field(default_factory=list)
    states: list[dict[str, Any]] = field(default_factory=list)
    timings: list[dict[str, Any]] = field(default_factory=list)
    cluster_runs: list[ClusteringRun] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return _clean({"meta": self.meta, "records": self.records, "clustering": self.clustering,
                       "goal_classifiers": self.goal_classifiers, "states": self.states})

    def frame(self) -> pd.DataFrame:
        """The records as a DataFrame (the per-target list dropped), for analysis in a notebook."""
        return pd.DataFrame([{k: v for k, v in r.items() if k != "r2_per_target"} for r in self.records])

    def write(self, out: str | Path) -> Path:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps(self.to_json(), indent=1, sort_keys=True) + "\n")
        (out / "timings.json").write_text(json.dumps(_clean(self.timings), indent=1) + "\n")
        return out / "results.json"


def _base_record(group: Group, spec: ActionSpec, task: Task, fs_name: str, model: str) -> dict[str, Any]:
    return {"team": group.team, "role": group.role, "action": spec.name, "task": task.name,
            "targets": list(task.targets), "feature_set": fs_name, "model": model, "kind": model_kind(model)}


def _missing_inputs(fs: FeatureSet, frame: pd.DataFrame, spec: ActionSpec) -> str | None:
    if fs.ff and FF_LABEL not in frame.columns:
        return (f"no fast-forward labels for {spec.name}: "
                + (f"view {spec.goal_view} is not in the database" if spec.goal_view else "no goal view"))
    if fs.prior and not any(c.startswith(PRIOR_PREFIX) for c in frame.columns):
        return "no next-action prior columns (prior_*) in the dataset"
    return None


def evaluate_group(group: Group, spec: ActionSpec, config: LearnConfig, feature_sets: Iterable[str],
                   models: str | Iterable[str] = "fast", runner: BudgetRunner | None = None,
                   progress: Progress | None = None, result: LearnResult | None = None) -> LearnResult:
    """Score every (task, feature set, model) on one team's dataset: fit on the 75 %, score on the 25 %.

    One FeaturePipeline per (task, feature set) serves all models, so the goal classifiers are fitted once.
    """
    with limited_threads(config.threads):
        return _evaluate_group(group, spec, config, feature_sets, models, runner, progress, result)


def _evaluate_group(group: Group, spec: ActionSpec, config: LearnConfig, feature_sets: Iterable[str],
                    models: str | Iterable[str], runner: BudgetRunner | None, progress: Progress | None,
                    result: LearnResult | None) -> LearnResult:
    result = result if result is not None else LearnResult(meta={})
    runner = runner if runner is not None else BudgetRunner(None)
    frame = group.frame
    train_idx, test_idx = split_indices(len(frame), config.test_size, config.seed)
    train, test = frame.iloc[train_idx].reset_index(drop=True), frame.iloc[test_idx].reset_index(drop=True)
    for task in spec.tasks:
        names = models_for(task, spec, config, models)
        for fs_name in feature_sets:
            fs = FeatureSet.parse(fs_name)
            reason = _missing_inputs(fs, frame, spec)
            if reason is None and len(frame) < config.min_rows:
                reason = f"{len(frame)} rows, fewer than min_rows = {config.min_rows}"
            pipeline = FeaturePipeline(spec, task, fs, config)
            if reason is None:
                try:
                    X_train = pipeline.fit_transform(train)
                    X_test = pipeline.transform(test)
                    y_train, y_test = pipeline.target_values(train), pipeline.target_values(test)
                except Exception as error:
                    reason = f"features failed: {type(error).__name__}: {error}"
            if reason is not None:
                for name in names:
                    result.records.append({**_base_record(group, spec, task, fs.name, name), "status": "skipped",
                                           "error": reason, "n_train": len(train), "n_test": len(test)})
                    if progress:
                        progress(1, f"{spec.name} {group.team}: {fs.name} skipped")
                continue
            for goal in pipeline.goals_:
                if goal.mode == "auto":
                    result.goal_classifiers.append({
                        "team": group.team, "role": group.role, "action": spec.name, "task": task.name,
                        "feature_set": fs.name, "goal": goal.name, "classifier": goal.classifier,
                        "labels": goal.categories_, "n_train": len(train), "cross_fitted": goal.scores_})
            n_targets = 1 if y_train.ndim == 1 else y_train.shape[1]
            for name in names:
                outcome = runner.run(name, n_targets, config.seed, config.n_jobs, X_train, y_train, X_test, y_test)
                record = {**_base_record(group, spec, task, fs.name, name), "status": outcome.status,
                          "n_train": len(train), "n_test": len(test), "n_features": int(X_train.shape[1]),
                          "target_columns": pipeline.targets(frame)}
                if outcome.status == "ok":
                    if task.kind == "classification":
                        record.update(label_scores(y_test, outcome.predicted))
                    else:
                        record.update(regression_scores(y_test, outcome.predicted))
                        if outcome.labels_true is not None:
                            record.update(label_scores(outcome.labels_true, outcome.labels_pred))
                else:
                    record["error"] = outcome.error
                result.records.append(record)
                result.timings.append({"team": group.team, "role": group.role, "action": spec.name,
                                       "task": task.name, "feature_set": fs.name, "model": name,
                                       "status": outcome.status, "seconds": outcome.seconds})
                if progress:
                    progress(1, f"{spec.name} {group.team}: {fs.name} {name}")
    return result


def count_steps(spec: ActionSpec, config: LearnConfig, n_groups: int, feature_sets: list[str],
                models: str | Iterable[str]) -> int:
    return n_groups * len(feature_sets) * sum(len(models_for(t, spec, config, models)) for t in spec.tasks)


def run_learning(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], actions: Iterable[str] = ("kick",),
                 teams: list[str] | None = None, feature_sets: Iterable[str] | None = None,
                 models: str | Iterable[str] = "fast", seed: int | None = None,
                 roles: tuple[str, ...] = ("outfield",), clustering: bool = True, write_clusters: bool = True,
                 states: bool = True, time_budget: float | None = None, prior_run: int | None = None,
                 progress: Progress | None = None, total: Callable[[int], None] | None = None) -> LearnResult:
    """Run the whole flow on the database's dataset views and return the result (write it with `.write`).

    `models="all"` runs the sweep under the domain's per-fit time budget (`sweep_time_budget`) unless
    `time_budget` is given; `fast` fits in this process with no budget. Feature sets with `prior` take the
    next-action prior of summary run `prior_run` (default: each team's latest run; pylogmine.learn.prior).
    """
    from .prior import attach_prior
    from .states import execution_states

    config = load_config(domain, seed=seed)
    feature_sets = [FeatureSet.parse(f).name for f in (feature_sets or config.feature_sets)]
    actions = list(actions)
    specs = [config.action(a) for a in actions]
    budget = time_budget if time_budget is not None else (config.sweep_time_budget if models == "all" else None)
    result = LearnResult(meta={
        "pylogmine": __version__, "seed": config.seed, "actions": actions, "teams": teams,
        "feature_sets": feature_sets, "models": models if isinstance(models, str) else list(models),
        "roles": list(roles), "test_size": config.test_size, "cv_folds": config.cv_folds,
        "goal_classifier": config.goal_classifier, "cluster_classifier": config.cluster_classifier,
        "chosen_clustering": config.chosen_clustering, "time_budget": budget,
        "logs": [r[0] for r in con.execute("select log_id from log order by log_id").fetchall()]
        if _has_log(con) else [],
    })
    loaded = []
    wants_prior = any(FeatureSet.parse(f).prior for f in feature_sets)
    result.meta["priors"] = []
    for spec in specs:
        frame = load_dataset(con, spec, config, teams)
        action_groups = groups(frame, roles)
        if wants_prior:
            with_prior = []
            for group in action_groups:
                try:
                    part, info = attach_prior(con, group.frame, spec.name, group.team, prior_run)
                    group = Group(group.team, group.role, part)
                except Exception as error:  # the prior feature sets are then skipped, with this reason
                    info = {"team": group.team, "action": spec.name, "error": f"{type(error).__name__}: {error}"}
                result.meta["priors"].append(info)
                with_prior.append(group)
            action_groups = with_prior
        loaded.append((spec, action_groups))
    if total:
        total(sum(count_steps(s, config, len(g), feature_sets, models) for s, g in loaded))
    labels_by_group: dict[tuple[str, str, str], tuple[pd.DataFrame, np.ndarray]] = {}
    with BudgetRunner(budget) as runner:
        for spec, action_groups in loaded:
            if not action_groups:
                result.records.append({"team": None, "role": None, "action": spec.name, "status": "skipped",
                                       "error": f"{spec.dataset} has no rows" + (f" for teams {teams}" if teams
                                                                                  else "")})
            for group in action_groups:
                if clustering:
                    with limited_threads(config.threads):
                        run = run_all(group.frame, clustering_columns(spec.parameters, group.frame.columns),
                                      config.clustering_params, config.seed, config.max_fit_rows,
                                      group.team, group.role, spec.name, ALGORITHMS)
                    result.cluster_runs.append(run)
                    result.clustering.extend(run.summary())
                    if write_clusters:
                        write_labels(con, group.frame, run, config.seed)
                    if config.chosen_clustering in run.labels:
                        labels_by_group[(group.team, group.role, spec.name)] = (
                            group.frame, run.labels[config.chosen_clustering])
                evaluate_group(group, spec, config, feature_sets, models, runner, progress, result)
    if states and labels_by_group:
        with limited_threads(config.threads):
            result.states = execution_states(labels_by_group, config)
    return result


def _has_log(con: duckdb.DuckDBPyConnection) -> bool:
    return bool(con.execute("select count(*) from information_schema.tables where table_name = 'log'").fetchone()[0])


def best_by_team(records: list[dict[str, Any]], metric: str = "r2",
                 models: Iterable[str] | None = None) -> pd.DataFrame:
    """Per (team, action, task, feature set): the best model's score, the thesis' 'best fast model' figure."""
    frame = pd.DataFrame([r for r in records if r.get("status") == "ok" and metric in r])
    if frame.empty:
        return frame
    if models is not None:
        frame = frame[frame["model"].isin(list(models))]
    higher = metric not in ("mse", "rmse", "mae")
    idx = (frame.groupby(["team", "role", "action", "task", "feature_set"])[metric]
           .idxmax() if higher else frame.groupby(["team", "role", "action", "task", "feature_set"])[metric].idxmin())
    return frame.loc[idx.values, ["team", "role", "action", "task", "feature_set", "model", metric,
                                  "n_train", "n_test"]].reset_index(drop=True)
