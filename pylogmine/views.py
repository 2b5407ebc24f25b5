"""Render the sql/ templates from the domain file and create them as views, in dependency order.

Each file in sql/<stage>/<view>.sql is one view; `{{ ref('x') }}` names a raw table or another view and is
how the renderer learns the order (as dbt does). The views live in the database file, so the duckdb CLI
and any SQL user see the same transforms the Python API uses.

A file whose name holds `{action}` is a blueprint, one view per learned action of the domain (SQLMesh's
blueprints); sql/macros/ holds the jinja macros the views import. Because the domain file is user input, every
`{{ ... }}` passes a finaliser that lets only checked SQL (pylogmine.domain.sql.Sql), finite numbers and bare
words through; any other string must be quoted by a filter (`| literal`, `| ident`, `| comment`) first.
"""

from __future__ import annotations

import graphlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import duckdb
import jinja2
import sqlglot
from markupsafe import Markup

from .domain import Domain, load_domain
from .domain.sql import BARE_WORD, Sql, comment, ident, literal, number
from .errors import NotFoundError, ViewError
from .resources import sql_dir

#: A file named with this placeholder is a blueprint: one view per learned action of the domain
#: (sql/datasets/{action}_dataset.sql gives kick_dataset, tackle_dataset, ...), so a new action needs no new file.
BLUEPRINT = "{action}"
#: Folders of sql/ that hold jinja macros (imported by the views), not views.
MACRO_FOLDERS = frozenset({"macros"})
#: Template strings that may stand in a view as they are besides bare words: the list separators of the loops.
SEPARATORS = frozenset({",", ", "})


@dataclass(frozen=True)
class ViewFile:
    name: str
    stage: str
    path: Path
    #: the action a blueprint view is rendered for (None for a plain view file)
    action: str | None = None


@lru_cache(maxsize=1)
def _files(root: Path) -> tuple[dict[str, ViewFile], tuple[ViewFile, ...]]:
    found: dict[str, ViewFile] = {}
    blueprints: list[ViewFile] = []
    for path in sorted(root.rglob("*.sql")):
        if path.relative_to(root).parts[0] in MACRO_FOLDERS:
            continue
        name = path.stem
        if BLUEPRINT in name:
            blueprints.append(ViewFile(name, path.parent.name, path))
            continue
        if name in found:
            raise ValueError(f"two view files are named {name}: {found[name].path} and {path}")
        found[name] = ViewFile(name, path.parent.name, path)
    return found, tuple(blueprints)


@lru_cache(maxsize=1)
def _default_domain() -> Domain:
    return load_domain()


def catalog(domain: Mapping[str, Any] | None = None) -> dict[str, ViewFile]:
    """Every view of the package, by view name: the view files, and each blueprint once per learned action of
    `domain` (the shipped domain when None; a plain mapping without [actions] gives no blueprint views)."""
    files, blueprints = _files(sql_dir())
    found = dict(files)
    if domain is None:
        domain = _default_domain()
    actions = domain.learned_actions if isinstance(domain, Domain) else ()
    for blueprint in blueprints:
        for action in actions:
            name = blueprint.name.replace(BLUEPRINT, action)
            if name in found:
                raise ViewError(f"view {name}: both {found[name].path} and the blueprint {blueprint.path} give it")
            found[name] = ViewFile(name, blueprint.stage, blueprint.path, action)
    return found


class _Unsafe(Exception):
    """A value a template tried to put into SQL text as it is (caught by render, which names the view)."""


def _finalize(value: Any) -> Any:
    """What every `{{ ... }}` of a view passes through: only checked SQL, numbers and inert words go in as they
    are; any other string must be made SQL by a filter (ident, literal, comment) first."""
    if isinstance(value, jinja2.Undefined):  # `x if c` without else is empty; StrictUndefined raises its own error
        return Sql(str(value))
    if isinstance(value, Markup):  # Sql, or text jinja built from the template and finalised values (macros)
        return value
    if isinstance(value, bool):
        return Sql("true" if value else "false")
    if isinstance(value, (int, float)):
        try:
            return number(value)
        except ValueError as error:
            raise _Unsafe(str(error)) from None
    if isinstance(value, str) and (BARE_WORD.match(value) or value in SEPARATORS):
        return value
    raise _Unsafe(f"{value!r} is not SQL; quote it with | ident or | literal")


def _join(items: Iterable[Any], separator: str = "") -> Sql:
    """jinja's join, but every item (and the separator) must pass the finaliser."""
    return Sql(str(_finalize(separator)).join(str(_finalize(item)) for item in items))


@lru_cache(maxsize=1)
def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(sql_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=True,
        finalize=_finalize,
    )
    env.filters.update(ident=ident, literal=literal, comment=comment, join=_join)
    # filters that turn any text into Markup (HTML-escaped, so a newline survives) would bypass the finaliser; the
    # others make text that means nothing in SQL
    for unsafe in ("safe", "e", "escape", "forceescape", "tojson", "xmlattr", "urlize", "format", "indent",
                   "wordwrap", "center", "replace"):
        env.filters.pop(unsafe, None)
    return env


@dataclass(frozen=True)
class RenderedView:
    name: str
    sql: str
    refs: tuple[str, ...]


def render(name: str, domain: Mapping[str, Any], **params: Any) -> RenderedView:
    """Render one view's SQL with its references resolved to plain names."""
    files = catalog(domain)
    if name not in files:
        raise NotFoundError(f"no view named {name!r}; known: {', '.join(sorted(files))}")
    refs: list[str] = []

    def ref(target: str) -> Sql:
        refs.append(target)
        return ident(target)

    view = files[name]
    context: dict[str, Any] = {"ref": ref, "domain": domain, "params": params}
    if view.action is not None:
        context.update(action=view.action, spec=domain["actions"][view.action])
    template = _environment().get_template(view.path.relative_to(sql_dir()).as_posix())
    try:
        sql = template.render(**context).strip()
    except _Unsafe as error:
        raise ViewError(f"view {name} ({view.path.name}): {error}") from None
    return RenderedView(name, sql, tuple(dict.fromkeys(refs)))


def render_all(domain: Mapping[str, Any], names: Iterable[str] | None = None) -> list[RenderedView]:
    """Render the named views (default: all) and those they depend on, in creation order."""
    files = catalog(domain)
    wanted = list(files) if names is None else list(names)
    unknown = sorted(set(wanted) - set(files))
    if unknown:
        raise NotFoundError(f"no view named {', '.join(unknown)}; known: {', '.join(sorted(files))}")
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
        raise ViewError(f"view {view.name} does not parse: {error}") from error


def create_views(
    con: duckdb.DuckDBPyConnection, domain: Mapping[str, Any], names: Iterable[str] | None = None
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
                raise ViewError(f"view {view.name} ({catalog(domain)[view.name].path}): {error}") from error
        con.execute(
            "insert or replace into rendered_view select unnest(?), unnest(?), ?, current_timestamp",
            [[v.name for v in views], [v.sql for v in views], sqlglot.__version__],
        )
        con.execute("commit")
    except Exception:
        con.execute("rollback")
        raise
    return [v.name for v in views]


def transpile(view: RenderedView, dialect: str) -> str:
    """The view's SQL in another engine's dialect (spark, trino, ...)."""
    return ";\n".join(sqlglot.transpile(view.sql, read="duckdb", write=dialect, pretty=True))
