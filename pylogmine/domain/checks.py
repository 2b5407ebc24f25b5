"""The checks of each section of a domain file, and the SQL fragments they compile.

Each check raises a DomainError of one line that names the file and the entry. Names that become columns or
strings in the views must be lower-case identifiers; expressions go through the sandbox
(pylogmine.domain.expressions) over the columns listed beside the view that evaluates them
(pylogmine.domain.columns); numbers that go straight into SQL must be finite numbers.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from ..errors import DomainError
from .columns import columns_for
from .expressions import NAME, compile_expression
from .model import Belief, Compiled, GoalRule, Landmark, ReadOnly
from .sql import Sql

BELIEF_TYPES = ("float", "bool", "angle")

#: The datasets' identity columns, in order (the column contract in sql/datasets/{action}_dataset.sql).
DATASET_IDENTITY_COLUMNS = (
    "log_id", "cycle", "stopped", "side", "unum", "team", "is_goalie",
    "line_no", "cmd_index", "exec_cycle", "exec_stopped",
)
#: What an angle parameter <p> adds to a dataset besides <p> itself.
ANGLE_TARGET_SUFFIXES = ("mirror", "sign", "sin", "cos")
ACTION_PARAM_COLUMNS = ("p1", "p2", "arg")
#: The keys an [actions.<name>] table, one of its params and its learning table may have.
ACTION_KEYS = frozenset({"description", "params", "learning"})
PARAM_KEYS = frozenset({"name", "meaning", "column", "min", "max", "angle", "default", "flag", "scale"})
LEARNING_KEYS = frozenset({"goal_view", "tasks", "discretisations", "sample", "same_cycle_as", "stored"})
TASK_KINDS = ("regression", "classification")

_FLAG = re.compile(r"^[A-Za-z0-9_]+$")

#: rcssserver's MAX_PLAYER: the most players one side fields, goalie included. agent_view.max_unum sets how many
#: slots per side the agent views have (their SQL grows with it: 3000 rendered 7 MB in a minute), so it is bounded.
MAX_PLAYERS_PER_SIDE = 11
#: perception.see.doubling_levels: the send counter's scan handles 2^levels steps per player, one window pass and
#: two CTEs per two levels. 24 covers 2^24 ticks of 37.5 ms (a week of play); a match has fewer than 2^15.
MAX_DOUBLING_LEVELS = 24
#: the send counter's values are 3-bit digits (0..7), so an interval (steps or ticks per visual) is at most 8
MAX_SEND_INTERVAL = 8
#: see_event composes a step's counter calls as up to 3 nested ticks (a step of the 300 ms loop holds 2 or 3)
MAX_TICKS_PER_STEP = 3


def is_number(value: Any) -> bool:
    """A finite int or float (not a bool): what may go into SQL as a plain number."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _integer(value: Any, where: str, low: int, high: int | None = None, why: str = "") -> int:
    """An integer setting within [low, high] (no upper bound: None); `why` says where the bound comes from."""
    if not isinstance(value, int) or isinstance(value, bool) or value < low or (high is not None and value > high):
        allowed = f"an integer from {low} to {high}" if high is not None else f"an integer of at least {low}"
        raise DomainError(f"{where}: {allowed}{f' ({why})' if why else ''}, got {value!r}")
    return value


def _name(value: Any, where: str, what: str = "names are lower-case identifiers") -> str:
    if not isinstance(value, str) or not NAME.match(value):
        raise DomainError(f"{where}: {what}, got {value!r}")
    return value


def _named(entries: Any, key: str, where: str, what: str) -> Iterator[tuple[str, dict[str, Any], str]]:
    """Each entry of an array of tables with its error prefix and its name (`key`), which must be a lower-case
    identifier used once."""
    seen: set[str] = set()
    for i, entry in enumerate(entries):
        name = entry.get(key) if isinstance(entry, dict) else None
        at = f"{where}[{i}] {name!r}"
        _name(name, at, f"every {what} needs a lower-case identifier as {key}")
        if name in seen:
            raise DomainError(f"{at}: the {key} is used twice")
        seen.add(name)
        yield at, entry, name


def landmark_columns(domain: Mapping[str, Any]) -> list[str]:
    """The columns landmarks add to the belief context: every scalar, and <point>_x / <point>_y for every point."""
    landmarks = domain.get("landmarks", {})
    names = [k for k, v in landmarks.items() if k != "points" and not isinstance(v, dict)]
    for point in landmarks.get("points", {}):
        names += [f"{point}_x", f"{point}_y"]
    return names


def check_numbers(domain: Mapping[str, Any], path: Path) -> None:
    """Perception limits are numbers that go straight into SQL: check them here so a typo is not injected."""
    perception = domain.get("perception", {})
    for key, value in perception.items():
        if isinstance(value, (dict, list)):
            continue
        if not isinstance(value, bool) and not is_number(value):
            raise DomainError(f"{path}: perception.{key} must be a number or boolean, got {value!r}")
    for key in ("pitch_half_length", "open_for_pass_distance"):  # these go into SQL as plain numbers
        value = domain.get("landmarks", {}).get(key)
        if not is_number(value):
            raise DomainError(f"{path}: landmarks.{key} must be a number, got {value!r}")
    for mode, widths in perception.get("view_width", {}).items():
        if not NAME.match(str(mode)):
            raise DomainError(f"{path}: perception.view_width.{mode!r}: mode names are lower-case identifiers")
        for name, width in widths.items():
            if not NAME.match(str(name)):
                raise DomainError(f"{path}: perception.view_width.{mode}.{name!r}: width names are lower-case identifiers")
            if not is_number(width) or not 0 < width <= 360:
                raise DomainError(f"{path}: perception.view_width.{mode}.{name} must be degrees in (0, 360]")
    check_see(perception.get("see", {}), path)
    for i, fade in enumerate(perception.get("identity_fade", [])):
        for key in ("min_protocol", "unum_far", "unum_too_far", "team_far", "team_too_far"):
            if not is_number(fade.get(key)):
                raise DomainError(f"{path}: perception.identity_fade[{i}].{key} must be a number")
        if fade["unum_too_far"] <= fade["unum_far"] or fade["team_too_far"] <= fade["team_far"]:
            raise DomainError(f"{path}: perception.identity_fade[{i}]: a too_far distance must exceed its far one")
        if not isinstance(fade.get("team_always_known", False), bool):
            raise DomainError(f"{path}: perception.identity_fade[{i}].team_always_known must be true or false")


def check_see(see: Mapping[str, Any], path: Path) -> None:
    """[perception.see]: the numbers sql/perception/see_event.sql unrolls into its SQL or packs into 3-bit digits."""
    where = f"{path}: perception.see"
    if "doubling_levels" in see:
        _integer(see["doubling_levels"], f"{where}.doubling_levels", 1, MAX_DOUBLING_LEVELS,
                 f"2^{MAX_DOUBLING_LEVELS} steps per player is a week of play; each level is one more pass")
    if "synch_min_protocol" in see:
        _integer(see["synch_min_protocol"], f"{where}.synch_min_protocol", 0)
    for key in ("synch_interval", "async_interval"):
        intervals = see.get(key, {})
        if not isinstance(intervals, Mapping):
            raise DomainError(f"{where}.{key}: a table of view width = steps per visual")
        for name, n in intervals.items():
            _name(name, f"{where}.{key}.{name!r}", "width names are lower-case identifiers")
            _integer(n, f"{where}.{key}.{name}", 1, MAX_SEND_INTERVAL, "the send counter holds 0 to 7")
    ticks = see.get("async_ticks", [3, 2, 3])
    if not isinstance(ticks, list) or len(ticks) != 3:
        raise DomainError(f"{where}.async_ticks: three numbers of ticks, one per step of the 300 ms loop")
    for i, n in enumerate(ticks):
        _integer(n, f"{where}.async_ticks[{i}]", 1, MAX_TICKS_PER_STEP)


def compile_world(domain: Mapping[str, Any], path: Path) -> Compiled:
    """Check [landmarks], [[beliefs]], [agent_view] and [actions]; return their SQL (`domain.compiled`)."""
    server_params = columns_for("landmarks")
    landmarks: list[Landmark] = []
    for key, value in domain.get("landmarks", {}).items():
        if key == "points":
            continue
        where = f"{path}: landmarks.{key}"
        _name(key, where)
        landmarks.append(Landmark(key, compile_expression(value, server_params, where)))
    for point, coords in domain.get("landmarks", {}).get("points", {}).items():
        where = f"{path}: landmarks.points.{point}"
        _name(point, where)
        if not isinstance(coords, list) or len(coords) != 2:
            raise DomainError(f"{where}: a point is [x, y]")
        for axis, value in zip("xy", coords):
            landmarks.append(Landmark(f"{point}_{axis}", compile_expression(value, server_params, f"{where}[{axis}]")))

    belief_columns = set(columns_for("beliefs")) | {lm.name for lm in landmarks}
    beliefs: list[Belief] = []
    for where, entry, name in _named(domain.get("beliefs", []), "name", f"{path}: beliefs", "belief"):
        kind = entry.get("type")
        if kind not in BELIEF_TYPES:
            raise DomainError(f"{where}: type must be one of {', '.join(BELIEF_TYPES)}, got {kind!r}")
        description = entry.get("description")
        if not isinstance(description, str) or not description.strip():
            raise DomainError(f"{where}: a description is required")
        beliefs.append(Belief(name, kind, description,
                              compile_expression(entry.get("expr"), belief_columns, where, compared=kind == "bool")))

    agent_view = domain.get("agent_view", {})
    perception_columns = columns_for("agent_view")
    perceived = compile_expression(
        agent_view.get("perceived", "visible"), perception_columns, f"{path}: agent_view.perceived"
    )
    # each slot feature is a column of every slot (~64 columns with 11 a side): names and columns are used once,
    # so their number is bounded by the perception columns
    read: dict[str, int] = {}
    for where, feature, name in _named(agent_view.get("slot_features", []), "name",
                                       f"{path}: agent_view.slot_features", "slot feature"):
        column = feature.get("column")
        if column not in perception_columns:
            raise DomainError(f"{where}: column {column!r} is not a perception column")
        if column in read:
            raise DomainError(f"{where}: column {column!r} is already slot_features[{read[column]}]")
        read[column] = len(read)
        if not isinstance(feature.get("angle", False), bool):
            raise DomainError(f"{where}: angle must be true or false")
    for order in agent_view.get("orders", []):
        if order not in ("recency", "unum", "distance"):
            raise DomainError(f"{path}: agent_view.orders: {order!r} is not 'recency', 'unum' or 'distance'")
    _integer(agent_view.get("max_unum", MAX_PLAYERS_PER_SIDE), f"{path}: agent_view.max_unum", 1,
             MAX_PLAYERS_PER_SIDE, f"the most players of one side in soccer simulation is {MAX_PLAYERS_PER_SIDE}")

    check_actions(domain, path)
    targets: dict[str, Sql] = {}
    for action, spec in domain.get("actions", {}).items():
        if "learning" not in spec:
            continue
        columns = list(DATASET_IDENTITY_COLUMNS)
        for param in spec.get("params", []):
            columns.append(param["name"])
            if param.get("angle"):
                columns += [f"{param['name']}_{suffix}" for suffix in ANGLE_TARGET_SUFFIXES]
        targets[action] = Sql(", ".join(columns))
    return Compiled(tuple(landmarks), tuple(beliefs), perceived, ReadOnly(targets))


#: The keys of [learning] (the flow's settings; learn/config.py gives them types).
LEARNING_SETTINGS = frozenset({
    "seed", "test_size", "cv_folds", "min_rows", "fast_models", "fast_classifiers", "goal_classifier",
    "cluster_classifier", "goal_classifier_candidates", "sweep_time_budget", "feature_sets", "workers",
})


def check_layout(domain: Mapping[str, Any], path: Path) -> None:
    """Refuse the old places of an action's description (a file written for them would otherwise lose them
    silently) and keys [learning] does not know."""
    if "actions" in domain.get("learning", {}):
        raise DomainError(f"{path}: learning.actions: an action's learning table is now [actions.<name>.learning]")
    if "actions" in domain.get("symbols", {}):
        raise DomainError(f"{path}: symbols.actions: a symbol's parameters are now the params of [actions.<name>] "
                          f"that name a scale")
    unknown = sorted(set(domain.get("learning", {})) - LEARNING_SETTINGS)
    if unknown:
        raise DomainError(f"{path}: learning.{unknown[0]}: unknown key; [learning] has "
                          f"{', '.join(sorted(LEARNING_SETTINGS))}")
    check_learning_numbers(domain.get("learning", {}), path)


#: the largest seed: numpy and scikit-learn seeds are 32-bit (the --seed option's bound too)
MAX_SEED = 2**32 - 1
#: cross-fitting folds: each fold fits every goal classifier once more
MAX_CV_FOLDS = 20


def check_learning_numbers(learning: Mapping[str, Any], path: Path) -> None:
    """The numbers of [learning] within the range each means something in (a test_size of 2, a seed of -1 or
    a million folds would otherwise fail inside scikit-learn, or run for ever, well after the command started)."""
    where = f"{path}: learning"
    if "seed" in learning:
        _integer(learning["seed"], f"{where}.seed", 0, MAX_SEED, "numpy and scikit-learn seeds are 32-bit")
    if "cv_folds" in learning:
        _integer(learning["cv_folds"], f"{where}.cv_folds", 2, MAX_CV_FOLDS)
    if "min_rows" in learning:
        _integer(learning["min_rows"], f"{where}.min_rows", 2, None, "a train and a test row at least")
    if "workers" in learning:
        _integer(learning["workers"], f"{where}.workers", 0, None, "0 fits in the learning process")
    size = learning.get("test_size", 0.25)
    if not is_number(size) or not 0 < size < 1:
        raise DomainError(f"{where}.test_size: the share of rows held out, a number between 0 and 1, got {size!r}")
    budget = learning.get("sweep_time_budget", 1)
    if not is_number(budget) or budget <= 0:
        raise DomainError(f"{where}.sweep_time_budget: seconds per fit, a positive number, got {budget!r}")


def check_actions(domain: Mapping[str, Any], path: Path) -> None:
    """Check every [actions.<name>] table: its keys, parameters and learning table."""
    actions = domain.get("actions", {})
    if not isinstance(actions, dict):
        raise DomainError(f"{path}: actions: one [actions.<name>] table per action")
    for action, spec in actions.items():
        where = f"{path}: actions.{action}"
        _name(action, where, "action names are lower-case identifiers")
        if not isinstance(spec, dict):
            raise DomainError(f"{where}: one table per action")
        unknown = sorted(set(spec) - ACTION_KEYS)
        if unknown:
            raise DomainError(f"{where}: unknown key {unknown[0]!r}; an action has {', '.join(sorted(ACTION_KEYS))}")
        params = spec.get("params", [])
        if not isinstance(params, list):
            raise DomainError(f"{where}.params: a list of parameters")
        names: set[str] = set()
        for j, param in enumerate(params):
            _check_param(param, f"{where}.params[{j}]")
            if param["name"] in names:
                raise DomainError(f"{where}.params[{j}]: parameter {param['name']} is named twice")
            names.add(param["name"])
        if "learning" in spec:
            _check_learning(spec["learning"], names, actions, f"{where}.learning")


def _check_param(param: Any, where: str) -> None:
    if not isinstance(param, dict):
        raise DomainError(f"{where}: a parameter is a table {{ name = ..., column = ..., ... }}")
    unknown = sorted(set(param) - PARAM_KEYS)
    if unknown:
        raise DomainError(f"{where}: unknown key {unknown[0]!r}; a parameter has {', '.join(sorted(PARAM_KEYS))}")
    if param.get("name") not in ("p1", "p2"):
        raise DomainError(f"{where}: parameters are named p1 or p2 (the datasets' column contract)")
    if param.get("column") not in ACTION_PARAM_COLUMNS:
        raise DomainError(f"{where}: column must be one of {', '.join(ACTION_PARAM_COLUMNS)}")
    for bound in ("min", "max"):
        if not is_number(param.get(bound)):
            raise DomainError(f"{where}: {bound} must be a number")
    default = param.get("default")
    if default is not None and not is_number(default):
        raise DomainError(f"{where}: default must be a number, got {default!r}")
    if not isinstance(param.get("angle", False), bool):
        raise DomainError(f"{where}: angle must be true or false")
    if param.get("column") == "arg" and not isinstance(param.get("flag"), list):
        raise DomainError(f"{where}: a parameter read from arg needs flag = [values meaning 1]")
    for flag in param.get("flag", []):
        if not isinstance(flag, str) or not _FLAG.match(flag):
            raise DomainError(f"{where}: flag values are plain words, got {flag!r}")
    if "scale" in param:
        _name(param["scale"], f"{where}.scale", "a scale of [taxonomy.scales]")
        if param["column"] == "arg":
            raise DomainError(f"{where}: a symbol's parameter is read from p1 or p2, not arg")
    for key in ("meaning",):
        if key in param and not isinstance(param[key], str):
            raise DomainError(f"{where}.{key}: a string")


def _check_learning(learning: Any, params: set[str], actions: Mapping[str, Any], where: str) -> None:
    if not isinstance(learning, dict):
        raise DomainError(f"{where}: a table")
    unknown = sorted(set(learning) - LEARNING_KEYS)
    if unknown:
        raise DomainError(f"{where}: unknown key {unknown[0]!r}; a learning table has "
                          f"{', '.join(sorted(LEARNING_KEYS))} (the dataset is the view <action>_dataset)")
    if "goal_view" in learning:
        _name(learning["goal_view"], f"{where}.goal_view", "the name of a view")
    same = learning.get("same_cycle_as")
    if same is not None and (not isinstance(same, str) or "learning" not in actions.get(same, {})):
        raise DomainError(f"{where}.same_cycle_as: {same!r} is not a learned action")
    if not isinstance(learning.get("stored", False), bool):
        raise DomainError(f"{where}.stored: true or false, got {learning['stored']!r}")
    sample = learning.get("sample")
    if sample is not None and (not isinstance(sample, int) or isinstance(sample, bool) or sample < 1):
        raise DomainError(f"{where}.sample: a positive integer, got {sample!r}")
    tasks = learning.get("tasks", [{"targets": ["p1"]}])
    if not isinstance(tasks, list) or not tasks:
        raise DomainError(f"{where}.tasks: a list of tasks")
    for k, task in enumerate(tasks):
        twhere = f"{where}.tasks[{k}]"
        targets = task.get("targets") if isinstance(task, dict) else None
        if not isinstance(targets, list) or not targets or any(t not in params for t in targets):
            raise DomainError(f"{twhere}: targets must name parameters of the action ({', '.join(sorted(params))})")
        if task.get("kind", "regression") not in TASK_KINDS:
            raise DomainError(f"{twhere}: kind must be one of {', '.join(TASK_KINDS)}")
        if "name" in task and not isinstance(task["name"], str):
            raise DomainError(f"{twhere}.name: a string")
    for k, steps in enumerate(learning.get("discretisations", [])):
        if not isinstance(steps, list) or not all(is_number(s) and s > 0 for s in steps):
            raise DomainError(f"{where}.discretisations[{k}]: a list of positive numbers")


def compile_goals(domain: Mapping[str, Any], path: Path) -> dict[str, tuple[GoalRule, ...]]:
    """Check the fast-forward rules of [goals] (sql/goals) and return their SQL, per kind, in rank order.

    A rule's `when` goes into a CASE of kick_outcome / tackle_outcome, so it gets the same check as a belief; labels
    and play-mode names are put into the SQL as string literals, so they must be plain lower-case names.
    """
    goals = domain["goals"]
    for key in ("default_ball_decay", "default_goal_width", "shot_wide_margin", "failed_pass_min_distance"):
        value = goals.get(key)
        if not is_number(value) or value < 0:
            raise DomainError(f"{path}: goals.{key} must be a non-negative number, got {value!r}")
    if not 0 < goals["default_ball_decay"] < 1:
        raise DomainError(f"{path}: goals.default_ball_decay must be in (0, 1)")
    names = {"offence_modes": goals.get("offence_modes", [])}
    names.update({f"summary.{k}": v for k, v in goals.get("summary", {}).items()})
    for key, values in names.items():
        if not isinstance(values, list) or not all(isinstance(v, str) and NAME.match(v) for v in values):
            raise DomainError(f"{path}: goals.{key} must be a list of lower-case names, got {values!r}")
    compiled: dict[str, tuple[GoalRule, ...]] = {}
    for kind in ("kick", "tackle"):
        columns = columns_for(f"goals.{kind}")
        _name(goals.get(f"{kind}_fallback"), f"{path}: goals.{kind}_fallback", "a lower-case name")
        rules: list[GoalRule] = []
        for where, rule, label in _named(goals.get(kind, []), "label", f"{path}: goals.{kind}", "rule"):
            rules.append(GoalRule(label, compile_expression(rule.get("when"), columns, where)))
        compiled[kind] = tuple(rules)
    return compiled


# -- [clustering]: estimator parameters ---------------------------------------------------------------------------

_INT, _FLOAT, _BOOL = (int,), (int, float), (bool,)
_METRICS = ("euclidean", "manhattan", "l1", "l2", "cosine", "chebyshev", "minkowski")
_TREES = ("auto", "ball_tree", "kd_tree", "brute")

#: The estimator parameters a domain file may set, per clustering algorithm: name -> the Python types it may have,
#: or the strings it may be. Anything else (a cache folder such as Ward's or HDBSCAN's `memory`, `n_jobs`, a
#: callable's name) is refused: the file decides what is clustered, not where a library writes or how many
#: processes it starts.
ESTIMATOR_PARAMS: dict[str, dict[str, tuple[type, ...] | tuple[str, ...]]] = {
    "MiniBatchKMeans": {"n_clusters": _INT, "batch_size": _INT, "max_iter": _INT, "max_no_improvement": _INT,
                        "init_size": _INT, "tol": _FLOAT, "reassignment_ratio": _FLOAT,
                        "init": ("k-means++", "random")},
    "AffinityPropagation": {"damping": _FLOAT, "max_iter": _INT, "convergence_iter": _INT, "preference": _FLOAT},
    "MeanShift": {"bandwidth": _FLOAT, "bin_seeding": _BOOL, "min_bin_freq": _INT, "cluster_all": _BOOL,
                  "max_iter": _INT},
    "Ward": {"n_clusters": _INT, "distance_threshold": _FLOAT},
    "AgglomerativeClustering": {"n_clusters": _INT, "distance_threshold": _FLOAT,
                                "linkage": ("ward", "complete", "average", "single"), "metric": _METRICS},
    "DBSCAN": {"eps": _FLOAT, "min_samples": _INT, "leaf_size": _INT, "p": _FLOAT, "algorithm": _TREES,
               "metric": _METRICS},
    "HDBSCAN": {"min_cluster_size": _INT, "min_samples": _INT, "leaf_size": _INT, "alpha": _FLOAT,
                "cluster_selection_epsilon": _FLOAT, "cluster_selection_method": ("eom", "leaf"),
                "algorithm": ("best", "generic", "prims_kdtree", "prims_balltree", "boruvka_kdtree",
                              "boruvka_balltree"),
                "metric": _METRICS},
    "OPTICS": {"min_samples": _FLOAT, "min_cluster_size": _FLOAT, "max_eps": _FLOAT, "xi": _FLOAT, "eps": _FLOAT,
               "leaf_size": _INT, "cluster_method": ("xi", "dbscan"), "algorithm": _TREES, "metric": _METRICS},
    "Birch": {"n_clusters": _INT, "threshold": _FLOAT, "branching_factor": _INT},
    "GaussianMixture": {"n_components": _INT, "max_iter": _INT, "n_init": _INT, "tol": _FLOAT, "reg_covar": _FLOAT,
                        "covariance_type": ("full", "tied", "diag", "spherical"),
                        "init_params": ("kmeans", "k-means++", "random", "random_from_data")},
}


def _allowed(value: Any, allowed: tuple[type, ...] | tuple[str, ...]) -> bool:
    if all(isinstance(a, str) for a in allowed):
        return isinstance(value, str) and value in allowed
    if isinstance(value, bool):
        return bool in allowed
    return isinstance(value, allowed) and (not isinstance(value, float) or math.isfinite(value))  # type: ignore[arg-type]


def _kind(allowed: tuple[type, ...] | tuple[str, ...]) -> str:
    if all(isinstance(a, str) for a in allowed):
        return "one of " + ", ".join(map(str, allowed))
    return {_INT: "an integer", _FLOAT: "a number", _BOOL: "true or false"}[allowed]  # type: ignore[index]


def check_clustering(domain: Mapping[str, Any], path: Path) -> None:
    """Check [clustering]: the chosen algorithm, the sample size and every estimator parameter (allow list)."""
    clustering = domain.get("clustering", {})
    chosen = clustering.get("chosen", "GaussianMixture")
    if chosen not in ESTIMATOR_PARAMS:
        raise DomainError(f"{path}: clustering.chosen: {chosen!r} is not one of {', '.join(ESTIMATOR_PARAMS)}")
    rows = clustering.get("max_fit_rows", 1000)
    if not isinstance(rows, int) or isinstance(rows, bool) or rows < 2:
        raise DomainError(f"{path}: clustering.max_fit_rows: an integer of at least 2, got {rows!r}")
    for algorithm, params in clustering.get("params", {}).items():
        where = f"{path}: clustering.params.{algorithm}"
        if algorithm not in ESTIMATOR_PARAMS:
            raise DomainError(f"{where}: not one of {', '.join(ESTIMATOR_PARAMS)}")
        allowed = ESTIMATOR_PARAMS[algorithm]
        for key, value in params.items():
            if key not in allowed:
                raise DomainError(f"{where}.{key}: not a parameter the domain file may set; "
                                  f"allowed: {', '.join(sorted(allowed))}")
            if not _allowed(value, allowed[key]):
                raise DomainError(f"{where}.{key}: must be {_kind(allowed[key])}, got {value!r}")
