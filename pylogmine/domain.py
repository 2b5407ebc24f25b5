"""The domain file: what the thesis asks a domain expert for, as data (pylogmine/domains/<name>.toml).

Templates in sql/ read it; users edit it without touching code. Because a domain file is user input that ends up
inside SQL run against the user's database, every expression in it is parsed with sqlglot and accepted only when it is
a plain scalar expression over the columns the consuming view provides and a short list of arithmetic, trigonometric
and conditional functions. Statements, subqueries, table functions, file readers (read_csv, read_parquet, ...), COPY,
ATTACH, PRAGMA, SET and unknown functions are refused with a DomainError naming the file and the entry, before any
view is rendered.

Three helpers keep predicates readable and are expanded into plain SQL here (so the rendered views transpile to any
dialect sqlglot writes): dist(x1, y1, x2, y2), angle_to(x1, y1, x2, y2, ref) and wrap180(a).
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import sqlglot
from sqlglot import exp

from .errors import DomainError
from .resources import domains_dir

DEFAULT_DOMAIN = "robocup"


def domain_path(domain: str | Path | None = None) -> Path:
    if domain is None:
        domain = DEFAULT_DOMAIN
    path = Path(domain)
    if path.suffix != ".toml":
        path = domains_dir() / f"{domain}.toml"
    if not path.is_file():
        raise DomainError(f"{path}: no such domain file")
    return path


# -- the expression language ---------------------------------------------------------------------------------------

#: Functions an expression may call (sqlglot's SQL names, lower case). All are scalar and side-effect free.
ALLOWED_FUNCTIONS: frozenset[str] = frozenset(
    {
        "abs", "sqrt", "power", "exp", "ln", "log", "sin", "cos", "tan", "asin", "acos", "atan", "atan2",
        "degrees", "radians", "round_even", "round", "floor", "ceil", "sign", "greatest", "least", "coalesce",
        "nullif", "case", "if", "cast", "trycast", "is_nan", "mod",
    }
)

#: Expression nodes that are not function calls but may appear: literals, columns, operators, comparisons.
_ALLOWED_NODES: tuple[type[exp.Expression], ...] = (
    exp.Column, exp.Identifier, exp.Literal, exp.Boolean, exp.Null, exp.Paren, exp.Neg, exp.Not,
    exp.And, exp.Or, exp.Xor, exp.Add, exp.Sub, exp.Mul, exp.Div, exp.IntDiv, exp.Mod,
    exp.EQ, exp.NEQ, exp.GT, exp.GTE, exp.LT, exp.LTE, exp.Between, exp.In, exp.Is, exp.DataType,
    exp.Tuple,
)

#: Helpers expanded into plain SQL: name -> (arity, template over {0}, {1}, ...).
MACROS: dict[str, tuple[int, str]] = {
    "wrap180": (1, "({0}) - 360.0 * floor((({0}) + 180.0) / 360.0)"),
    "dist": (4, "sqrt(power(({2}) - ({0}), 2) + power(({3}) - ({1}), 2))"),
    "angle_to": (
        5,
        "(degrees(atan2(({3}) - ({1}), ({2}) - ({0}))) - ({4}))"
        " - 360.0 * floor(((degrees(atan2(({3}) - ({1}), ({2}) - ({0}))) - ({4})) + 180.0) / 360.0)",
    ),
}

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def _function_name(node: exp.Func) -> str:
    if isinstance(node, exp.Anonymous):
        return str(node.name).lower()
    return node.sql_name().lower()


def _expand_macros(tree: exp.Expression, where: str) -> exp.Expression:
    """Replace helper calls by their plain-SQL definition (innermost first, so helpers nest)."""

    def replace(node: exp.Expression) -> exp.Expression:
        if isinstance(node, exp.Anonymous) and str(node.name).lower() in MACROS:
            name = str(node.name).lower()
            arity, template = MACROS[name]
            args = node.expressions
            if len(args) != arity:
                raise DomainError(f"{where}: {name}() takes {arity} arguments, got {len(args)}")
            sql = template.format(*(a.sql(dialect="duckdb") for a in args))
            return sqlglot.parse_one(sql, read="duckdb")
        return node

    return tree.transform(replace)


def compile_expression(expression: Any, columns: Iterable[str], where: str) -> str:
    """Check one domain expression and return it as DuckDB SQL with the helpers expanded.

    `columns` are the names the consuming view provides; `where` names the file and entry for the error message.
    Numbers pass through as literals, so a landmark may be written as 52.5 or as "goal_width / 2".
    """
    if isinstance(expression, bool):
        return "true" if expression else "false"
    if isinstance(expression, (int, float)):
        return repr(float(expression))
    if not isinstance(expression, str) or not expression.strip():
        raise DomainError(f"{where}: expected a SQL expression (a string), got {expression!r}")
    try:
        statements = sqlglot.parse(expression, read="duckdb")
    except sqlglot.errors.SqlglotError as error:
        raise DomainError(f"{where}: does not parse as SQL: {error}") from error
    statements = [s for s in statements if s is not None]
    if len(statements) != 1:
        raise DomainError(f"{where}: must be one scalar expression, found {len(statements)} statements")
    tree = statements[0]
    known = set(columns)
    for node in tree.walk():
        if isinstance(node, (exp.Query, exp.Subquery, exp.Table, exp.From, exp.Join)):
            raise DomainError(f"{where}: subqueries and tables are not allowed ({node.sql()!r})")
        if isinstance(node, exp.Func) and not isinstance(node, _ALLOWED_NODES):
            name = _function_name(node)
            if name in MACROS and isinstance(node, exp.Anonymous):
                continue
            if name not in ALLOWED_FUNCTIONS:
                raise DomainError(
                    f"{where}: function {name}() is not allowed; allowed: "
                    f"{', '.join(sorted(ALLOWED_FUNCTIONS | set(MACROS)))}"
                )
            if isinstance(node, (exp.AggFunc, exp.Window)):
                raise DomainError(f"{where}: aggregate and window functions are not allowed ({name})")
            continue
        if isinstance(node, exp.Window):
            raise DomainError(f"{where}: window functions are not allowed")
        if isinstance(node, exp.Column):
            if node.table:
                raise DomainError(f"{where}: qualified column {node.sql()!r} is not allowed; use plain names")
            if node.name not in known:
                raise DomainError(
                    f"{where}: unknown column {node.name!r}; known: {', '.join(sorted(known))}"
                )
            continue
        if isinstance(node, exp.Star):
            raise DomainError(f"{where}: * is not allowed")
        if not isinstance(node, _ALLOWED_NODES):
            raise DomainError(
                f"{where}: {type(node).__name__} ({node.sql()!r}) is not a plain scalar expression"
            )
    return _expand_macros(tree, where).sql(dialect="duckdb", normalize_functions="lower")


# -- what the views provide ----------------------------------------------------------------------------------------

#: Columns a landmark coordinate may use: match-level server parameters (sql/beliefs/belief_context.sql).
SERVER_PARAM_COLUMNS: dict[str, str] = {
    "goal_width": "goal width of the match (server_param goal_width)",
}

#: Columns sql/perception/perception.sql gives each (observer, show, object) row; agent_view's `perceived` and
#: slot features may use them.
PERCEPTION_COLUMNS: dict[str, str] = {
    "object_kind": "'ball', 'teammate', 'opponent' or 'goal'",
    "object_unum": "uniform number of a player object",
    "x": "object x in the observer's frame",
    "y": "object y in the observer's frame",
    "vx": "object x velocity in the observer's frame",
    "vy": "object y velocity in the observer's frame",
    "distance": "exact distance observer-object",
    "direction": "direction of the object relative to the observer's face, degrees in [-180, 180)",
    "in_cone": "inside half the view width around the face",
    "visible": "in the cone or within visible_distance",
    "p_identity_known": "probability the object's identity (unum for players) is known",
    "p_team_known": "probability the object's team is known",
    "reported_distance": "distance as the server would report it (quantised)",
    "reported_direction": "direction rounded to whole degrees",
    "speed": "object speed",
    "heading": "object heading in the observer's frame, degrees in [-180, 180)",
    "view_width": "observer's view width, degrees",
}

#: Columns sql/beliefs/belief_context.sql gives each (player, show) row; belief predicates may use them and the
#: landmark columns. A test checks that the view really has every one of them.
BELIEF_COLUMNS: dict[str, str] = {
    "side": "'l' or 'r'",
    "unum": "uniform number",
    "is_goalie": "goalie flag",
    "playmode": "play mode as written in the rcg",
    "x": "own x in own frame",
    "y": "own y in own frame",
    "vx": "own x velocity in own frame",
    "vy": "own y velocity in own frame",
    "body": "body angle in own frame, degrees",
    "neck": "neck angle relative to the body, degrees",
    "face": "body + neck, degrees in [-180, 180)",
    "stamina": "stamina",
    "kickable_area": "kickable_margin + player_size (player type) + ball_size",
    "ball_x": "ball x in own frame",
    "ball_y": "ball y in own frame",
    "ball_vx": "ball x velocity in own frame",
    "ball_vy": "ball y velocity in own frame",
    "ball_visible": "the ball is visible to the agent",
    "nearest_opponent_dist": "distance to the nearest opponent (any, exact)",
    "nearest_teammate_dist": "distance to the nearest teammate (any, exact)",
    "nearest_perceived_teammate_dist": "distance to the nearest perceived teammate",
    "nearest_perceived_teammate_marking_dist": "that teammate's distance to its nearest opponent",
    "perceived_open_teammates": "perceived teammates with no opponent within open_for_pass_distance",
    "second_last_opponent_x": "x of the second-last opponent (own frame), the offside reference",
    "nearest_to_ball_is_own_team": "the player nearest the ball is on the agent's team",
}

BELIEF_TYPES = ("float", "bool", "angle")

#: The datasets' identity columns, in order (the column contract in sql/datasets/kick_dataset.sql).
DATASET_IDENTITY_COLUMNS = (
    "log_id", "cycle", "stopped", "side", "unum", "team", "is_goalie",
    "line_no", "cmd_index", "exec_cycle", "exec_stopped",
)
#: What an angle parameter <p> adds to a dataset besides <p> itself.
ANGLE_TARGET_SUFFIXES = ("mirror", "sign", "sin", "cos")
ACTION_PARAM_COLUMNS = ("p1", "p2", "arg")


@dataclass(frozen=True)
class Compiled:
    """Checked SQL fragments the templates use (`domain.compiled.*`)."""

    landmarks: list[dict[str, str]]
    beliefs: list[dict[str, Any]]
    perceived: str
    #: per action, the identity and target columns its *_dataset view takes from action_target (the contract)
    target_columns: dict[str, str]


def landmark_columns(domain: Mapping[str, Any]) -> list[str]:
    """The columns landmarks add to the belief context: every scalar, and <point>_x / <point>_y for every point."""
    landmarks = domain.get("landmarks", {})
    names = [k for k, v in landmarks.items() if k != "points" and not isinstance(v, dict)]
    for point in landmarks.get("points", {}):
        names += [f"{point}_x", f"{point}_y"]
    return names


def _compile(domain: dict[str, Any], path: Path) -> Compiled:
    landmarks_sql: list[dict[str, str]] = []
    landmarks = domain.get("landmarks", {})
    for key, value in landmarks.items():
        if key == "points":
            continue
        where = f"{path}: landmarks.{key}"
        if not _NAME.match(key):
            raise DomainError(f"{where}: names are lower-case identifiers")
        landmarks_sql.append({"name": key, "sql": compile_expression(value, SERVER_PARAM_COLUMNS, where)})
    for point, coords in landmarks.get("points", {}).items():
        where = f"{path}: landmarks.points.{point}"
        if not _NAME.match(point):
            raise DomainError(f"{where}: names are lower-case identifiers")
        if not isinstance(coords, list) or len(coords) != 2:
            raise DomainError(f"{where}: a point is [x, y]")
        for axis, value in zip("xy", coords):
            landmarks_sql.append(
                {"name": f"{point}_{axis}", "sql": compile_expression(value, SERVER_PARAM_COLUMNS, f"{where}[{axis}]")}
            )

    belief_columns = set(BELIEF_COLUMNS) | {entry["name"] for entry in landmarks_sql}
    beliefs_sql: list[dict[str, Any]] = []
    seen: set[str] = set()
    for i, entry in enumerate(domain.get("beliefs", [])):
        name = entry.get("name") if isinstance(entry, dict) else None
        where = f"{path}: beliefs[{i}] {name!r}"
        if not isinstance(name, str) or not _NAME.match(name):
            raise DomainError(f"{where}: every belief needs a lower-case identifier as name")
        if name in seen:
            raise DomainError(f"{where}: the name is used twice")
        seen.add(name)
        kind = entry.get("type")
        if kind not in BELIEF_TYPES:
            raise DomainError(f"{where}: type must be one of {', '.join(BELIEF_TYPES)}, got {kind!r}")
        if not isinstance(entry.get("description"), str) or not entry["description"].strip():
            raise DomainError(f"{where}: a description is required")
        beliefs_sql.append(
            {
                "name": name,
                "type": kind,
                "description": entry["description"],
                "sql": compile_expression(entry.get("expr"), belief_columns, where),
            }
        )

    agent_view = domain.get("agent_view", {})
    perceived = compile_expression(
        agent_view.get("perceived", "visible"), PERCEPTION_COLUMNS, f"{path}: agent_view.perceived"
    )
    for i, feature in enumerate(agent_view.get("slot_features", [])):
        where = f"{path}: agent_view.slot_features[{i}]"
        if not _NAME.match(str(feature.get("name", ""))):
            raise DomainError(f"{where}: name must be a lower-case identifier")
        if feature.get("column") not in PERCEPTION_COLUMNS:
            raise DomainError(f"{where}: column {feature.get('column')!r} is not a perception column")
    for order in agent_view.get("orders", []):
        if order not in ("recency", "unum", "distance"):
            raise DomainError(f"{path}: agent_view.orders: {order!r} is not 'recency', 'unum' or 'distance'")

    for action, spec in domain.get("actions", {}).items():
        where = f"{path}: actions.{action}"
        if not _NAME.match(action):
            raise DomainError(f"{where}: action names are lower-case identifiers")
        for j, param in enumerate(spec.get("params", [])):
            pwhere = f"{where}.params[{j}]"
            if param.get("name") not in ("p1", "p2"):
                raise DomainError(f"{pwhere}: parameters are named p1 or p2 (the datasets' column contract)")
            if param.get("column") not in ACTION_PARAM_COLUMNS:
                raise DomainError(f"{pwhere}: column must be one of {', '.join(ACTION_PARAM_COLUMNS)}")
            for bound in ("min", "max"):
                if not isinstance(param.get(bound), (int, float)):
                    raise DomainError(f"{pwhere}: {bound} must be a number")
            default = param.get("default")
            if default is not None and (not isinstance(default, (int, float)) or isinstance(default, bool)):
                raise DomainError(f"{pwhere}: default must be a number, got {default!r}")
            if param.get("column") == "arg" and not isinstance(param.get("flag"), list):
                raise DomainError(f"{pwhere}: a parameter read from arg needs flag = [values meaning 1]")
            for flag in param.get("flag", []):
                if not isinstance(flag, str) or not re.match(r"^[A-Za-z0-9_]+$", flag):
                    raise DomainError(f"{pwhere}: flag values are plain words, got {flag!r}")
    targets: dict[str, str] = {}
    for action, spec in domain.get("actions", {}).items():
        columns = list(DATASET_IDENTITY_COLUMNS)
        for param in spec.get("params", []):
            columns.append(param["name"])
            if param.get("angle"):
                columns += [f"{param['name']}_{suffix}" for suffix in ANGLE_TARGET_SUFFIXES]
        targets[action] = ", ".join(columns)
    return Compiled(landmarks_sql, beliefs_sql, perceived, targets)


def _check_numbers(domain: Mapping[str, Any], path: Path) -> None:
    """Perception limits are numbers that go straight into SQL: check them here so a typo is not injected."""
    perception = domain.get("perception", {})
    for key, value in perception.items():
        if isinstance(value, (dict, list)):
            continue
        if not isinstance(value, (int, float)):
            raise DomainError(f"{path}: perception.{key} must be a number or boolean, got {value!r}")
    for key in ("pitch_half_length", "open_for_pass_distance"):  # these go into SQL as plain numbers
        value = domain.get("landmarks", {}).get(key)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise DomainError(f"{path}: landmarks.{key} must be a number, got {value!r}")
    for mode, widths in perception.get("view_width", {}).items():
        if not _NAME.match(str(mode)):
            raise DomainError(f"{path}: perception.view_width.{mode!r}: mode names are lower-case identifiers")
        for name, width in widths.items():
            if not _NAME.match(str(name)):
                raise DomainError(f"{path}: perception.view_width.{mode}.{name!r}: width names are lower-case identifiers")
            if not isinstance(width, (int, float)) or isinstance(width, bool) or not 0 < width <= 360:
                raise DomainError(f"{path}: perception.view_width.{mode}.{name} must be degrees in (0, 360]")
    for i, fade in enumerate(perception.get("identity_fade", [])):
        for key in ("min_protocol", "unum_far", "unum_too_far", "team_far", "team_too_far"):
            if not isinstance(fade.get(key), (int, float)) or isinstance(fade.get(key), bool):
                raise DomainError(f"{path}: perception.identity_fade[{i}].{key} must be a number")
        if fade["unum_too_far"] <= fade["unum_far"] or fade["team_too_far"] <= fade["team_far"]:
            raise DomainError(f"{path}: perception.identity_fade[{i}]: a too_far distance must exceed its far one")
        if not isinstance(fade.get("team_always_known", False), bool):
            raise DomainError(f"{path}: perception.identity_fade[{i}].team_always_known must be true or false")

#: Columns a fast-forward rule ([[goals.kick]] `when`) may read: the facts of sql/goals/kick_outcome.sql. A test checks
#: that the view has every one of them.
KICK_GOAL_COLUMNS: dict[str, str] = {
    "side": "kicker's side, 'l' or 'r'",
    "unum": "kicker's uniform number",
    "is_goalie": "the kicker is the goalie",
    "playmode": "play mode of the show the kicker decided on",
    "exec_playmode": "play mode of the show where the kick took effect",
    "simultaneous": "other touches in the same step",
    "ax": "kicker x in its attacking frame (grows towards the opponent goal)",
    "ay": "kicker y in its attacking frame",
    "ball_x": "ball x (global) when kicked",
    "ball_y": "ball y (global) when kicked",
    "ball_speed_after": "ball speed in the show after the kick",
    "next_event": "'touch', 'stoppage' or 'end': what came first after the kick",
    "next_kind": "kind of the next touch: kick, tackle or catch",
    "next_side": "side of the next toucher",
    "next_unum": "uniform number of the next toucher",
    "next_is_goalie": "the next toucher is a goalie",
    "next_is_self": "the next touch is the kicker's own",
    "next_is_teammate": "the next touch is by a teammate of the kicker",
    "next_is_opponent": "the next touch is by an opponent",
    "next_cycles": "cycles from the kick to the next touch (when it came first)",
    "next_distance": "metres the ball travelled to the next touch (when it came first)",
    "next_ax": "next toucher's x in the kicker's attacking frame",
    "next_ay": "next toucher's y in the kicker's attacking frame",
    "defence_ax": "the opponents' last outfield defender's x (kicker's frame) when kicked",
    "next_defence_ax": "the same at the next touch",
    "stop_playmode": "play mode of the next stoppage",
    "stop_mode": "that play mode without its side (goal, kick_in, foul_charge, ...)",
    "stop_side": "the side suffix of that play mode",
    "stop_to_side": "the side that restarts after the stoppage",
    "stop_cycles": "cycles from the kick to the stoppage (when it came first)",
    "event_cycles": "cycles from the kick to the next event",
    "event_distance": "metres the ball travelled to the next event",
    "mode_changes": "play mode changes between the kick and the next event",
    "ball_decay": "the match's ball_decay",
    "goal_width": "the match's goal_width",
    "path_reaches_goal_line": "the extrapolated ball path reaches the opponent goal line",
    "path_goal_y": "y (kicker's frame) where the path meets that line",
    "path_on_target": "the path meets the line between the posts",
    "path_near_goal": "the path meets the line within the posts +- goals.shot_wide_margin",
}

#: Columns a [[goals.tackle]] rule may read: the facts of sql/goals/tackle_outcome.sql.
TACKLE_GOAL_COLUMNS: dict[str, str] = {
    **{k: KICK_GOAL_COLUMNS[k] for k in (
        "side", "unum", "is_goalie", "playmode", "exec_playmode", "ball_x", "ball_y", "ball_speed_after",
        "next_event", "next_kind", "next_side", "next_unum", "next_cycles", "next_distance", "stop_playmode",
        "stop_mode", "stop_side", "stop_to_side", "stop_cycles", "mode_changes")},
    "missed": "the tackle missed the ball (TACKLE_FAULT)",
    "exec_mode": "play mode of the show after the tackle, without its side",
    "exec_mode_side": "the side suffix of that play mode",
    "x": "tackler x (global) when it decided",
    "y": "tackler y (global) when it decided",
}


def _compile_goals(domain: Mapping[str, Any], path: Path) -> dict[str, list[dict[str, str]]]:
    """Check the fast-forward rules of [goals] (sql/goals, issue 4) and return their SQL, per kind, in rank order.

    A rule's `when` goes into a CASE of kick_outcome / tackle_outcome, so it gets the same check as a belief; labels
    and play-mode names are pasted into the SQL as string literals, so they must be plain lower-case names.
    """
    goals = domain["goals"]
    for key in ("default_ball_decay", "default_goal_width", "shot_wide_margin", "failed_pass_min_distance"):
        value = goals.get(key)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or value < 0:
            raise DomainError(f"{path}: goals.{key} must be a non-negative number, got {value!r}")
    if not 0 < goals["default_ball_decay"] < 1:
        raise DomainError(f"{path}: goals.default_ball_decay must be in (0, 1)")
    names = {"offence_modes": goals.get("offence_modes", [])}
    names.update({f"summary.{k}": v for k, v in goals.get("summary", {}).items()})
    for key, values in names.items():
        if not isinstance(values, list) or not all(isinstance(v, str) and _NAME.match(v) for v in values):
            raise DomainError(f"{path}: goals.{key} must be a list of lower-case names, got {values!r}")
    compiled: dict[str, list[dict[str, str]]] = {}
    for kind, columns in (("kick", KICK_GOAL_COLUMNS), ("tackle", TACKLE_GOAL_COLUMNS)):
        fallback = goals.get(f"{kind}_fallback")
        if not isinstance(fallback, str) or not _NAME.match(fallback):
            raise DomainError(f"{path}: goals.{kind}_fallback must be a lower-case name, got {fallback!r}")
        seen: set[str] = set()
        compiled[kind] = []
        for i, rule in enumerate(goals.get(kind, [])):
            label = rule.get("label") if isinstance(rule, dict) else None
            where = f"{path}: goals.{kind}[{i}] {label!r}"
            if not isinstance(label, str) or not _NAME.match(label):
                raise DomainError(f"{where}: every rule needs a lower-case identifier as label")
            if label in seen:
                raise DomainError(f"{where}: the label is used twice")
            seen.add(label)
            compiled[kind].append({"label": label, "sql": compile_expression(rule.get("when"), columns, where)})
    return compiled


def load_domain(domain: str | Path | None = None) -> dict[str, Any]:
    """Read and check a domain file; the result is what templates see as `domain`.

    `domain.compiled` holds the checked SQL of the landmarks, the beliefs and the perceived-slot rule.
    """
    path = domain_path(domain)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise DomainError(f"{path}: {error}") from error
    _check_numbers(data, path)
    data["compiled"] = _compile(data, path)
    if "symbols" in data:  # sequence counting (sql/sequences, issue 5)
        from .sequences.symbols import compile_symbols

        data["symbols_sql"] = compile_symbols(data, path)
    if "goals" in data:  # fast-forward goal rules (sql/goals, issue 4)
        data["goals_sql"] = _compile_goals(data, path)
    data["_path"] = str(path)
    return data
