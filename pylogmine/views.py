"""Render the sql/ templates from the domain file; the build (pylogmine.build) creates them in the database.

Each file in sql/<stage>/<view>.sql is one view; `{{ ref('x') }}` names a raw table or another view and is
how the renderer learns the order (as dbt does). The first line states the view's grain (it becomes the
relation's COMMENT), and a header line says how the view is kept, as dbt's `materialized` config does:

    -- build: view                                  (the default when the line is absent)
    -- build: table, incremental by log_id          (stored rows, (re)built one match at a time)
    -- build: view, schema internal                 (a helper the user does not query: out of `main`)

The relations live in the database file under the names the files give, so the duckdb CLI and any SQL user
see the same transforms the Python API uses, whichever way each is kept.

A file whose name holds `{action}` is a blueprint, one view per learned action of the domain (SQLMesh's
blueprints); sql/macros/ holds the jinja macros the views import. Because the domain file is user input, every
`{{ ... }}` passes a finaliser that lets only checked SQL (pylogmine.domain.sql.Sql), finite numbers and bare
words through; any other string must be quoted by a filter (`| literal`, `| ident`, `| comment`) first.
"""

from __future__ import annotations

import graphlib
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from markupsafe import Markup

from .domain import Domain, load_domain
from .domain.expressions import COMPARED_DIGITS
from .domain.sql import BARE_WORD, Sql, comment, ident, literal, number
from .errors import NotFoundError, ViewError
from .resources import sql_dir
from .view_files import BLUEPRINT, MAIN, BuildSpec, ViewFile, files_under, parse_build

if TYPE_CHECKING:
    import duckdb
    import jinja2

#: Template strings that may stand in a view as they are besides bare words: the list separators of the loops.
SEPARATORS = frozenset({",", ", "})

# a ref() renders as this marker, resolved afterwards: the same rendering serves the views in the database
# (plain names), a one-match build (filtered sub-queries) and a from-scratch check
_MARK = "\u27e6{}\u27e7"
_MARKS = re.compile("\u27e6([A-Za-z0-9_]+)\u27e7")


@lru_cache(maxsize=1)
def _default_domain() -> Domain:
    return load_domain()


def catalog(domain: Mapping[str, Any] | None = None) -> dict[str, ViewFile]:
    """Every view of the package, by view name: the view files, and each blueprint once per learned action of
    `domain` (the shipped domain when None; a plain mapping without [actions] gives no blueprint views)."""
    files, blueprints = files_under(sql_dir())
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


def qualified(name: str) -> str:
    """The name other SQL uses for a relation: `internal.x` for a helper kept out of main, else the name."""
    files = catalog()
    return f"{files[name].build.qualified_prefix}{name}" if name in files else name



def _finalize(value: Any) -> Any:
    """What every `{{ ... }}` of a view passes through: only checked SQL, numbers and inert words go in as they
    are; any other string must be made SQL by a filter (ident, literal, comment) first."""
    import jinja2  # loaded by the first render, not by every command that imports this module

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
def _environment() -> "jinja2.Environment":
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(sql_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=True,
        finalize=_finalize,
    )
    env.filters.update(ident=ident, literal=literal, comment=comment, join=_join)
    env.globals["compared_digits"] = COMPARED_DIGITS  # macros/floats.sql rounds as the domain's predicates do
    # filters that turn any text into Markup (HTML-escaped, so a newline survives) would bypass the finaliser; the
    # others make text that means nothing in SQL
    for unsafe in ("safe", "e", "escape", "forceescape", "tojson", "xmlattr", "urlize", "format", "indent",
                   "wordwrap", "center", "replace"):
        env.filters.pop(unsafe, None)
    return env


@dataclass(frozen=True)
class RenderedView:
    name: str
    #: the SQL as the database holds it: each ref() resolved to the relation's (schema-qualified) name
    sql: str
    refs: tuple[str, ...]
    #: the SQL with each ref() still a marker, for resolve()
    template: str = ""
    build: BuildSpec = BuildSpec()

    @property
    def qualified(self) -> str:
        return f"{self.build.qualified_prefix}{self.name}"

    @property
    def grain(self) -> str:
        """The first line of the file without its `--` and view name: what one row is."""
        first = self.sql.splitlines()[0] if self.sql else ""
        text = first.lstrip("-").strip()
        prefix = f"{self.name}:"
        return text[len(prefix):].strip() if text.startswith(prefix) else text

    @property
    def is_statement(self) -> bool:
        return _is_statement(self.sql)

    def resolve(self, resolver: Callable[[str], str]) -> str:
        """The SQL with each ref('x') replaced by resolver('x') (a name or a parenthesised sub-query)."""
        return _MARKS.sub(lambda m: resolver(m.group(1)), self.template)


def render(name: str, domain: Mapping[str, Any], **params: Any) -> RenderedView:
    """Render one view's SQL with its references resolved to the names the database knows them by."""
    files = catalog(domain)
    if name not in files:
        raise NotFoundError(f"no view named {name!r}; known: {', '.join(sorted(files))}")
    refs: list[str] = []

    def ref(target: str) -> Sql:
        if not re.fullmatch(r"[A-Za-z0-9_]+", target):
            raise ViewError(f"{files[name].path}: ref({target!r}) is not a relation name")
        refs.append(target)
        return Sql(_MARK.format(target))

    view = files[name]
    this = f"{view.build.qualified_prefix}{name}"
    context: dict[str, Any] = {"ref": ref, "domain": domain, "params": params, "this": Sql(this)}
    if view.action is not None:
        context.update(action=view.action, spec=domain["actions"][view.action])
    template = _environment().get_template(view.path.relative_to(sql_dir()).as_posix())
    try:
        text = template.render(**context).strip()
    except _Unsafe as error:
        raise ViewError(f"view {name} ({view.path.name}): {error}") from None
    build = parse_build(text, str(view.path))
    sql = _MARKS.sub(lambda m: qualified(m.group(1)), text)
    return RenderedView(name, sql, tuple(dict.fromkeys(refs)), text, build)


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
        {n: [r for r in v.refs if r in files] for n, v in sorted(rendered.items())}
    ).static_order()
    return [rendered[n] for n in order]


def _is_statement(sql: str) -> bool:
    """A file whose first statement (after its header comments) is `create ...` (a macro, a table) runs as is."""
    body = "\n".join(line for line in sql.splitlines() if not line.lstrip().startswith("--"))
    return body.lower().lstrip().startswith("create ")


def _statement(view: RenderedView) -> str:
    """The view's one statement; a view kept outside `main` needs its schema first (create_schema)."""
    if _is_statement(view.sql):
        return view.sql
    return f"create or replace view {view.qualified} as\n{view.sql}"


def create_schema(con: duckdb.DuckDBPyConnection, view: RenderedView) -> None:
    """Create the schema a view is kept in, when it is not `main`."""
    if view.build.schema != MAIN:
        con.execute(f'create schema if not exists "{view.build.schema}"')


def check(view: RenderedView) -> None:
    """Parse the rendered SQL with sqlglot, so a template error shows before DuckDB sees it."""
    import sqlglot

    try:
        sqlglot.parse(_statement(view), read="duckdb")
    except sqlglot.errors.ParseError as error:
        raise ViewError(f"view {view.name} does not parse: {error}") from error


