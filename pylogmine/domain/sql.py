"""SQL text that is safe to put into a view, and the only ways to make it from a user's string.

The views are jinja templates, and the domain file is user input. A string from the file reaches SQL text only as
one of: an expression the sandbox accepted (`pylogmine.domain.expressions`), an identifier or a string literal
quoted by sqlglot, or a bare word (letters, digits, underscore, dots between them), which cannot end a literal, a quoted name, a
comment or a statement wherever it stands. `Sql` marks text that is already one of those; the renderer
(`pylogmine.views`) refuses every other string.

`Sql` subclasses markupsafe's Markup because that is how jinja carries "already safe" text through its
autoescaping (macro results, `{% set %}` blocks, filters): the HTML escaping itself never applies, since the
renderer's finaliser lets through only Sql, numbers and bare words.
"""

from __future__ import annotations

import math
import re

from markupsafe import Markup
from sqlglot import exp

#: A string that is inert in any position of a SQL text: it cannot close a literal, a quoted identifier or a
#: comment, nor start a new statement (a word, or words joined by dots: a qualified column name).
BARE_WORD = re.compile(r"^([A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*)?$")


class Sql(Markup):
    """Text that may go into a view as it is: checked by the sandbox, or quoted by sqlglot."""

    __slots__ = ()


def ident(name: str) -> Sql:
    """`name` as a DuckDB identifier, quoted by sqlglot when it is not a plain lower-case name."""
    if isinstance(name, Sql):
        return name
    return Sql(exp.to_identifier(str(name)).sql(dialect="duckdb"))


def literal(value: object) -> Sql:
    """`value` as a DuckDB literal: a quoted string (quotes doubled by sqlglot) or a finite number."""
    if isinstance(value, bool):
        return Sql("true" if value else "false")
    if isinstance(value, (int, float)):
        return number(value)
    return Sql(exp.Literal.string(str(value)).sql(dialect="duckdb"))


def number(value: int | float) -> Sql:
    """A finite number as SQL (`inf` or `nan` would read as a column name)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"not a finite number: {value!r}")
    return Sql(repr(value))


def comment(text: str) -> Sql:
    """`text` for a `--` comment: every run of white space (newlines included) becomes one space, and control
    characters are dropped, so the comment ends where the line does."""
    folded = " ".join(str(text).split())
    return Sql("".join(ch for ch in folded if ch.isprintable()))
