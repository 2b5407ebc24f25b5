"""A learned action policy: state (and goal) features in, action parameters out, scikit-learn style.

`FeaturePipeline` is everything between a dataset frame and a model (column choice, encoding, goal features) and
is fitted on training rows only; `ActionPolicy` pairs it with an estimator so a user can fit a team's kick policy,
predict the parameters for states of their own agent, and save it to disk.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator
from sklearn.metrics import accuracy_score, r2_score

from ..domain import load_domain
from ..errors import InputError, NotFoundError, OptionError
from .clustering import ParamClusterer, clustering_columns
from .config import ActionSpec, LearnConfig, Task, load_config
from .features import Encoder, FeatureSet, select_columns, target_columns
from .goals import GoalFeature
from .models import fit_predict, limited_threads, make_model

FF_LABEL = "ff_label"
PRIOR_PREFIX = "prior_"


GoalKey = tuple[str, str, tuple[str, ...]]  # goal name, mode, state columns


class TrainingFits:
    """What the feature sets of one training split share, fitted once for all of them.

    The flow scores up to nine feature sets per team that overlap: S+B, S+B+mirror and the S+B+goal sets encode the
    same state columns, Cluster-Perfect and Cluster-AUTO cluster the same training rows, and an AUTO goal
    classifier on the same state columns is the same fit whatever else a set holds. Each piece is keyed by what
    determines it, so sharing changes no number. Bound to one training frame and one configuration.
    """

    def __init__(self, frame: pd.DataFrame, config: LearnConfig) -> None:
        self.frame = frame
        self.config = config
        self.encoded: dict[tuple[str, ...], tuple[Encoder, np.ndarray]] = {}
        self.clusterers: dict[tuple[str, ...], ParamClusterer] = {}
        self.goals: dict[GoalKey, GoalFeature] = {}

    def state(self, columns: list[str]) -> tuple[Encoder, np.ndarray]:
        """The encoder of these columns, fitted on the training rows, and the rows' encoded matrix."""
        key = tuple(columns)
        if key not in self.encoded:
            encoder = Encoder(columns).fit(self.frame)
            self.encoded[key] = (encoder, encoder.transform(self.frame))
        return self.encoded[key]

    def clusterer(self, columns: list[str]) -> ParamClusterer:
        """The domain's chosen clustering of the training rows' parameters (the Cluster-* labels)."""
        key = tuple(columns)
        if key not in self.clusterers:
            cfg = self.config
            algorithm = cfg.chosen_clustering
            self.clusterers[key] = ParamClusterer(algorithm, cfg.clustering_params.get(algorithm, {}), cfg.seed,
                                                  cfg.max_fit_rows).fit(self.frame[columns].to_numpy("float64"))
        return self.clusterers[key]


class FeaturePipeline:
    """Frame -> design matrix for one (action, task, feature set); every statistic comes from the training rows.

    Order of the steps follows thesis Fig. 5-1: the state features (S / order / B) are encoded; a goal feature is
    then added from the true label (Perfect) or from a classifier on those state features (AUTO, cross-fitted on
    the training rows). Cluster labels come from the domain's chosen clustering algorithm fitted on the training
    rows' mirrored parameters, so even the cluster boundaries never see a test row.
    """

    def __init__(self, spec: ActionSpec, task: Task, feature_set: str | FeatureSet, config: LearnConfig) -> None:
        self.spec = spec
        self.task = task
        self.fs = feature_set if isinstance(feature_set, FeatureSet) else FeatureSet.parse(feature_set)
        self.config = config

    # -- columns -------------------------------------------------------------------------------
    def targets(self, frame: pd.DataFrame) -> list[str]:
        return target_columns(self.task.targets, frame.columns, self.fs.mirror)

    def target_values(self, frame: pd.DataFrame) -> np.ndarray:
        columns = self.targets(frame)
        if self.task.kind == "classification":
            return frame[columns[0]].astype(str).to_numpy()
        return frame[columns].to_numpy(dtype="float64")

    def _base_columns(self, frame: pd.DataFrame) -> list[str]:
        columns = select_columns(frame.columns, self.fs)
        if self.fs.prior:
            prior = [c for c in frame.columns if c.startswith(PRIOR_PREFIX)]
            if not prior:
                raise OptionError("feature set uses `prior` but the frame has no prior_ columns (Part II's "
                                 "next-action prior)")
            columns += prior
        if not columns:
            raise OptionError(f"feature set {self.fs.name!r} selects no columns of the dataset")
        return columns

    def _cluster_labels(self, frame: pd.DataFrame) -> np.ndarray:
        return self.clusterer_.predict(frame[self.cluster_columns_].to_numpy(dtype="float64")).astype(str)

    # -- fit / transform -----------------------------------------------------------------------
    def fit_state(self, frame: pd.DataFrame, shared: TrainingFits) -> np.ndarray:
        """Step 1: the encoded state columns (S / order / B / prior) of the training rows."""
        self.columns_ = self._base_columns(frame)
        self.encoder_, X = shared.state(self.columns_)
        return X

    def goal_plan(self, frame: pd.DataFrame, shared: TrainingFits) -> list[tuple[GoalKey, GoalFeature, np.ndarray]]:
        """Step 2's goal features, unfitted, each with its training labels and its key in `shared.goals` (after
        `fit_state`). The flow fits the AUTO ones in its worker pool before `fit_transform` takes them."""
        cfg = self.config
        plan: list[tuple[GoalFeature, np.ndarray]] = []
        if self.fs.ff:
            if FF_LABEL not in frame.columns:
                raise OptionError(f"{self.spec.name}: FF features need fast-forward labels "
                                 f"({self.spec.goal_view or 'no goal view for this action'})")
            plan.append((GoalFeature("FF", self.fs.ff, cfg.goal_classifier, cfg.cv_folds, cfg.seed, cfg.n_jobs),
                         frame[FF_LABEL].to_numpy()))
        if self.fs.cluster:
            self.cluster_columns_ = clustering_columns(self.spec.parameters, frame.columns)
            self.clusterer_ = shared.clusterer(self.cluster_columns_)
            plan.append((GoalFeature("Cluster", self.fs.cluster, cfg.cluster_classifier, cfg.cv_folds, cfg.seed,
                                     cfg.n_jobs), self.clusterer_.labels_.astype(str)))
        return [((goal.name, goal.mode, tuple(self.columns_)), goal, labels) for goal, labels in plan]

    def fit_transform(self, frame: pd.DataFrame, shared: TrainingFits | None = None) -> np.ndarray:
        """The training rows' design matrix. `shared` lends the fits other feature sets already made on the same
        training rows (it must be bound to `frame` and this pipeline's configuration)."""
        if shared is None:
            shared = TrainingFits(frame, self.config)
        elif shared.frame is not frame or shared.config is not self.config:
            raise ValueError("the shared fits belong to another training frame or configuration")
        X = self.fit_state(frame, shared)
        blocks = [X]
        self.goals_: list[GoalFeature] = []
        for key, goal, labels in self.goal_plan(frame, shared):
            if key not in shared.goals:
                shared.goals[key] = goal.fit(X, labels)
            self.goals_.append(shared.goals[key])
            blocks.append(self.goals_[-1].training_columns())
        return np.hstack(blocks)

    def transform(self, frame: pd.DataFrame) -> np.ndarray:
        X = self.encoder_.transform(frame)
        blocks = [X]
        for goal in self.goals_:
            labels = None
            if goal.mode == "perfect":
                labels = frame[FF_LABEL].to_numpy() if goal.name == "FF" else self._cluster_labels(frame)
            blocks.append(goal.transform(X, labels))
        return np.hstack(blocks)

    def get_feature_names_out(self, input_features: Any = None) -> np.ndarray:
        """The columns of the design matrix: the encoded state, then each goal feature's one-hot columns."""
        return np.asarray(self.feature_names_, dtype=object)

    @property
    def feature_names_(self) -> list[str]:
        names = list(self.encoder_.get_feature_names_out())
        for goal in self.goals_:
            names += list(goal.get_feature_names_out())
        return names


class ActionPolicy(BaseEstimator):
    """A team's policy for one action: `fit` on a dataset frame, `predict` the action's parameters.

    >>> policy = ActionPolicy("kick", feature_set="S+B", model="ExtraTreesRegressor").fit(train)  # doctest: +SKIP
    >>> policy.predict(states)  # DataFrame with columns p1, p2  # doctest: +SKIP

    The frame is a dataset view's rows (`ws.table("kick_dataset")`), with `ff_label` joined for FF feature sets.
    With `mirror` the predicted angles are the mirrored ones (thesis 4.3: [-180, 0] onto [0, 180]).
    """

    def __init__(self, action: str = "kick", feature_set: str = "S+B", model: str = "ExtraTreesRegressor",
                 task: str | None = None, domain: dict[str, Any] | str | None = None, seed: int = 0) -> None:
        self.action = action
        self.feature_set = feature_set
        self.model = model
        self.task = task
        self.domain = domain
        self.seed = seed

    def _config(self) -> LearnConfig:
        domain = self.domain if isinstance(self.domain, Mapping) else load_domain(self.domain)
        return load_config(domain, seed=self.seed)

    def _task(self, spec: ActionSpec) -> Task:
        if self.task is None:
            return spec.tasks[0]
        for task in spec.tasks:
            if task.name == self.task:
                return task
        raise NotFoundError(f"{spec.name} has no task {self.task!r}; tasks: {', '.join(t.name for t in spec.tasks)}")

    def fit(self, frame: pd.DataFrame, y: None = None) -> "ActionPolicy":
        config = self._config()
        spec = config.action(self.action)
        task = self._task(spec)
        pipeline = FeaturePipeline(spec, task, self.feature_set, config)
        with limited_threads(config.threads):
            X = pipeline.fit_transform(frame)
            Y = pipeline.target_values(frame)
            estimator = make_model(self.model, 1 if Y.ndim == 1 else Y.shape[1], config.seed, config.n_jobs)
            estimator, _ = fit_predict(estimator, X, Y, X[:1])
        return self._set_fitted(pipeline, estimator, pipeline.targets(frame))

    def _set_fitted(self, pipeline: FeaturePipeline, estimator: Any, targets: list[str]) -> "ActionPolicy":
        self.pipeline_ = pipeline
        self.estimator_ = estimator
        self.targets_ = targets
        return self

    @property
    def input_columns_(self) -> list[str]:
        """The columns `predict` reads: the fitted feature set's state columns (agent_view's s_ / ord_ / unum_ and
        belief's b_ columns, all from the agent's own sense_body and world model), and nothing else."""
        return list(self.pipeline_.columns_)

    def predict(self, frame: pd.DataFrame) -> pd.DataFrame:
        """The action's parameters for each row of `frame`, from `input_columns_` only.

        Every input is something an agent has when it decides: its own state and what the server sent it. A
        policy whose inputs an agent cannot have is refused: one fitted with `oracle` (the omniscient oracle_
        columns) or with a Perfect goal feature (the true fast-forward or cluster label, known only afterwards).
        Missing input columns are named in the error; extra columns (targets, labels) are ignored.
        """
        fs = self.pipeline_.fs
        if fs.oracle or fs.ff == "perfect" or fs.cluster == "perfect":
            raise ValueError(f"feature set {fs.name!r} reads columns no agent has at run time "
                             "(oracle_ columns or a Perfect goal label); it is a comparison, not a policy")
        missing = [c for c in self.input_columns_ if c not in frame.columns]
        if missing:
            raise ValueError(f"predict needs the input columns {', '.join(missing[:8])}"
                             f"{' and more' if len(missing) > 8 else ''} ({len(missing)} missing)")
        with limited_threads(self.pipeline_.config.threads):
            X = self.pipeline_.transform(frame)
            predicted = np.asarray(self.estimator_.predict(X)).reshape(len(frame), -1)
        return pd.DataFrame(predicted, columns=self.targets_, index=frame.index)

    def score(self, frame: pd.DataFrame, y: None = None) -> float:
        """How well the policy predicts the frame's own parameters: R^2 averaged over the targets for a
        regression task, accuracy for a classification task (scikit-learn's regressor / classifier `score`)."""
        truth = self.pipeline_.target_values(frame)
        predicted = self.predict(frame).to_numpy()
        if self.pipeline_.task.kind == "classification":
            return float(accuracy_score(truth, predicted.reshape(-1).astype(str)))
        return float(r2_score(truth.reshape(len(frame), -1), predicted.reshape(len(frame), -1)))

    def save(self, path: str | Path) -> Path:
        """Pickle the fitted policy (pipeline, goal classifiers, estimator) to one file."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as handle:
            pickle.dump(self, handle, protocol=pickle.HIGHEST_PROTOCOL)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "ActionPolicy":
        """Read a policy written by `save` (pickle: load only files you trust)."""
        with Path(path).open("rb") as handle:
            policy = pickle.load(handle)
        if not isinstance(policy, cls):
            raise InputError(f"{path} does not hold an ActionPolicy")
        return policy
