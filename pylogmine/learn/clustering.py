"""Parameter clustering (thesis 5.3, Appendix B): the ten algorithms, on an action's mirrored parameters.

The expert looks at a scatter plot (two parameters) or a histogram (one) coloured by each algorithm's clusters and
picks the one that matches what they see; the cluster label then stands for an internal execution state and becomes
a goal feature (Cluster-Perfect / Cluster-AUTO). Labels are written back to the database (table `param_cluster`) so
SQL users can join them to the dataset views.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import duckdb
import numpy as np
import pandas as pd
from sklearn import cluster, mixture
from sklearn.neighbors import KNeighborsClassifier

from ..errors import NotFoundError, OptionError
from .models import limited_threads

ALGORITHMS = ("MiniBatchKMeans", "AffinityPropagation", "MeanShift", "Ward", "AgglomerativeClustering", "DBSCAN",
              "HDBSCAN", "OPTICS", "Birch", "GaussianMixture")
# Algorithms whose time or memory grows with the square of the rows: fitted on a seeded sample.
QUADRATIC = {"AffinityPropagation", "MeanShift", "Ward", "AgglomerativeClustering", "OPTICS"}


def clustering_columns(parameters: tuple[str, ...], columns: list[str] | pd.Index) -> list[str]:
    """The space the algorithms run in: each parameter mirrored when it is an angle (thesis 5.3)."""
    columns = set(columns)
    return [f"{p}_mirror" if f"{p}_mirror" in columns else p for p in parameters]


def _estimator(algorithm: str, params: dict[str, Any], seed: int) -> Any:
    params = dict(params)
    if algorithm == "MiniBatchKMeans":
        return cluster.MiniBatchKMeans(random_state=seed, n_init="auto", **params)
    if algorithm == "AffinityPropagation":
        return cluster.AffinityPropagation(random_state=seed, **params)
    if algorithm == "MeanShift":
        return cluster.MeanShift(**params)
    if algorithm == "Ward":
        return cluster.AgglomerativeClustering(linkage="ward", **params)
    if algorithm == "AgglomerativeClustering":
        return cluster.AgglomerativeClustering(**params)
    if algorithm == "DBSCAN":
        return cluster.DBSCAN(**params)
    if algorithm == "HDBSCAN":
        import hdbscan  # the thesis' implementation (boruvka_balltree, alpha) rather than sklearn's port

        return hdbscan.HDBSCAN(**params)
    if algorithm == "OPTICS":
        return cluster.OPTICS(**params)
    if algorithm == "Birch":
        return cluster.Birch(**params)
    if algorithm == "GaussianMixture":
        return mixture.GaussianMixture(random_state=seed, **params)
    raise NotFoundError(f"unknown clustering algorithm {algorithm!r}; known: {', '.join(ALGORITHMS)}")


@dataclass
class ParamClusterer:
    """One algorithm fitted on parameter values; `predict` labels new rows (the test split, a new match).

    Algorithms without a predict (DBSCAN, Ward, ...) label a new row by its nearest fitted row, which is what their
    clusters mean for a point that was not there when they were found.
    """

    algorithm: str
    params: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    max_fit_rows: int = 1000

    def fit(self, X: np.ndarray, y: Any = None) -> "ParamClusterer":
        values = np.asarray(X, dtype="float64").reshape(len(X), -1)
        if len(values) < 2:
            raise OptionError("fewer than two rows to cluster")
        fit_rows = values
        if self.algorithm in QUADRATIC and len(values) > self.max_fit_rows:
            pick = np.random.default_rng(self.seed).choice(len(values), self.max_fit_rows, replace=False)
            fit_rows = values[np.sort(pick)]
        self.estimator_ = _estimator(self.algorithm, self.params, self.seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fitted = self.estimator_.fit(fit_rows)
        labels = getattr(fitted, "labels_", None)
        if labels is None:
            labels = fitted.predict(fit_rows)
        self.fit_labels_ = np.asarray(labels, dtype="int64")
        self.fit_rows_ = fit_rows
        self._nearest = None
        if not hasattr(self.estimator_, "predict") or self.algorithm in QUADRATIC | {"DBSCAN", "HDBSCAN"}:
            self._nearest = KNeighborsClassifier(n_neighbors=1).fit(fit_rows, self.fit_labels_)
        self.labels_ = self.predict(values) if fit_rows is not values else self.fit_labels_
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        values = np.asarray(X, dtype="float64").reshape(len(X), -1)
        if len(values) == 0:
            return np.zeros(0, dtype="int64")
        if self._nearest is not None:
            return self._nearest.predict(values).astype("int64")
        return np.asarray(self.estimator_.predict(values), dtype="int64")

    def transform(self, X: np.ndarray) -> np.ndarray:
        """The cluster label of each row as one column (the execution state of thesis 5.3)."""
        return self.predict(X).reshape(-1, 1)

    def fit_transform(self, X: np.ndarray, y: Any = None) -> np.ndarray:
        return self.fit(X, y).labels_.reshape(-1, 1)

    def get_feature_names_out(self, input_features: Any = None) -> np.ndarray:
        return np.asarray([f"{self.algorithm}_cluster"], dtype=object)

    @property
    def n_clusters_(self) -> int:
        return int(len(set(self.fit_labels_.tolist()) - {-1}))


@dataclass
class ClusteringRun:
    """Every algorithm's outcome on one (team, action): labels or the error that stopped it."""

    team: str
    role: str
    action: str
    columns: list[str]
    values: np.ndarray
    labels: dict[str, np.ndarray]
    errors: dict[str, str]
    n_clusters: dict[str, int]
    noise: dict[str, int]

    def summary(self) -> list[dict[str, Any]]:
        rows = []
        for algorithm in ALGORITHMS:
            if algorithm in self.labels:
                rows.append({"team": self.team, "role": self.role, "action": self.action, "algorithm": algorithm,
                             "status": "ok", "n_rows": int(len(self.values)),
                             "n_clusters": self.n_clusters[algorithm], "noise": self.noise[algorithm]})
            elif algorithm in self.errors:
                rows.append({"team": self.team, "role": self.role, "action": self.action, "algorithm": algorithm,
                             "status": "failed", "error": self.errors[algorithm], "n_rows": int(len(self.values))})
        return rows


ClusterOutcome = tuple[np.ndarray, int] | str  # (labels of every row, number of clusters) or the error message


def fit_algorithm(algorithm: str, params: dict[str, Any], seed: int, max_fit_rows: int,
                  values: np.ndarray) -> ClusterOutcome:
    """One algorithm on a team's parameter values: every row's label, or the error that stopped it (a job of
    the flow's worker pool; errors are values so that each one is reported, none hidden)."""
    try:
        with limited_threads(1):  # OPTICS is 40x slower with spinning BLAS threads on a busy machine
            fitted = ParamClusterer(algorithm, params, seed, max_fit_rows).fit(values)
    except Exception as error:
        return f"{type(error).__name__}: {error}"
    return fitted.labels_, fitted.n_clusters_


def clustering_run(team: str, role: str, action: str, columns: list[str], values: np.ndarray,
                   outcomes: dict[str, ClusterOutcome]) -> ClusteringRun:
    """The ClusteringRun of one (team, action) from its algorithms' outcomes (in the order given)."""
    labels: dict[str, np.ndarray] = {}
    errors: dict[str, str] = {}
    counts: dict[str, int] = {}
    noise: dict[str, int] = {}
    for algorithm, outcome in outcomes.items():
        if isinstance(outcome, str):
            errors[algorithm] = outcome
            continue
        labels[algorithm], counts[algorithm] = outcome
        noise[algorithm] = int((outcome[0] == -1).sum())
    return ClusteringRun(team, role, action, columns, values, labels, errors, counts, noise)


def run_all(frame: pd.DataFrame, columns: list[str], params: dict[str, dict[str, Any]], seed: int,
            max_fit_rows: int, team: str, role: str, action: str,
            algorithms: tuple[str, ...] = ALGORITHMS) -> ClusteringRun:
    """Run every algorithm on a team's parameters, one after the other; an algorithm that fails is kept with its
    error message (Appendix B's min_samples = 512 cannot work on a dataset of fewer rows: the expert should see
    that). The flow runs the same `fit_algorithm` calls in its worker pool instead."""
    values = frame[columns].to_numpy(dtype="float64")
    outcomes = {a: fit_algorithm(a, params.get(a, {}), seed, max_fit_rows, values) for a in algorithms}
    return clustering_run(team, role, action, columns, values, outcomes)


def write_labels(con: duckdb.DuckDBPyConnection, keys: pd.DataFrame, run: ClusteringRun, seed: int) -> int:
    """Replace this (action, team, role)'s labels in `param_cluster`; return the rows written.

    One row per dataset row per algorithm, keyed like the dataset views (log_id, cycle, stopped, side, unum), so
    `select ... from kick_dataset join param_cluster using (log_id, cycle, stopped, side, unum)` works in SQL.
    """
    frames = []
    for algorithm, labels in run.labels.items():
        part = keys[["log_id", "cycle", "stopped", "side", "unum"]].copy()
        part["action"], part["team"], part["role"] = run.action, run.team, run.role
        part["algorithm"], part["label"], part["seed"] = algorithm, labels.astype("int64"), seed
        frames.append(part)
    con.execute("delete from param_cluster where action = ? and team = ? and role = ?",
                [run.action, run.team, run.role])
    if not frames:
        return 0
    rows = pd.concat(frames, ignore_index=True)
    rows["log_id"] = rows["log_id"].astype(str)
    rows["side"] = rows["side"].astype(str)
    con.register("_param_cluster_rows", rows)
    try:
        con.execute("""
            insert into param_cluster
            select log_id, cycle, stopped, side, unum, action, team, role, algorithm, label, seed
            from _param_cluster_rows
        """)
    finally:
        con.unregister("_param_cluster_rows")
    return len(rows)
