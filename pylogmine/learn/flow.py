"""The Part I flow (thesis 3.3, 5.1, 6): per (team, action), the baseline sweep or the fast models over the
feature sets of Fig. 6-1, parameter clustering, goal features without leakage, and the execution-state model.

Everything is seeded; results.json holds only what is reproducible (timings go to timings.json), so two runs with
the same seed write the same file.
"""

from __future__ import annotations

import json
import math
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any, Callable, Iterable

import duckdb
import numpy as np
import pandas as pd

from ..build import create_views
from ..db import release_memory
from ..domain.sql import ident
from ..errors import NotFoundError, ViewError
from ..version import __version__
from .clustering import (
    ALGORITHMS,
    ClusteringRun,
    ClusterOutcome,
    clustering_columns,
    clustering_run,
    fit_algorithm,
    write_labels,
)
from .config import ActionSpec, LearnConfig, Task, load_config
from .data import KEYS, Group, StagedDataset, groups, relation_exists, split_indices
from .explain import explain_fit
from .features import FeatureSet
from .goals import GoalFeature, fit_goal, label_scores
from .models import CLASSIFIERS, limited_threads, model_kind, sweep_models
from .policy import FF_LABEL, PRIOR_PREFIX, FeaturePipeline, GoalKey, TrainingFits
from .pool import FitOutcome, WorkerPool
from .prior import attach_prior
from .scores import regression_scores
from .states import PartialPolicies, execution_states

Progress = Callable[[int, str], None]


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
    #: per (team, role, action, task): the best fit's test predictions and feature importances (pylogmine.learn.
    #: explain), for the report's plots; arrays, so not in results.json
    explained: list[dict[str, Any]] = field(default_factory=list)
    #: every job the worker pool ran, per job function (fit_and_predict: the grid's fits and the partial policies;
    #: fit_goal; fit_algorithm; explain_fit): {"jobs": n, "seconds": wall seconds in a worker summed}; timing, so
    #: not in results.json
    jobs: dict[str, dict[str, float]] = field(default_factory=dict)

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


def _for_pool(config: LearnConfig, pool: WorkerPool) -> LearnConfig:
    """Each fit single-threaded when the pool's workers fit side by side (they are the parallelism); the
    domain's n_jobs when fits run one at a time in this process. Same numbers either way: a forest's trees are
    seeded one by one, whatever fits them."""
    return config if pool.inline else replace(config, n_jobs=1)


def _fit_priority(X: np.ndarray) -> float:
    """Largest fits first, so the last job to finish is a small one and no core idles long at the end."""
    return float(X.size)


@dataclass
class _Entry:
    """One (task, feature set) of a team: its pipeline, the models to fit on it and, once run, their outcomes."""

    task: Task
    fs: FeatureSet
    names: list[str]
    pipeline: FeaturePipeline
    reason: str | None = None  # why the feature set is skipped
    waiting: set[GoalKey] = field(default_factory=set)  # AUTO goal classifiers still fitting
    n_features: int = 0
    targets: list[str] = field(default_factory=list)
    y_test: np.ndarray | None = None
    outcomes: dict[str, FitOutcome] = field(default_factory=dict)


class _GroupScoring:
    """One team's grid of (task, feature set, model) as worker-pool jobs; `collect` writes its records in grid
    order, whatever order the jobs finished in.

    The feature sets share the training split's fits (TrainingFits): an encoder per column list, one AUTO goal
    classifier per (goal, state columns), fitted as one job that releases the model fits of every set using it.
    """

    def __init__(self, group: Group, spec: ActionSpec, config: LearnConfig, feature_sets: Iterable[str],
                 models: str | Iterable[str], progress: Progress | None) -> None:
        self.group, self.spec, self.config, self.progress = group, spec, config, progress
        train_idx, test_idx = split_indices(len(group.frame), config.test_size, config.seed)
        self.train = group.frame.iloc[train_idx].reset_index(drop=True)
        self.test = group.frame.iloc[test_idx].reset_index(drop=True)
        self.shared = TrainingFits(self.train, config)
        self.entries = [_Entry(task, fs, names, FeaturePipeline(spec, task, fs, config))
                        for task in spec.tasks for names in [models_for(task, spec, config, models)]
                        for fs in map(FeatureSet.parse, feature_sets)]
        self._waiting: dict[GoalKey, list[_Entry]] = {}
        self._listeners: dict[tuple[str, str, str], list[Callable[[FitOutcome], None]]] = {}
        self.explaining = 0  # explanation fits submitted and not yet in

    @property
    def _who(self) -> str:
        return _team_label(self.spec, self.group)

    def fitted(self) -> bool:
        """Whether every fit of the grid is in (or its set was skipped)."""
        return not self._waiting and all(e.reason is not None or len(e.outcomes) == len(e.names)
                                         for e in self.entries)

    def submit(self, pool: WorkerPool) -> None:
        for entry in self.entries:
            entry.reason = _missing_inputs(entry.fs, self.group.frame, self.spec)
            if entry.reason is None and len(self.group.frame) < self.config.min_rows:
                entry.reason = f"{len(self.group.frame)} rows, fewer than min_rows = {self.config.min_rows}"
            if entry.reason is None:
                try:
                    X = entry.pipeline.fit_state(self.train, self.shared)
                    plan = entry.pipeline.goal_plan(self.train, self.shared)
                except Exception as error:
                    entry.reason = f"features failed: {type(error).__name__}: {error}"
            if entry.reason is not None:
                self._skip(entry, entry.reason)
                continue
            for key, goal, labels in plan:
                if goal.mode == "auto" and key not in self.shared.goals:
                    entry.waiting.add(key)
                    if key not in self._waiting:  # the first set needing this classifier submits it
                        self._waiting[key] = []
                        pool.submit(fit_goal, goal, labels, X, done=partial(self._goal_fitted, pool, key),
                                    priority=math.inf, label=f"{self._who}: {goal.name}-AUTO goal classifier")
                    self._waiting[key].append(entry)
            if not entry.waiting:
                self._release(entry, pool)

    def _skip(self, entry: _Entry, reason: str) -> None:
        entry.reason = reason
        for _ in entry.names:
            if self.progress:
                self.progress(1, f"{self._who}: {entry.fs.name} skipped")

    def _goal_fitted(self, pool: WorkerPool, key: GoalKey, outcome: GoalFeature | str) -> None:
        if not isinstance(outcome, str):
            self.shared.goals[key] = outcome
        for entry in self._waiting.pop(key):
            entry.waiting.discard(key)
            if entry.reason is not None:
                continue
            if isinstance(outcome, str):
                self._skip(entry, f"features failed: {outcome}")
            elif not entry.waiting:
                self._release(entry, pool)

    def _release(self, entry: _Entry, pool: WorkerPool) -> None:
        """Every goal classifier of the set is fitted: build its matrices and submit its model fits."""
        pipeline, cfg = entry.pipeline, self.config
        try:
            X_train = pipeline.fit_transform(self.train, self.shared)
            X_test = pipeline.transform(self.test)
            y_train, entry.y_test = pipeline.target_values(self.train), pipeline.target_values(self.test)
        except Exception as error:
            self._skip(entry, f"features failed: {type(error).__name__}: {error}")
            return
        entry.n_features, entry.targets = int(X_train.shape[1]), pipeline.targets(self.group.frame)
        n_targets = 1 if y_train.ndim == 1 else y_train.shape[1]
        for name in entry.names:
            pool.submit_fit((name, n_targets, cfg.seed, cfg.n_jobs, X_train, y_train, X_test, entry.y_test),
                            done=partial(self._fitted, entry, name), priority=_fit_priority(X_train),
                            label=f"{self._who}: {entry.fs.name} {name}")

    def _fitted(self, entry: _Entry, name: str, outcome: FitOutcome) -> None:
        entry.outcomes[name] = outcome
        for listener in self._listeners.pop((entry.task.name, entry.fs.name, name), []):
            listener(outcome)
        if self.progress:
            self.progress(1, f"{self._who}: {entry.fs.name} {name}")

    def when_fitted(self, key: tuple[str, str, str], listener: Callable[[FitOutcome], None]) -> bool:
        """Pass the outcome of fit (task, feature set, model) to `listener` once it is in; False when this grid
        does not fit it (not asked for, or skipped), so the caller fits it itself."""
        for entry in self.entries:
            if (entry.task.name, entry.fs.name) == key[:2] and key[2] in entry.names:
                if entry.reason is not None or entry.waiting:
                    return False
                if key[2] in entry.outcomes:
                    listener(entry.outcomes[key[2]])
                else:
                    self._listeners.setdefault(key, []).append(listener)
                return True
        return False

    def best(self) -> list[tuple[_Entry, str, float] | None]:
        """Per task: the fitted (feature set, model) with the highest R^2 (regression) or F1 (classification),
        None when the task has no successful fit."""
        out: list[tuple[_Entry, str, float] | None] = []
        for task in self.spec.tasks:
            scored = []
            for entry in self.entries:
                if entry.task is not task or entry.reason is not None:
                    continue
                for name, outcome in entry.outcomes.items():
                    if outcome.status == "ok":
                        score = (label_scores(entry.y_test, outcome.predicted)["f1"] if task.kind == "classification"
                                 else regression_scores(entry.y_test, outcome.predicted)["r2"])
                        scored.append((score, entry, name))
            best = max(scored, key=lambda s: s[0]) if scored else None
            out.append((best[1], best[2], best[0]) if best else None)
        return out

    def explain(self, pool: WorkerPool, into: list[dict[str, Any]]) -> None:
        """Refit each task's best model in the pool for its predictions and permutation importances (one
        progress step per task, also for a task with nothing to explain)."""
        for best in self.best():
            if best is None:
                self._step(f"{self._who}: nothing to explain")
                continue
            entry, name, score = best
            pipeline, cfg = entry.pipeline, self.config
            X_train = pipeline.fit_transform(self.train, self.shared)  # the shared fits: same matrices as before
            X_test, y_train = pipeline.transform(self.test), pipeline.target_values(self.train)
            n_targets = 1 if y_train.ndim == 1 else y_train.shape[1]
            record = {"team": self.group.team, "role": self.group.role, "action": self.spec.name,
                      "task": entry.task.name, "kind": entry.task.kind, "feature_set": entry.fs.name, "model": name,
                      "targets": entry.targets, "metric": "f1" if entry.task.kind == "classification" else "r2",
                      "best_score": score, "y_test": entry.y_test}
            into.append(record)

            def done(outcome: dict[str, Any], record: dict[str, Any] = record) -> None:
                record.update(outcome)
                self.explaining -= 1
                self._step(f"{self._who}: explained {record['model']}")

            self.explaining += 1
            pool.submit(explain_fit, name, n_targets, cfg.seed, cfg.n_jobs, X_train, y_train, X_test, entry.y_test,
                        pipeline.feature_names_, done=done, priority=_fit_priority(X_train),
                        label=f"{self._who}: explaining {name}")

    def _step(self, text: str) -> None:
        if self.progress:
            self.progress(1, text)

    def collect(self, result: LearnResult) -> None:
        group, spec = self.group, self.spec
        for entry in self.entries:
            sizes = {"n_train": len(self.train), "n_test": len(self.test)}
            if entry.reason is not None:
                for name in entry.names:
                    result.records.append({**_base_record(group, spec, entry.task, entry.fs.name, name),
                                           "status": "skipped", "error": entry.reason, **sizes})
                continue
            for goal in entry.pipeline.goals_:
                if goal.mode == "auto":
                    result.goal_classifiers.append({
                        "team": group.team, "role": group.role, "action": spec.name, "task": entry.task.name,
                        "feature_set": entry.fs.name, "goal": goal.name, "classifier": goal.classifier,
                        "labels": goal.categories_, "n_train": len(self.train), "cross_fitted": goal.scores_})
            for name in entry.names:
                outcome = entry.outcomes[name]
                record = {**_base_record(group, spec, entry.task, entry.fs.name, name), "status": outcome.status,
                          **sizes, "n_features": entry.n_features, "target_columns": entry.targets}
                if outcome.status == "ok":
                    if entry.task.kind == "classification":
                        record.update(label_scores(entry.y_test, outcome.predicted))
                    else:
                        record.update(regression_scores(entry.y_test, outcome.predicted))
                        if outcome.labels_true is not None:
                            record.update(label_scores(outcome.labels_true, outcome.labels_pred))
                else:
                    record["error"] = outcome.error
                result.records.append(record)
                result.timings.append({"team": group.team, "role": group.role, "action": spec.name,
                                       "task": entry.task.name, "feature_set": entry.fs.name, "model": name,
                                       "status": outcome.status, "seconds": outcome.seconds})


class _GroupClustering:
    """The ten clustering algorithms on one team's parameters, one pool job each; `then` gets the run."""

    def __init__(self, group: Group, spec: ActionSpec, config: LearnConfig) -> None:
        self.group, self.spec, self.config = group, spec, config
        self.columns = clustering_columns(spec.parameters, group.frame.columns)
        self.values = group.frame[self.columns].to_numpy(dtype="float64")
        self.outcomes: dict[str, ClusterOutcome] = {}
        self.run: ClusteringRun | None = None

    def submit(self, pool: WorkerPool, then: Callable[[ClusteringRun], None]) -> None:
        cfg = self.config
        for algorithm in ALGORITHMS:
            pool.submit(fit_algorithm, algorithm, cfg.clustering_params.get(algorithm, {}), cfg.seed,
                        cfg.max_fit_rows, self.values, done=partial(self._done, algorithm, then),
                        priority=math.inf, label=f"{_team_label(self.spec, self.group)}: clustering {algorithm}")

    def _done(self, algorithm: str, then: Callable[[ClusteringRun], None], outcome: ClusterOutcome) -> None:
        self.outcomes[algorithm] = outcome
        if len(self.outcomes) == len(ALGORITHMS):
            self.run = clustering_run(self.group.team, self.group.role, self.spec.name, self.columns, self.values,
                                      {a: self.outcomes[a] for a in ALGORITHMS})
            then(self.run)


def _submit_policies(pool: WorkerPool, scoring: _GroupScoring, labels: np.ndarray, config: LearnConfig,
                     rows: dict[tuple[str, str, str], list[dict[str, Any]]]) -> None:
    """The execution-state step's fits for one team: `rows` gets its partial policies once they are in."""
    group, spec = scoring.group, scoring.spec
    plan = PartialPolicies(group.frame, labels, spec.name, config)
    outcomes: dict[str, FitOutcome] = {}

    def arrived(name: str, outcome: FitOutcome) -> None:
        outcomes[name] = outcome
        if len(outcomes) == len(plan.fits):
            rows[(group.team, group.role, spec.name)] = plan.rows(outcomes)

    if not plan.fits:
        rows[(group.team, group.role, spec.name)] = plan.rows(outcomes)
    for name, args in plan.fits.items():
        if name == "single" and plan.single_key and scoring.when_fitted(plan.single_key, partial(arrived, name)):
            continue  # the grid fits this very model on this very split: its outcome serves both
        pool.submit_fit(args, done=partial(arrived, name), priority=_fit_priority(args[4]),
                        label=f"{_team_label(spec, group)}: execution-state policy {name}")


def evaluate_group(group: Group, spec: ActionSpec, config: LearnConfig, feature_sets: Iterable[str],
                   models: str | Iterable[str] = "fast", pool: WorkerPool | None = None,
                   progress: Progress | None = None, result: LearnResult | None = None) -> LearnResult:
    """Score every (task, feature set, model) on one team's dataset: fit on the 75 %, score on the 25 %."""
    return evaluate_groups([group], spec, config, feature_sets, models, pool, progress, result)


def evaluate_groups(action_groups: Iterable[Group], spec: ActionSpec, config: LearnConfig,
                    feature_sets: Iterable[str], models: str | Iterable[str] = "fast",
                    pool: WorkerPool | None = None, progress: Progress | None = None,
                    result: LearnResult | None = None) -> LearnResult:
    """`evaluate_group` for several teams at once: their fits share the pool (default: one worker per core,
    config.workers), so no core waits for one team's last fit before the next team starts. Records come in
    team order. The feature sets of a team share its training split's encoders and goal classifiers."""
    result = result if result is not None else LearnResult(meta={})
    feature_sets = list(feature_sets)
    with limited_threads(config.threads), ExitStack() as stack:
        if pool is None:
            pool = stack.enter_context(WorkerPool(config.workers))
        if pool.on_wait is None:
            _say_what_runs(pool, progress)
        scorings = [_GroupScoring(group, spec, _for_pool(config, pool), feature_sets, models, progress)
                    for group in action_groups]
        for scoring in scorings:
            scoring.submit(pool)
        pool.run()
        for scoring in scorings:
            scoring.collect(result)
    return result


def count_steps(spec: ActionSpec, config: LearnConfig, n_groups: int, feature_sets: list[str],
                models: str | Iterable[str]) -> int:
    return n_groups * len(feature_sets) * sum(len(models_for(t, spec, config, models)) for t in spec.tasks)


def run_learning(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], actions: Iterable[str] = ("kick",),
                 teams: list[str] | None = None, feature_sets: Iterable[str] | None = None,
                 models: str | Iterable[str] = "fast", seed: int | None = None,
                 roles: tuple[str, ...] = ("outfield",), clustering: bool = True, write_clusters: bool = True,
                 states: bool = True, time_budget: float | None = None, prior_run: int | None = None,
                 workers: int | None = None, progress: Progress | None = None,
                 total: Callable[[int], None] | None = None, explain: bool = False) -> LearnResult:
    """Run the whole flow on the database's dataset views and return the result (write it with `.write`).

    `models="all"` runs the sweep under the domain's per-fit time budget (`sweep_time_budget`) unless
    `time_budget` is given; `fast` fits with no budget. Feature sets with `prior` take the next-action prior of
    summary run `prior_run` (default: each team's latest run; pylogmine.learn.prior). Every fit, goal classifier
    and clustering algorithm of every team is a job of one worker pool (`workers` processes, default one per
    core; 0 fits in this process), so the cores stay busy across a team's steps. With `explain`, each team's
    best model is fitted once more for the report's predicted-vs-actual plot and feature importances
    (`result.explained`; one fit per team and task, after the team's others).

    Memory: each action's rows are computed match by match into a DuckDB temp table (data.StagedDataset), and the
    teams are fitted one after the other, so this process and the workers hold the rows and matrices of at most
    two teams at a time (the next team's load while the last fits of the one before run, so no worker waits for
    it); the results are those of fitting every team at once (each fit is seeded and its records keep their
    order).
    """
    config = load_config(domain, seed=seed, workers=workers)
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
    # a set that cannot run fails here, before any worker starts
    _build_inputs(con, domain, config, specs, feature_sets, teams, prior_run)
    _check_teams(con, specs, teams)
    oracle = any(FeatureSet.parse(f).oracle for f in feature_sets)
    skipped: list[dict[str, Any]] = []  # the actions with no rows: their records come first, as they always did
    policies: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    labels_by_group: dict[tuple[str, str, str], tuple[pd.DataFrame, np.ndarray]] = {}
    result.meta["priors"] = []
    with limited_threads(config.threads), WorkerPool(config.workers, budget) as pool, ExitStack() as staging:
        release_memory(con)  # what the caller's queries left in DuckDB's cache, before the datasets' chains
        staged = [(spec, staging.enter_context(StagedDataset(con, domain, spec, config, teams, oracle)))
                  for spec in specs]
        release_memory(con)  # and what the chains left, before the fits
        pool.start()  # not earlier: idle workers (scikit-learn imported) beside the chains would add to the peak
        _say_what_runs(pool, progress)
        roles_of = [(spec, data, data.roles(roles)) for spec, data in staged]
        if teams and not any(roles_of[i][2] for i in range(len(specs))):  # before any fit
            _no_rows(con, specs, teams)
        if total:
            n_groups = [sum(len(r) for r in found.values()) for _spec, _data, found in roles_of]
            total(sum(count_steps(s, config, n, feature_sets, models) + (n * len(s.tasks) if explain else 0)
                      for s, n in zip(specs, n_groups)))
        config = _for_pool(config, pool)
        wants_prior = any(FeatureSet.parse(f).prior for f in feature_sets)
        active: list[_TeamFit] = []  # the teams in the pool, oldest first: at most two at a time

        def finish(team: _TeamFit) -> bool:
            if not team.advance(pool, explain, result.explained):
                return False
            team.collect(con, write_clusters, labels_by_group, result)
            return True

        for spec, data, found in roles_of:
            if not found:
                skipped.append({"team": None, "role": None, "action": spec.name, "status": "skipped",
                                "error": f"{spec.dataset} has no rows" + (f" for teams {teams}" if teams else "")})
            for team in found:
                team_groups = groups(data.team(team), roles)
                if wants_prior:
                    team_groups = [_with_prior(con, group, spec, prior_run, result) for group in team_groups]
                active.append(_TeamFit(pool, team_groups, spec, config, feature_sets, models, progress, clustering,
                                       states, policies))
                # the previous team collected and this one's jobs handed out: the next team's rows load and its
                # first jobs are prepared while this team's last fits run
                _settle(pool, active, 1, finish)
        _settle(pool, active, 0, finish)
        pool.run()  # the execution states' partial policies
        result.jobs = {name: {"jobs": int(n), "seconds": seconds} for name, (n, seconds) in pool.tallies.items()}
    result.records[:0] = skipped
    if states and labels_by_group:
        result.states = execution_states(labels_by_group, policies, config)
    return result


def _team_label(spec: ActionSpec, group: Group) -> str:
    """The action and team, as every progress text and job label of a team's work starts."""
    return f"{spec.name} {group.team}"


def _say_what_runs(pool: WorkerPool, progress: Progress | None) -> None:
    """A fit of several seconds ends no job: `progress` hears what runs meanwhile rather than nothing."""
    if progress:
        pool.on_wait = lambda running: progress(0, running_text(running))


def running_text(running: list[tuple[str, float]]) -> str:
    """What the pool's workers are running, for a progress line: `kick T: S+B ExtraTrees (4 s)`, the longest first."""
    return "running " + "; ".join(f"{label} ({seconds:.0f} s)" for label, seconds in
                                  sorted(running, key=lambda r: -r[1]))


class _TeamFit:
    """One team's datasets (its outfield players, its goalie) in the pool: fitted, then explained when asked,
    then collected; what outlives the team is its results and, for the execution states, its rows' keys."""

    def __init__(self, pool: WorkerPool, team_groups: list[Group], spec: ActionSpec, config: LearnConfig,
                 feature_sets: list[str], models: str | Iterable[str], progress: Progress | None,
                 clustering: bool, states: bool, policies: dict[tuple[str, str, str], list[dict[str, Any]]]) -> None:
        self.spec, self.config = spec, config
        self.planned: list[tuple[_GroupScoring, _GroupClustering | None]] = []
        self.explained = False
        for group in team_groups:
            scoring = _GroupScoring(group, spec, config, feature_sets, models, progress)
            scoring.submit(pool)
            grouping = _GroupClustering(group, spec, config) if clustering else None
            if grouping is not None:
                grouping.submit(pool, partial(_clustered, pool, scoring, config, states, policies))
            self.planned.append((scoring, grouping))

    def advance(self, pool: WorkerPool, explain: bool, into: list[dict[str, Any]]) -> bool:
        """Whether the team is ready to collect; submits its explanation fits once its grid is in."""
        if not all(s.fitted() and (g is None or g.run is not None) for s, g in self.planned):
            return False
        if explain and not self.explained:
            self.explained = True
            for scoring, _grouping in self.planned:
                scoring.explain(pool, into)
        return all(scoring.explaining == 0 for scoring, _grouping in self.planned)

    def collect(self, con: duckdb.DuckDBPyConnection, write_clusters: bool,
                labels_by_group: dict[tuple[str, str, str], tuple[pd.DataFrame, np.ndarray]],
                result: LearnResult) -> None:
        config = self.config
        for scoring, grouping in self.planned:
            group = scoring.group
            if grouping is not None and grouping.run is not None:
                result.cluster_runs.append(grouping.run)
                result.clustering.extend(grouping.run.summary())
                if write_clusters:
                    write_labels(con, group.frame, grouping.run, config.seed)
                if config.chosen_clustering in grouping.run.labels:
                    labels_by_group[(group.team, group.role, self.spec.name)] = (
                        group.frame[KEYS].copy(), grouping.run.labels[config.chosen_clustering])
            scoring.collect(result)


def _settle(pool: WorkerPool, active: list[_TeamFit], keep: int, finish: Callable[[_TeamFit], bool]) -> None:
    """Run the pool until at most `keep` teams are left in `active` and the queue is handed out, finishing the
    oldest teams in order (so the records keep the team order whatever order the jobs end in)."""
    def settled() -> bool:
        while active and finish(active[0]):
            active.pop(0)
        return len(active) <= keep

    while True:
        pool.run(until=settled)
        if settled():
            return
        if not pool.busy:
            raise RuntimeError(f"the learning flow stalled: {len(active)} teams wait with no job left")


def _build_inputs(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], config: LearnConfig,
                  specs: list[ActionSpec], feature_sets: list[str], teams: list[str] | None = None,
                  prior_run: int | None = None) -> None:
    """Build (or refresh) every relation the requested actions and feature sets read; refuse a feature set whose
    input the domain does not define, so no set is skipped for want of a view."""
    from .. import views

    known = views.catalog()
    parsed = [FeatureSet.parse(f) for f in feature_sets]
    needed: list[str] = []
    for spec in specs:
        needed.append(spec.dataset)
        if spec.same_cycle_as:
            needed.append(config.action(spec.same_cycle_as).dataset)
        for fs in parsed:
            if fs.ff and not spec.goal_view:
                raise LookupError(f"feature set {fs.name} needs fast-forward labels for {spec.name}, and the domain "
                                  f"file's learning.actions.{spec.name} names no goal_view")
        if any(fs.ff for fs in parsed) and spec.goal_view:
            needed.append(spec.goal_view)
    unknown = [n for n in dict.fromkeys(needed) if n not in known]
    if unknown:
        raise LookupError(f"the learning flow reads {', '.join(unknown)}, which no view file of sql/ defines")
    if _has_matches(con):  # built from the matches' rows; with none there is nothing to build from
        create_views(con, domain, list(dict.fromkeys(needed)))
    ff = [fs.name for fs in parsed if fs.ff]
    for spec in specs:  # a relation neither built nor stored is refused here, not skipped as a record
        if not relation_exists(con, spec.dataset):
            raise ViewError(f"the database has no view {spec.dataset} and no matches to build it from: "
                            "ingest matches first (pylogmine ingest)")
        if ff and spec.goal_view and not relation_exists(con, spec.goal_view):
            raise ViewError(f"feature set {', '.join(ff)} needs the fast-forward labels of view {spec.goal_view}, "
                            "which is not in the database and no matches are there to build it from: ingest "
                            "matches first (pylogmine ingest)")
    if any(fs.prior for fs in parsed) and prior_run is None:
        from .prior import latest_run

        for spec in specs:
            found = [t for (t,) in con.execute(f"select distinct team from {spec.dataset} order by 1").fetchall()]
            lacking = [t for t in found if (not teams or t in teams) and latest_run(con, t) is None]
            if lacking:
                raise LookupError(f"the prior feature sets need a stored summary run for {', '.join(lacking)}: "
                                  "run `pylogmine summarize --db DB --team TEAM --length L --k K` first")


def build_inputs(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], actions: Iterable[str],
                 feature_sets: Iterable[str] | None = None, teams: list[str] | None = None,
                 prior_run: int | None = None) -> None:
    """What run_learning checks and builds first, for a caller that wants the refusal before its own output."""
    config = load_config(domain)
    sets = [FeatureSet.parse(f).name for f in (feature_sets or config.feature_sets)]
    _build_inputs(con, domain, config, [config.action(a) for a in actions], sets, teams, prior_run)


def _clustered(pool: WorkerPool, scoring: _GroupScoring, config: LearnConfig, states: bool,
               policies: dict[tuple[str, str, str], list[dict[str, Any]]], run: ClusteringRun) -> None:
    """A team's clustering is in: its chosen labels are the execution states, whose partial policies fit next."""
    if states and config.chosen_clustering in run.labels:
        _submit_policies(pool, scoring, run.labels[config.chosen_clustering], config, policies)


def _with_prior(con: duckdb.DuckDBPyConnection, group: Group, spec: ActionSpec, prior_run: int | None,
                result: LearnResult) -> Group:
    """The group with the next-action prior columns (a failure is recorded; the prior feature sets then skip)."""
    try:
        part, info = attach_prior(con, group.frame, spec.name, group.team, prior_run)
        group = Group(group.team, group.role, part)
    except Exception as error:  # the prior feature sets are then skipped, with this reason
        info = {"team": group.team, "action": spec.name, "error": f"{type(error).__name__}: {error}"}
    result.meta["priors"].append(info)
    return group


def _match_teams(con: duckdb.DuckDBPyConnection) -> list[str]:
    """The teams of the database's matches (the log table), in name order."""
    if not _has_log(con):
        return []
    return [t for (t,) in con.execute("select distinct team from (select team_l as team from log union all "
                                      "select team_r from log) where team is not null order by team").fetchall()]


def _known_teams(con: duckdb.DuckDBPyConnection, specs: list[ActionSpec]) -> list[str]:
    """The teams a request may name: those of the database's matches, and of any dataset stored as a table (a
    dataset view is not computed whole for this)."""
    stored = [s.dataset for s in specs if con.execute(
        "select count(*) from information_schema.tables where table_name = ? and table_type = 'BASE TABLE'",
        [s.dataset]).fetchone()[0]]
    found = set(_match_teams(con))
    for name in stored:
        found |= {str(t) for (t,) in con.execute(
            f"select distinct team from {ident(name)} where team is not null").fetchall()}
    return sorted(found)


def _check_teams(con: duckdb.DuckDBPyConnection, specs: list[ActionSpec], teams: list[str] | None) -> None:
    """A misspelt team is an error before any dataset is computed (no match or stored dataset names it)."""
    known = _known_teams(con, specs)
    if teams and known and not set(teams) & set(known):
        _no_rows(con, specs, teams)


def _no_rows(con: duckdb.DuckDBPyConnection, specs: list[ActionSpec], teams: list[str]) -> None:
    raise NotFoundError(f"no {', '.join(s.dataset for s in specs)} rows for team {', '.join(teams)}; "
                        f"teams: {', '.join(_known_teams(con, specs)) or 'none'}")


def _has_log(con: duckdb.DuckDBPyConnection) -> bool:
    return bool(con.execute("select count(*) from information_schema.tables where table_name = 'log'").fetchone()[0])


def _has_matches(con: duckdb.DuckDBPyConnection) -> bool:
    """Whether the database holds an ingested match the views could be built from."""
    return _has_log(con) and con.execute("select exists (select 1 from log)").fetchone()[0]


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
