"""Render the sql/ templates from the domain file and create them as views, in dependency order.

Each file in sql/<stage>/<view>.sql is one view; `{{ ref('x') }}` names a raw table or another view and is
how the renderer learns the order (as dbt does). The views live in the database file, so the duckdb CLI
and any SQL user see the same transforms the Python API uses.
"""

from __future__ import annotations

import graphlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable

import duckdb
import jinja2
import sqlglot

from .resources import sql_dir


@dataclass(frozen=True)
class ViewFile:
    name: str
    stage: str
    path: Path


@lru_cache(maxsize=1)
def _catalog(root: Path) -> dict[str, ViewFile]:
    found: dict[str, ViewFile] = {}
    for path in sorted(root.rglob("*.sql")):
        name = path.stem
        if name in found:
            raise ValueError(f"two view files are named {name}: {found[name].path} and {path}")
        found[name] = ViewFile(name, path.parent.name, path)
    return found


def catalog() -> dict[str, ViewFile]:
    """Every view file shipped with the package, by view name."""
    return _catalog(sql_dir())


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )


@dataclass(frozen=True)
class RenderedView:
    name: str
    sql: str
    refs: tuple[str, ...]


def render(name: str, domain: dict[str, Any], **params: Any) -> RenderedView:
    """Render one view's SQL with its references resolved to plain names."""
    files = catalog()
    if name not in files:
        raise KeyError(f"no view named {name!r}; known: {', '.join(sorted(files))}")
    refs: list[str] = []

    def ref(target: str) -> str:
        refs.append(target)
        return target

    template = _environment().from_string(files[name].path.read_text())
    sql = template.render(ref=ref, domain=domain, params=params).strip()
    return RenderedView(name, sql, tuple(dict.fromkeys(refs)))


def render_all(domain: dict[str, Any], names: Iterable[str] | None = None) -> list[RenderedView]:
    """Render the named views (default: all) and those they depend on, in creation order."""
    files = catalog()
    wanted = list(files) if names is None else list(names)
    unknown = sorted(set(wanted) - set(files))
    if unknown:
        raise KeyError(f"no view named {', '.join(unknown)}; known: {', '.join(sorted(files))}")
    rendered: dict[str, RenderedView] = {}
    pending = list(wanted)
    while pending:
        name = pending.pop()
        if name in rendered or name not in files:
            continue
        view = render(name, domain)
        rendered[name] = view
        pending.extend(r for r in view.refs if r in files)
    order = graphlib.TopologicalSorter(
        {n: [r for r in v.refs if r in files] for n, v in rendered.items()}
    ).static_order()
    return [rendered[n] for n in order]


def _is_statement(sql: str) -> bool:
    """A file whose first statement (after its header comments) is `create ...` (a macro, a table) runs as is."""
    body = "\n".join(line for line in sql.splitlines() if not line.lstrip().startswith("--"))
    return body.lower().lstrip().startswith("create ")


def _statement(view: RenderedView) -> str:
    if _is_statement(view.sql):
        return view.sql
    return f"create or replace view {view.name} as\n{view.sql}"


def check(view: RenderedView) -> None:
    """Parse the rendered SQL with sqlglot, so a template error shows before DuckDB sees it."""
    try:
        sqlglot.parse(_statement(view), read="duckdb")
    except sqlglot.errors.ParseError as error:
        raise ValueError(f"view {view.name} does not parse: {error}") from error


def create_views(
    con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str] | None = None
) -> list[str]:
    """Create (or replace) views in one transaction; return their names in creation order."""
    views = render_all(domain, names)
    con.execute("begin transaction")
    try:
        for view in views:
            check(view)
            try:
                con.execute(_statement(view))
            except duckdb.Error as error:
                raise ValueError(f"view {view.name} ({catalog()[view.name].path}): {error}") from error
        con.execute(
            "insert or replace into rendered_view select unnest(?), unnest(?), ?, current_timestamp",
            [[v.name for v in views], [v.sql for v in views], sqlglot.__version__],
        )
        con.execute("commit")
    except Exception:
        con.execute("rollback")
        raise
    return [v.name for v in views]

