"""The expression sandbox: every SQL expression of a domain file passes through `compile_expression`.

A domain file is user input that ends up inside SQL run against the user's database, so every expression in it is
parsed with sqlglot and accepted only when it is
a plain scalar expression over the columns the consuming view provides and a short list of arithmetic, trigonometric
and conditional functions. Statements, subqueries, table functions, file readers (read_csv, read_parquet, ...), COPY,
ATTACH, PRAGMA, SET and unknown functions are refused with a DomainError naming the file and the entry, before any
view is rendered.

Three helpers keep predicates readable and are expanded into plain SQL here (so the rendered views transpile to any
dialect sqlglot writes): dist(x1, y1, x2, y2), angle_to(x1, y1, x2, y2, ref) and wrap180(a).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from functools import lru_cache
from typing import Any

import sqlglot
from sqlglot import exp

from ..errors import DomainError
from .sql import Sql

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

#: the digits a number is compared to (sql/macros/floats.sql's `compared`: 1e-9)
COMPARED_DIGITS = 9
#: an angle wrapped into [-180, 180) by its value rounded to COMPARED_DIGITS: a direction computed from sin and cos
#: a last bit below 180 on one engine and on it on the other wraps alike, to about -180, not 360 apart
_WRAP180 = f"({{0}}) - 360.0 * floor((round({{0}}, {COMPARED_DIGITS}) + 180.0) / 360.0)"

#: Helpers expanded into plain SQL: name -> (arity, template over {0}, {1}, ...).
MACROS: dict[str, tuple[int, str]] = {
    "wrap180": (1, _WRAP180),
    "dist": (4, "sqrt((({2}) - ({0})) * (({2}) - ({0})) + (({3}) - ({1})) * (({3}) - ({1})))"),
    "angle_to": (5, _WRAP180.replace("{0}", "degrees(atan2(({3}) - ({1}), ({2}) - ({0}))) - ({4})")),
}

#: What a name from the domain file (a belief, a label, an action, a scale) must look like: it becomes a column or
#: a string in the views.
NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def _function_name(node: exp.Func) -> str:
    if isinstance(node, exp.Anonymous):
        return str(node.name).lower()
    return node.sql_name().lower()


def _expand_macros(tree: exp.Expression) -> exp.Expression:
    """Replace helper calls by their plain-SQL definition (innermost first, so helpers nest)."""

    def replace(node: exp.Expression) -> exp.Expression:
        if isinstance(node, exp.Anonymous) and str(node.name).lower() in MACROS:
            name = str(node.name).lower()
            arity, template = MACROS[name]
            args = node.expressions
            if len(args) != arity:
                raise _Refusal(f"{name}() takes {arity} arguments, got {len(args)}")
            sql = template.format(*(a.sql(dialect="duckdb") for a in args))
            return sqlglot.parse_one(sql, read="duckdb")
        return node

    return tree.transform(replace)


#: the comparisons a predicate's operands are rounded for
_COMPARISONS = (exp.GT, exp.GTE, exp.LT, exp.LTE, exp.EQ, exp.NEQ)


def _rounded_comparisons(tree: exp.Expression) -> exp.Expression:
    """Each comparison of numbers with both operands rounded to 1e-9, as sql/macros/floats.sql compares: a ball seen
    at the kickable distance, or a player on the offside line, is then on the same side of it on every engine
    (positions from sin and cos differ in their last bits between DuckDB and Spark). A comparison with a text
    literal (`side = 'l'`) is left as written."""

    def rounded(node: exp.Expression) -> exp.Expression:
        if isinstance(node, _COMPARISONS) and not any(
            isinstance(side, exp.Literal) and side.is_string for side in (node.left, node.right)
        ):
            for key in ("this", "expression"):
                operand = node.args[key]
                if not isinstance(operand, exp.Literal):  # a number as written is its own rounding
                    node.set(key, exp.Round(this=operand.copy(), decimals=exp.Literal.number(COMPARED_DIGITS)))
        return node

    return tree.transform(rounded)


def compile_expression(expression: Any, columns: Iterable[str], where: str, compared: bool = False) -> Sql:
    """Check one domain expression and return it as DuckDB SQL with the helpers expanded.

    `columns` are the names the consuming view provides; `where` names the file and entry for the error message.
    Numbers pass through as literals, so a landmark may be written as 52.5 or as "goal_width / 2". With `compared`
    every comparison of numbers reads its operands rounded to 1e-9 (a boolean belief predicate: _rounded_comparisons).
    """
    if isinstance(expression, bool):
        return Sql("true" if expression else "false")
    if isinstance(expression, (int, float)):
        if not math.isfinite(expression):
            raise DomainError(f"{where}: expected a finite number, got {expression!r}")
        return Sql(repr(float(expression)))
    if not isinstance(expression, str) or not expression.strip():
        raise DomainError(f"{where}: expected a SQL expression (a string), got {expression!r}")
    try:
        return _compiled(expression, frozenset(columns), compared)
    except _Refusal as refusal:
        raise DomainError(f"{where}: {' '.join(str(refusal).split())}") from None


class _Refusal(Exception):
    """Why the sandbox refuses an expression (compile_expression adds the file and entry)."""


@lru_cache(maxsize=4096)
def _compiled(expression: str, known: frozenset[str], compared: bool = False) -> Sql:
    """The checked, expanded SQL of one expression over the columns `known` (cached: a domain file is often read
    again in one process, and the checks are pure)."""
    try:
        statements = sqlglot.parse(expression, read="duckdb")
    except sqlglot.errors.SqlglotError as error:
        raise _Refusal(f"does not parse as SQL: {error}") from error
    statements = [s for s in statements if s is not None]
    if len(statements) != 1:
        raise _Refusal(f"must be one scalar expression, found {len(statements)} statements")
    tree = statements[0]
    for node in tree.walk():
        if isinstance(node, (exp.Query, exp.Subquery, exp.Table, exp.From, exp.Join)):
            raise _Refusal(f"subqueries and tables are not allowed ({node.sql()!r})")
        if isinstance(node, exp.Func) and not isinstance(node, _ALLOWED_NODES):
            name = _function_name(node)
            if name in MACROS and isinstance(node, exp.Anonymous):
                continue
            if name not in ALLOWED_FUNCTIONS:
                raise _Refusal(
                    f"function {name}() is not allowed; allowed: "
                    f"{', '.join(sorted(ALLOWED_FUNCTIONS | set(MACROS)))}"
                )
            if isinstance(node, (exp.AggFunc, exp.Window)):
                raise _Refusal(f"aggregate and window functions are not allowed ({name})")
            continue
        if isinstance(node, exp.Window):
            raise _Refusal("window functions are not allowed")
        if isinstance(node, exp.Column):
            if node.table:
                raise _Refusal(f"qualified column {node.sql()!r} is not allowed; use plain names")
            if node.name not in known:
                raise _Refusal(
                    f"unknown column {node.name!r}; known: {', '.join(sorted(known))}"
                )
            continue
        if isinstance(node, exp.Star):
            raise _Refusal("* is not allowed")
        if not isinstance(node, _ALLOWED_NODES):
            raise _Refusal(
                f"{type(node).__name__} ({node.sql()!r}) is not a plain scalar expression"
            )
    tree = _expand_macros(tree)
    if compared:
        tree = _rounded_comparisons(tree)
    return Sql(tree.sql(dialect="duckdb", normalize_functions="lower"))
