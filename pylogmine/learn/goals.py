"""Goal features G_t (thesis 5.1): the fast-forward label or the parameter cluster, Perfect or AUTO.

Perfect uses the true label of every row: an upper bound, since a policy in play cannot look ahead. AUTO learns the
label from the state features and uses the prediction instead (steps 3-5 of thesis Fig. 5-1), without leakage: the
classifier is fitted on the training split only, the training rows get cross-fitted predictions (each from a model
that never saw that row's label), and test rows get the training model's prediction: their labels are never read.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sklearn.base import clone
from sklearn.metrics import accuracy_score, f1_score, precision_score, recall_score
from sklearn.model_selection import KFold, StratifiedKFold

from .features import one_hot
from .models import make_classifier


def label_scores(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float]:
    """Weighted F1, precision, recall and accuracy: the thesis' classification-step metrics (Fig. 5-2)."""
    y_true = np.asarray(y_true).astype(str)
    y_pred = np.asarray(y_pred).astype(str)
    return {
        "f1": float(f1_score(y_true, y_pred, average="weighted", zero_division=0)),
        "precision": float(precision_score(y_true, y_pred, average="weighted", zero_division=0)),
        "recall": float(recall_score(y_true, y_pred, average="weighted", zero_division=0)),
        "accuracy": float(accuracy_score(y_true, y_pred)),
    }


def folds(labels: np.ndarray, n_folds: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Stratified folds when every label has enough rows, plain shuffled folds otherwise (rare labels: goals)."""
    labels = np.asarray(labels).astype(str)
    _, counts = np.unique(labels, return_counts=True)
    splitter = (StratifiedKFold(n_folds, shuffle=True, random_state=seed) if counts.min() >= n_folds
                else KFold(n_folds, shuffle=True, random_state=seed))
    return list(splitter.split(np.zeros(len(labels)), labels))


def cross_fit_predict(classifier: Any, X: np.ndarray, labels: np.ndarray, n_folds: int,
                      seed: int) -> np.ndarray:
    """Out-of-fold predictions for the training rows: row i's prediction comes from a model that never saw i."""
    labels = np.asarray(labels).astype(str)
    predicted = np.empty(len(labels), dtype=object)
    for train_idx, held_idx in folds(labels, n_folds, seed):
        train_labels = labels[train_idx]
        if len(set(train_labels)) == 1:  # a fold with one label: that label is the only possible prediction
            predicted[held_idx] = train_labels[0]
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = clone(classifier).fit(X[train_idx], train_labels)
        predicted[held_idx] = model.predict(X[held_idx])
    return predicted.astype(str)


@dataclass
class GoalFeature:
    """One goal feature, fitted on the training rows' labels; columns are one-hot over the training labels."""

    name: str  # "FF" or "Cluster"
    mode: str  # "perfect" or "auto"
    classifier: str = "RandomForestClassifier"
    n_folds: int = 3
    seed: int = 0
    n_jobs: int | None = None
    scores_: dict[str, float] = field(default_factory=dict)

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> "GoalFeature":
        """Fit on the training rows' state features X and labels y; their columns are their true labels (Perfect)
        or cross-fitted predictions (AUTO), kept so that feature sets sharing this goal and these rows reuse one fit
        (`training_columns`)."""
        if y is None:
            raise ValueError(f"{self.name} goal feature: fit needs the training rows' labels (y)")
        labels = np.asarray(y).astype(str)
        self.categories_ = sorted(set(labels.tolist()))
        if self.mode == "perfect":
            self.training_labels_ = labels
            return self
        base = make_classifier(self.classifier, self.seed, self.n_jobs)
        if len(self.categories_) == 1:
            self.model_ = None
            predicted = labels.copy()
        else:
            predicted = cross_fit_predict(base, X, labels, self.n_folds, self.seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.model_ = clone(base).fit(X, labels)
        self.scores_ = label_scores(labels, predicted)
        self.training_labels_ = predicted
        return self

    def training_columns(self) -> np.ndarray:
        """The columns of the rows `fit` saw."""
        return one_hot(self.training_labels_, self.categories_)

    def transform(self, X: np.ndarray, y: np.ndarray | None = None) -> np.ndarray:
        """Columns for new rows. Perfect one-hots their true labels y; AUTO ignores y entirely: that is the
        no-leakage guarantee."""
        if self.mode == "perfect":
            if y is None:
                raise ValueError(f"{self.name}-Perfect needs the true labels of the rows it predicts")
            return one_hot(np.asarray(y).astype(str), self.categories_)
        return one_hot(self.predict_labels(X), self.categories_)

    def get_feature_names_out(self, input_features: Any = None) -> np.ndarray:
        """One column per training label: <name>-<mode>=<label>."""
        return np.asarray([f"{self.name}-{self.mode}={c}" for c in self.categories_], dtype=object)

    def predict_labels(self, X: np.ndarray) -> np.ndarray:
        if self.model_ is None:
            return np.full(len(X), self.categories_[0], dtype=object)
        return np.asarray(self.model_.predict(X)).astype(str)


def fit_goal(goal: GoalFeature, labels: np.ndarray, X: np.ndarray) -> GoalFeature | str:
    """`goal.fit` as a job of the flow's worker pool: the fitted goal, or the error that stopped it (the feature
    sets using it are then reported as skipped, with that reason)."""
    try:
        return goal.fit(X, labels)
    except Exception as error:
        return f"{type(error).__name__}: {error}"
