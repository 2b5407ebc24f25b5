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
from .policy import FeaturePipeline
from .pool import FitOutcome
from .scores import regression_scores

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


class PartialPolicies:
    """The partial policies of one (team, role, action), as independent fits for the flow's worker pool.

    Per state: a model on that state's training rows vs the team's single model, on that state's test rows. If the
    partial policies beat the single one, the cluster is a decision context worth a policy of its own. The single
    model is the flow's own S+B fit of the same model on the same split; the flow passes that outcome on instead of
    fitting it again when it scored S+B (`single_key`).
    """

    def __init__(self, frame: pd.DataFrame, labels: np.ndarray, action: str, config: LearnConfig) -> None:
        spec = config.action(action)
        self.action = action
        self.task = next((t for t in spec.tasks if t.kind == "regression"), None)
        self.model = config.fast_models[1] if len(config.fast_models) > 1 else config.fast_models[0]
        self.fits: dict[str, tuple[Any, ...]] = {}  # "single" and each state's name -> fit_and_predict arguments
        self.error: str | None = None
        self._states: list[dict[str, Any]] = []
        self._y: dict[str, np.ndarray] = {}  # each fit's test targets
        self._masks: dict[str, np.ndarray] = {}  # each state's rows among the single model's test rows
        if self.task is None:
            return
        self._spec, self._config, self._frame = spec, config, frame
        train_idx, test_idx = split_indices(len(frame), config.test_size, config.seed)
        try:
            self.fits["single"] = self._fit_args("single", train_idx, test_idx)
        except Exception as error:
            self.error = f"{type(error).__name__}: {error}"
            return
        test_labels = labels[test_idx]
        for state in sorted(set(labels.tolist())):
            name = f"{action}:{state}"
            tr = train_idx[labels[train_idx] == state]
            te_mask = test_labels == state
            row: dict[str, Any] = {"action": action, "state": name, "n_train": int(len(tr)),
                                   "n_test": int(te_mask.sum()), "model": self.model, "features": STATE_FEATURES}
            if len(tr) < max(10, config.min_rows // 2) or te_mask.sum() < 5:
                row.update(status="skipped", error="too few rows in this state")
            else:
                try:
                    self.fits[name] = self._fit_args(name, tr, test_idx[te_mask])
                    self._masks[name] = te_mask
                except Exception as error:
                    row.update(status="failed", error=f"{type(error).__name__}: {error}")
            self._states.append(row)

    @property
    def single_key(self) -> tuple[str, str, str] | None:
        """(task, feature set, model) of the flow's record the single model equals."""
        return None if self.task is None else (self.task.name, STATE_FEATURES, self.model)

    def _fit_args(self, name: str, train_rows: np.ndarray, test_rows: np.ndarray) -> tuple[Any, ...]:
        pipeline = FeaturePipeline(self._spec, self.task, FeatureSet.parse(STATE_FEATURES), self._config)
        train, test = self._frame.iloc[train_rows], self._frame.iloc[test_rows]
        X_train = pipeline.fit_transform(train)
        y_train = pipeline.target_values(train)
        self._y[name] = pipeline.target_values(test)
        cfg = self._config
        return (self.model, y_train.shape[1], cfg.seed, cfg.n_jobs, X_train, y_train, pipeline.transform(test),
                self._y[name])

    def rows(self, outcomes: dict[str, FitOutcome]) -> list[dict[str, Any]]:
        """The per-state rows, once every fit in `fits` has its outcome."""
        if self.task is None:
            return []
        single = outcomes.get("single")
        if self.error is None and single is not None and single.status != "ok":
            self.error = single.error
        if self.error is not None:
            return [{"action": self.action, "status": "failed", "error": self.error}]
        y_all = self._y["single"]
        p_all = np.asarray(single.predicted).reshape(len(y_all), -1)
        out = []
        for row in self._states:
            row = dict(row)
            mask = self._masks.get(row["state"])
            if mask is not None:
                outcome = outcomes[row["state"]]
                if outcome.status == "ok":
                    y_state = self._y[row["state"]]
                    p_state = np.asarray(outcome.predicted).reshape(len(y_state), -1)
                    row.update(status="ok", partial=regression_scores(y_state, p_state),
                               single=regression_scores(y_all[mask], p_all[mask]))
                else:
                    row.update(status="failed", error=outcome.error)
            out.append(row)
        return out


def execution_states(labels_by_group: dict[tuple[str, str, str], tuple[pd.DataFrame, np.ndarray]],
                     policies: dict[tuple[str, str, str], list[dict[str, Any]]],
                     config: LearnConfig) -> list[dict[str, Any]]:
    """One FSM per (team, role) over the actions of the run: states, transition counts and probabilities, and
    the partial policies' rows (`PartialPolicies.rows`, per (team, role, action))."""
    by_team: dict[tuple[str, str], list[tuple[str, pd.DataFrame, np.ndarray]]] = {}
    for (team, role, action), (frame, labels) in labels_by_group.items():
        by_team.setdefault((team, role), []).append((action, frame, labels))
    out = []
    for (team, role), parts in sorted(by_team.items()):
        rows = []
        team_policies = []
        for action, frame, labels in sorted(parts, key=lambda p: p[0]):
            keys = frame[["log_id", "cycle", "stopped", "side", "unum"]].copy()
            keys["action"] = action
            keys["state"] = [f"{action}:{label}" for label in labels]
            rows.append(keys)
            team_policies += policies.get((team, role, action), [])
        names, counts = transitions(pd.concat(rows, ignore_index=True))
        totals = counts.sum(axis=1, keepdims=True)
        probabilities = np.divide(counts, totals, out=np.zeros(counts.shape), where=totals > 0)
        out.append({"team": team, "role": role, "algorithm": config.chosen_clustering, "states": names,
                    "counts": counts.tolist(), "probabilities": probabilities.tolist(),
                    "partial_policies": team_policies})
    return out


__all__ = ["PartialPolicies", "execution_states", "transitions"]
