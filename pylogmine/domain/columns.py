"""The column lists domain expressions may use, read from the `<view>.columns.toml` file beside each view in sql/.

A list lives next to the SQL that provides the columns, so a change to the view and to its list is one change in
one folder; a test checks every list against `describe` of its view.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from types import MappingProxyType

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from ..resources import sql_dir

#: Which view provides the columns of which domain entry: (view, table in its .columns.toml).
USES: dict[str, tuple[str, str]] = {
    "landmarks": ("belief_context", "landmarks"),
    "beliefs": ("belief_context", "beliefs"),
    "agent_view": ("perception", "agent_view"),
    "goals.kick": ("kick_outcome", "goals"),
    "goals.tackle": ("tackle_outcome", "goals"),
}


@cache
def column_files() -> Mapping[str, Path]:
    """Every `<view>.columns.toml` under sql/, by view name."""
    return MappingProxyType({p.name.removesuffix(".columns.toml"): p for p in sorted(sql_dir().rglob("*.columns.toml"))})


@cache
def view_columns(view: str, table: str) -> Mapping[str, str]:
    """The columns (name -> meaning) that `[table]` of the view's column file lists."""
    path = column_files()[view]
    return MappingProxyType(dict(tomllib.loads(path.read_text())[table]))


def columns_for(use: str) -> Mapping[str, str]:
    """The columns an expression of the domain entry `use` (a key of USES) may read."""
    return view_columns(*USES[use])
