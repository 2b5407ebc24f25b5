"""The learning flow's settings, read from the domain file's `[learning]`, `[clustering]` and
`[actions.<name>.learning]` tables.

The thesis asks the domain expert which actions to learn, which of their parameters are targets, which goal view
labels them and how the parameter space is discretised; that is data, so it lives in the domain file (checked by
pylogmine.domain) and this module only gives it types (and Appendix B's values where the file says nothing).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from ..errors import DomainError, NotFoundError

# Appendix B of the thesis: the clustering algorithms and the parameters it reports. A domain file's
# [clustering.params.<name>] replaces an entry key by key.
APPENDIX_B: dict[str, dict[str, Any]] = {
    "MiniBatchKMeans": {"n_clusters": 4},
    "AffinityPropagation": {},
    "MeanShift": {"bin_seeding": True},  # Appendix B gives none; seeding from every point is O(n^2) per step
    "Ward": {"n_clusters": 4},
    "AgglomerativeClustering": {"n_clusters": 4, "linkage": "average"},
    "DBSCAN": {"eps": 4.5, "min_samples": 512, "algorithm": "ball_tree", "leaf_size": 60},
    "HDBSCAN": {"min_samples": 512, "algorithm": "boruvka_balltree", "leaf_size": 60, "alpha": 4.5},
    "OPTICS": {"min_samples": 512, "min_cluster_size": 0.1},
    "Birch": {"n_clusters": 3},
    "GaussianMixture": {"n_components": 5},
}

FAST_MODELS = ("HistGradientBoostingRegressor", "ExtraTreesRegressor", "RandomForestRegressor")
FAST_CLASSIFIERS = ("HistGradientBoostingClassifier", "ExtraTreesClassifier", "RandomForestClassifier")
FIG_6_1 = ("S", "S+order", "S+B", "S+order+B", "S+B+mirror", "S+B+FF-Perfect", "S+B+FF-AUTO",
           "S+B+Cluster-Perfect", "S+B+Cluster-AUTO")


@dataclass(frozen=True)
class Task:
    """One learning problem of an action: kick learns P1 and P2 jointly, tackle P1 and P2 apart."""

    name: str
    targets: tuple[str, ...]
    kind: str  # "regression" or "classification"


@dataclass(frozen=True)
class ActionSpec:
    """What the domain expert says about one action's dataset."""

    name: str
    dataset: str
    tasks: tuple[Task, ...]
    goal_view: str | None = None
    sample: int | None = None
    same_cycle_as: str | None = None
    discretisations: tuple[tuple[float, ...], ...] = ()

    @property
    def parameters(self) -> tuple[str, ...]:
        """Every target parameter of the action, in task order (the clustering space)."""
        seen: dict[str, None] = {}
        for task in self.tasks:
            if task.kind == "regression":
                seen.update(dict.fromkeys(task.targets))
        return tuple(seen)


@dataclass(frozen=True)
class LearnConfig:
    """The flow's settings: split, folds, model lists, goal classifiers, clustering parameters."""

    actions: dict[str, ActionSpec]
    seed: int = 0
    test_size: float = 0.25
    cv_folds: int = 3
    min_rows: int = 40
    fast_models: tuple[str, ...] = FAST_MODELS
    fast_classifiers: tuple[str, ...] = FAST_CLASSIFIERS
    goal_classifier: str = "RandomForestClassifier"
    cluster_classifier: str = "HistGradientBoostingClassifier"
    goal_classifier_candidates: tuple[str, ...] = ()
    sweep_time_budget: float | None = 120.0
    feature_sets: tuple[str, ...] = FIG_6_1
    clustering_params: dict[str, dict[str, Any]] = field(default_factory=lambda: dict(APPENDIX_B))
    chosen_clustering: str = "GaussianMixture"
    max_fit_rows: int = 1000
    n_jobs: int = -1  # threads inside one fit when the flow fits in this process (workers = 0)
    threads: int = 1
    workers: int | None = None  # processes fitting side by side (pylogmine.learn.pool); None: one per core

    def action(self, name: str) -> ActionSpec:
        if name not in self.actions:
            raise NotFoundError(f"no action {name!r} learned in the domain; "
                                f"known: {', '.join(self.actions)}")
        return self.actions[name]


def _task(entry: dict[str, Any]) -> Task:
    kind = entry.get("kind", "regression")
    if kind not in ("regression", "classification"):
        raise DomainError(f"[actions.*.learning] task {entry!r}: kind must be regression or classification")
    return Task(str(entry.get("name") or "+".join(entry["targets"])), tuple(entry["targets"]), kind)


def load_config(domain: Mapping[str, Any], **overrides: Any) -> LearnConfig:
    """Build the flow's settings from a loaded domain file; keyword overrides win (CLI flags, tests)."""
    learning = dict(domain.get("learning", {}))
    clustering = dict(domain.get("clustering", {}))
    actions: dict[str, ActionSpec] = {}
    for name, spec in domain.get("actions", {}).items():
        if "learning" not in spec:
            continue
        entry = spec["learning"]
        actions[name] = ActionSpec(
            name=name,
            dataset=f"{name}_dataset",  # the blueprint sql/datasets/{action}_dataset.sql
            tasks=tuple(_task(t) for t in entry.get("tasks", [{"targets": ["p1"]}])),
            goal_view=entry.get("goal_view"),
            sample=entry.get("sample"),
            same_cycle_as=entry.get("same_cycle_as"),
            discretisations=tuple(tuple(float(s) for s in d) for d in entry.get("discretisations", [])),
        )
    params = {name: dict(values) for name, values in APPENDIX_B.items()}
    for name, values in clustering.get("params", {}).items():
        if name not in params:
            raise DomainError(f"[clustering.params.{name}] is not one of "
                             f"{', '.join(APPENDIX_B)}")
        params[name].update(values)
    settings: dict[str, Any] = {
        "actions": actions,
        "clustering_params": params,
        "chosen_clustering": clustering.get("chosen", "GaussianMixture"),
        "max_fit_rows": int(clustering.get("max_fit_rows", 1000)),
    }
    for key in ("seed", "test_size", "cv_folds", "min_rows", "goal_classifier", "cluster_classifier",
                "sweep_time_budget", "workers"):
        if key in learning:
            settings[key] = learning[key]
    for key in ("fast_models", "fast_classifiers", "goal_classifier_candidates", "feature_sets"):
        if key in learning:
            settings[key] = tuple(learning[key])
    settings.update({k: v for k, v in overrides.items() if v is not None})
    if settings["chosen_clustering"] not in params:
        raise DomainError(f"[clustering] chosen = {settings['chosen_clustering']!r} is not one of {', '.join(params)}")
    return LearnConfig(**settings)
