"""The estimators of the baseline sweep (thesis 3.3.2) and of the fast flow (thesis 5.1), by name.

Every model is scikit-learn's with its default hyper-parameters (as in the thesis), plus the seed where the
estimator takes one, so a run is reproducible. A name like `ExtraTreeClassifier[5, 30]` is a classifier trained on the
uniform discretisation of the targets (P1 rounded to 5, P2 to 30: thesis 3.3.2) whose predicted bins are decoded back
to parameter values, so regressors and classifiers are scored by the same regression metrics.
"""

from __future__ import annotations

import re
import warnings
from typing import Any, Callable

import numpy as np
from sklearn import (
    cross_decomposition,
    dummy,
    ensemble,
    gaussian_process,
    kernel_ridge,
    linear_model,
    naive_bayes,
    neighbors,
    neural_network,
    svm,
    tree,
)
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.multioutput import MultiOutputRegressor
from sklearn.utils import get_tags
from threadpoolctl import threadpool_limits

from ..errors import NotFoundError


def limited_threads(threads: int = 1) -> threadpool_limits:
    """Cap OpenMP and BLAS threads while fitting. On a shared machine their spin-waiting threads make
    HistGradientBoosting 20x slower than one thread; forests still parallelise through joblib's n_jobs."""
    return threadpool_limits(limits=threads)

# The sweep's regressors: every family scikit-learn offers for a dense multi-target problem.
SWEEP_REGRESSORS: dict[str, Callable[[], BaseEstimator]] = {
    "DummyRegressor": dummy.DummyRegressor,
    "LinearRegression": linear_model.LinearRegression,
    "Ridge": linear_model.Ridge,
    "Lasso": linear_model.Lasso,
    "ElasticNet": linear_model.ElasticNet,
    "Lars": linear_model.Lars,
    "LassoLars": linear_model.LassoLars,
    "OrthogonalMatchingPursuit": linear_model.OrthogonalMatchingPursuit,
    "BayesianRidge": linear_model.BayesianRidge,
    "ARDRegression": linear_model.ARDRegression,
    "HuberRegressor": linear_model.HuberRegressor,
    "SGDRegressor": linear_model.SGDRegressor,
    "RANSACRegressor": linear_model.RANSACRegressor,
    "TheilSenRegressor": linear_model.TheilSenRegressor,
    "PLSRegression": cross_decomposition.PLSRegression,
    "KNeighborsRegressor": neighbors.KNeighborsRegressor,
    "RadiusNeighborsRegressor": neighbors.RadiusNeighborsRegressor,
    "DecisionTreeRegressor": tree.DecisionTreeRegressor,
    "ExtraTreeRegressor": tree.ExtraTreeRegressor,
    "ExtraTreesRegressor": ensemble.ExtraTreesRegressor,
    "RandomForestRegressor": ensemble.RandomForestRegressor,
    "BaggingRegressor": ensemble.BaggingRegressor,
    "AdaBoostRegressor": ensemble.AdaBoostRegressor,
    "GradientBoostingRegressor": ensemble.GradientBoostingRegressor,
    "HistGradientBoostingRegressor": ensemble.HistGradientBoostingRegressor,
    "SVR": svm.SVR,
    "NuSVR": svm.NuSVR,
    "LinearSVR": svm.LinearSVR,
    "KernelRidge": kernel_ridge.KernelRidge,
    "MLPRegressor": neural_network.MLPRegressor,
    "GaussianProcessRegressor": gaussian_process.GaussianProcessRegressor,
}

# The sweep's classifiers, each run on every discretisation the domain file lists for the action.
SWEEP_CLASSIFIERS: dict[str, Callable[[], BaseEstimator]] = {
    "DecisionTreeClassifier": tree.DecisionTreeClassifier,
    "ExtraTreeClassifier": tree.ExtraTreeClassifier,
    "ExtraTreesClassifier": ensemble.ExtraTreesClassifier,
    "RandomForestClassifier": ensemble.RandomForestClassifier,
    "KNeighborsClassifier": neighbors.KNeighborsClassifier,
    "GaussianNB": naive_bayes.GaussianNB,
}

# Classifiers for labels (goal labels, cluster labels, tackle foul): thesis 5.1's candidates.
CLASSIFIERS: dict[str, Callable[[], BaseEstimator]] = {
    **SWEEP_CLASSIFIERS,
    "HistGradientBoostingClassifier": ensemble.HistGradientBoostingClassifier,
    "GradientBoostingClassifier": ensemble.GradientBoostingClassifier,
    "BaggingClassifier": ensemble.BaggingClassifier,
    "AdaBoostClassifier": ensemble.AdaBoostClassifier,
    "LogisticRegression": linear_model.LogisticRegression,
    "DummyClassifier": dummy.DummyClassifier,
}

_DISCRETISED = re.compile(r"^(?P<base>\w+)\[(?P<steps>[0-9.,\s]+)\]$")


def _seeded(estimator: BaseEstimator, seed: int, n_jobs: int | None) -> BaseEstimator:
    params = estimator.get_params(deep=False)
    updates: dict[str, Any] = {}
    if "random_state" in params:
        updates["random_state"] = seed
    if "n_jobs" in params and n_jobs is not None:
        updates["n_jobs"] = n_jobs
    return estimator.set_params(**updates)


def make_classifier(name: str, seed: int = 0, n_jobs: int | None = None) -> BaseEstimator:
    """A label classifier by name, default hyper-parameters, seeded."""
    if name not in CLASSIFIERS:
        raise NotFoundError(f"unknown classifier {name!r}; known: {', '.join(CLASSIFIERS)}")
    return _seeded(CLASSIFIERS[name](), seed, n_jobs)


def discretise(values: np.ndarray, steps: tuple[float, ...]) -> np.ndarray:
    """Thesis 3.3.2's rule: round(p / step) * step per target (numpy's round, half to even, like Python's)."""
    values = np.asarray(values, dtype="float64").reshape(len(values), -1)
    return np.round(values / np.asarray(steps, dtype="float64")) * np.asarray(steps, dtype="float64")


class DiscretisedClassifier(RegressorMixin, BaseEstimator):
    """A classifier on the uniform discretisation of the targets, predicting the bins' parameter values.

    The joint label of a multi-target row is the tuple of its bins (`kick[100, 300]`), so P1 and P2 are learned
    together as the thesis did; predictions decode back to numbers, so MSE, R^2, ... compare with the regressors.
    """

    def __init__(self, classifier: BaseEstimator, steps: tuple[float, ...]) -> None:
        self.classifier = classifier
        self.steps = steps

    def labels(self, y: np.ndarray) -> np.ndarray:
        bins = discretise(y, self.steps)
        return np.asarray(["|".join(f"{v:g}" for v in row) for row in bins], dtype=object)

    def fit(self, X: np.ndarray, y: np.ndarray) -> "DiscretisedClassifier":
        y = np.asarray(y, dtype="float64").reshape(len(y), -1)
        if y.shape[1] != len(self.steps):
            raise ValueError(f"{len(self.steps)} discretisation steps for {y.shape[1]} targets")
        self.n_targets_ = y.shape[1]
        self.classifier_ = clone(self.classifier).fit(X, self.labels(y))
        return self

    def predict_labels(self, X: np.ndarray) -> np.ndarray:
        return self.classifier_.predict(X)

    def predict(self, X: np.ndarray) -> np.ndarray:
        labels = self.predict_labels(X)
        out = np.array([[float(v) for v in str(label).split("|")] for label in labels])
        return out[:, 0] if self.n_targets_ == 1 else out


def model_kind(name: str) -> str:
    """`regressor`, `discretised` (a classifier on bins) or `classifier` (for a label target)."""
    if _DISCRETISED.match(name):
        return "discretised"
    if name in SWEEP_REGRESSORS:
        return "regressor"
    if name in CLASSIFIERS:
        return "classifier"
    raise NotFoundError(f"unknown model {name!r}")


def discretised_name(base: str, steps: tuple[float, ...]) -> str:
    return f"{base}[{', '.join(f'{s:g}' for s in steps)}]"


def make_model(name: str, n_targets: int, seed: int = 0, n_jobs: int | None = None) -> BaseEstimator:
    """A fresh estimator for `name`: a regressor (wrapped for several targets when it predicts one), a
    classifier on a discretisation (`ExtraTreeClassifier[5, 30]`), or a plain classifier."""
    match = _DISCRETISED.match(name)
    if match:
        steps = tuple(float(s) for s in match.group("steps").split(","))
        return DiscretisedClassifier(make_classifier(match.group("base"), seed, n_jobs), steps)
    if name in CLASSIFIERS:
        return make_classifier(name, seed, n_jobs)
    if name not in SWEEP_REGRESSORS:
        raise NotFoundError(f"unknown model {name!r}; regressors: {', '.join(SWEEP_REGRESSORS)}")
    estimator = _seeded(SWEEP_REGRESSORS[name](), seed, n_jobs)
    if n_targets > 1 and not get_tags(estimator).target_tags.multi_output:
        return MultiOutputRegressor(estimator)
    return estimator


def sweep_models(discretisations: tuple[tuple[float, ...], ...]) -> list[str]:
    """The full sweep for an action: every regressor, and every sweep classifier on each discretisation."""
    names = list(SWEEP_REGRESSORS)
    for steps in discretisations:
        names += [discretised_name(base, steps) for base in SWEEP_CLASSIFIERS]
    return names


def fit_predict(model: BaseEstimator, X_train: np.ndarray, y_train: np.ndarray,
                X_test: np.ndarray) -> tuple[BaseEstimator, np.ndarray]:
    """Fit and predict, with convergence chatter silenced (it is not a failure; a NaN prediction is)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fitted = model.fit(X_train, y_train.ravel() if y_train.ndim == 2 and y_train.shape[1] == 1 else y_train)
        predicted = np.asarray(fitted.predict(X_test))
    if predicted.dtype.kind in "fc" and not np.isfinite(predicted).all():
        raise ValueError("the model predicted NaN or infinite values")
    return fitted, predicted
