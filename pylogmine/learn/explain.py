"""What the best model of a team learned: its test-row predictions and which features it relies on.

The flow's fits return predictions only (models stay in the worker processes), so the best (feature set, model)
of each team and task is fitted once more, on the same split and seed, in a worker; that job also measures
permutation importance on the test rows: the drop of the model's score when one feature's values are shuffled
across the rows. A one-hot or missing-indicator column is shuffled together with the feature it came from, so the
importances name dataset columns, not encoded ones. Every permuted copy of a chunk of features is predicted in
one call, which keeps this to a few seconds for the models of thesis 5.1.
"""

from __future__ import annotations

import re
import time
from typing import Any

import numpy as np

#: permutations per feature; the report shows their mean and spread
REPEATS = 3
#: features kept per model, most important first
TOP = 15
#: test-row copies predicted in one call (bounds the worker's memory: rows x columns x 8 bytes, and a model may copy
#: them once more; 4,000 x 860 columns is 28 MB, where 20,000 made the demo's explaining worker the process tree's
#: peak; a call predicts thousands of rows, so its fixed cost stays small)
CHUNK_ROWS = 4_000

_ENCODED = re.compile(r"^missing\((?P<missing>.+)\)$|^(?P<column>[^=]+)=")


def feature_groups(names: list[str]) -> dict[str, list[int]]:
    """Encoded column positions per dataset feature: `x=cat` and `missing(x)` belong to `x`."""
    groups: dict[str, list[int]] = {}
    for j, name in enumerate(names):
        match = _ENCODED.match(name)
        base = (match.group("missing") or match.group("column")) if match else name
        groups.setdefault(base, []).append(j)
    return groups


def _score(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """R^2 averaged over the targets for numbers, accuracy for labels: the model's own default score."""
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    if y_true.dtype.kind not in "fciu":
        return float(np.mean(y_true.astype(str) == y_pred.astype(str)))
    y_true = y_true.reshape(len(y_true), -1).astype("float64")
    y_pred = y_pred.reshape(len(y_pred), -1).astype("float64")
    residual = ((y_true - y_pred) ** 2).sum(axis=0)
    total = ((y_true - y_true.mean(axis=0)) ** 2).sum(axis=0)
    r2 = np.where(total > 0, 1 - residual / np.where(total > 0, total, 1), 0.0)
    return float(r2.mean())


def _drops(model: Any, X: np.ndarray, y: np.ndarray, base: float, groups: list[list[int]],
           rng: np.random.Generator) -> np.ndarray:
    """One shuffle of each group of columns: the score drop of each, predicted a chunk of copies per call."""
    drops = np.zeros(len(groups))
    orders = [rng.permutation(len(X)) for _ in groups]
    per_chunk = max(1, CHUNK_ROWS // max(len(X), 1))
    for start in range(0, len(groups), per_chunk):
        part = range(start, min(start + per_chunk, len(groups)))
        stacked = np.concatenate([X] * len(part))
        for k, g in enumerate(part):
            block = stacked[k * len(X):(k + 1) * len(X)]
            block[:, groups[g]] = X[orders[g]][:, groups[g]]
        predicted = np.asarray(model.predict(stacked))
        for k, g in enumerate(part):
            drops[g] = base - _score(y, predicted[k * len(X):(k + 1) * len(X)])
    return drops


def permutation_importance(model: Any, X: np.ndarray, y: np.ndarray, names: list[str], seed: int,
                           repeats: int = REPEATS, top: int = TOP) -> list[dict[str, Any]]:
    """The `top` dataset features by mean score drop over `repeats` shuffles, with the drops' spread.

    Every feature is shuffled once; only the 2 x `top` largest drops are shuffled again (the rest cannot reach
    the top on a second look unless the first was off by more than the gap), which makes this ~3x cheaper than
    repeating every feature: HistGradientBoosting predicts ~30k rows a second on 400 columns.
    """
    base = _score(y, model.predict(X))
    named = list(feature_groups(names).items())
    groups = [columns for _name, columns in named]
    rng = np.random.default_rng(seed)
    first = _drops(model, X, y, base, groups, rng)
    keep = list(np.argsort(-first, kind="stable")[: 2 * top])
    drops = {g: [first[g]] for g in keep}
    for _ in range(repeats - 1):
        again = _drops(model, X, y, base, [groups[g] for g in keep], rng)
        for g, d in zip(keep, again):
            drops[g].append(d)
    rows = [{"feature": named[g][0], "importance": float(np.mean(drops[g])), "std": float(np.std(drops[g]))}
            for g in keep]
    return sorted(rows, key=lambda row: -row["importance"])[:top]


def explain_fit(name: str, n_targets: int, seed: int, n_jobs: int | None, X_train: np.ndarray, y_train: np.ndarray,
                X_test: np.ndarray, y_test: np.ndarray, names: list[str]) -> dict[str, Any]:
    """Fit one named model and return its test predictions and top features (a worker-pool job: errors are
    returned as values, so a failure shows in the report instead of stopping the flow)."""
    from .models import fit_predict, make_model

    started = time.perf_counter()
    try:
        model = make_model(name, n_targets, seed, n_jobs)
        fitted, predicted = fit_predict(model, X_train, y_train, X_test)
        importances = permutation_importance(fitted, X_test, y_test, names, seed)
    except Exception as error:
        return {"error": f"{type(error).__name__}: {error}"[:500], "seconds": time.perf_counter() - started}
    return {"predicted": predicted, "importances": importances, "score": _score(y_test, predicted),
            "seconds": time.perf_counter() - started}
