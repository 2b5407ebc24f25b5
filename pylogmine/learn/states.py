"""The execution-state model Appendix A plans (beyond the thesis' experiments): a small FSM per team.

States are the chosen clustering algorithm's parameter clusters (`kick:2`), a partial policy per state is a model
fitted on that state's rows only, and transitions are counted between each player's consecutive actions in the
learned datasets (ordered by cycle, stopped). For actions the flow samples (dash, turn) consecutive means
consecutive among the sampled rows, so their transitions are indicative only.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from .config import LearnConfig
from .data import split_indices
from .features import FeatureSet
from .models import fit_predict, make_model
from .policy import FeaturePipeline

STATE_FEATURES = "S+B"


def transitions(states: pd.DataFrame) -> tuple[list[str], np.ndarray]:
    """Counts of state -> next state over each player's consecutive actions (one log, one side, one unum)."""
    ordered = states.sort_values(["log_id", "side", "unum", "cycle", "stopped", "action"], kind="mergesort")
    same_player = ((ordered["log_id"].to_numpy()[1:] == ordered["log_id"].to_numpy()[:-1])
                   & (ordered["side"].to_numpy()[1:] == ordered["side"].to_numpy()[:-1])
                   & (ordered["unum"].to_numpy()[1:] == ordered["unum"].to_numpy()[:-1]))
    names = sorted(ordered["state"].unique())
    index = {n: i for i, n in enumerate(names)}
    counts = np.zeros((len(names), len(names)), dtype="int64")
    src = ordered["state"].to_numpy()[:-1][same_player]
    dst = ordered["state"].to_numpy()[1:][same_player]
    for a, b in zip(src, dst):
        counts[index[a], index[b]] += 1
    return names, counts


def partial_policies(frame: pd.DataFrame, labels: np.ndarray, action: str, config: LearnConfig) -> list[dict]:
    """Per state: a model on that state's training rows vs the team's single model, on that state's test rows.

    If the partial policies beat the single one, the cluster is a decision context worth a policy of its own.
    """
    spec = config.action(action)
    task = next((t for t in spec.tasks if t.kind == "regression"), None)
    if task is None:
        return []
    model_name = config.fast_models[1] if len(config.fast_models) > 1 else config.fast_models[0]
    train_idx, test_idx = split_indices(len(frame), config.test_size, config.seed)
    fs = FeatureSet.parse(STATE_FEATURES)

    def fit_score(train_rows: np.ndarray, test_rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pipeline = FeaturePipeline(spec, task, fs, config)
        train, test = frame.iloc[train_rows], frame.iloc[test_rows]
        X_train = pipeline.fit_transform(train)
        y_train = pipeline.target_values(train)
        model = make_model(model_name, y_train.shape[1], config.seed, config.n_jobs)
        _, predicted = fit_predict(model, X_train, y_train, pipeline.transform(test))
        return pipeline.target_values(test), np.asarray(predicted).reshape(len(test_rows), -1)

    from .flow import regression_scores

    try:
        y_all, p_all = fit_score(train_idx, test_idx)
    except Exception as error:
        return [{"action": action, "status": "failed", "error": f"{type(error).__name__}: {error}"}]
    out = []
    test_labels = labels[test_idx]
    for state in sorted(set(labels.tolist())):
        tr = train_idx[labels[train_idx] == state]
        te_mask = test_labels == state
        row: dict[str, Any] = {"action": action, "state": f"{action}:{state}", "n_train": int(len(tr)),
                               "n_test": int(te_mask.sum()), "model": model_name, "features": STATE_FEATURES}
        if len(tr) < max(10, config.min_rows // 2) or te_mask.sum() < 5:
            row.update(status="skipped", error="too few rows in this state")
        else:
            try:
                y_state, p_state = fit_score(tr, test_idx[te_mask])
                row.update(status="ok", partial=regression_scores(y_state, p_state),
                           single=regression_scores(y_all[te_mask], p_all[te_mask]))
            except Exception as error:
                row.update(status="failed", error=f"{type(error).__name__}: {error}")
        out.append(row)
    return out


def execution_states(labels_by_group: dict[tuple[str, str, str], tuple[pd.DataFrame, np.ndarray]],
                     config: LearnConfig) -> list[dict[str, Any]]:
    """One FSM per (team, role) over the actions of the run: states, transition counts and probabilities, and
    the partial policies' scores."""
    by_team: dict[tuple[str, str], list[tuple[str, pd.DataFrame, np.ndarray]]] = {}
    for (team, role, action), (frame, labels) in labels_by_group.items():
        by_team.setdefault((team, role), []).append((action, frame, labels))
    out = []
    for (team, role), parts in sorted(by_team.items()):
        rows = []
        policies = []
        for action, frame, labels in sorted(parts, key=lambda p: p[0]):
            keys = frame[["log_id", "cycle", "stopped", "side", "unum"]].copy()
            keys["action"] = action
            keys["state"] = [f"{action}:{label}" for label in labels]
            rows.append(keys)
            policies += partial_policies(frame, labels, action, config)
        names, counts = transitions(pd.concat(rows, ignore_index=True))
        totals = counts.sum(axis=1, keepdims=True)
        probabilities = np.divide(counts, totals, out=np.zeros(counts.shape), where=totals > 0)
        out.append({"team": team, "role": role, "algorithm": config.chosen_clustering, "states": names,
                    "counts": counts.tolist(), "probabilities": probabilities.tolist(),
                    "partial_policies": policies})
    return out


__all__ = ["execution_states", "partial_policies", "transitions"]
