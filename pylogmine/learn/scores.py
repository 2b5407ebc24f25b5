"""How a regression is scored: the measures of thesis Figs 3-2 to 3-5.

A module of its own because the flow (every fit) and the execution states (each state's partial policy) both
score with it, and neither may import the other.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from sklearn.metrics import (
    explained_variance_score,
    mean_absolute_error,
    mean_squared_error,
    r2_score,
)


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
