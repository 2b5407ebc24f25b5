"""Render the sql/ templates from the domain file; the build (pylogmine.build) creates them in the database.

Each file in sql/<stage>/<view>.sql is one view; `{{ ref('x') }}` names a raw table or another view and is
how the renderer learns the order (as dbt does). The first line states the view's grain (it becomes the
relation's COMMENT), and a header line says how the view is kept, as dbt's `materialized` config does:

    -- build: view                                  (the default when the line is absent)
    -- build: table, incremental by log_id          (stored rows, (re)built one match at a time)
    -- build: view, schema internal                 (a helper the user does not query: out of `main`)

The relations live in the database file under the names the files give, so the duckdb CLI and any SQL user
see the same transforms the Python API uses, whichever way each is kept.
"""

from __future__ import annotations

import graphlib
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable

import duckdb

from .errors import ViewError
from .resources import sql_dir

if TYPE_CHECKING:
    import jinja2

MAIN = "main"
_BUILD_LINE = re.compile(r"^--\s*build:\s*(.*?)\s*$", re.M)
_SCHEMA_NAME = re.compile(r"^[a-z_][a-z0-9_]*$")
# a ref() renders as this marker, resolved afterwards: the same rendering serves the views in the database
# (plain names), a one-match build (filtered sub-queries) and a from-scratch check
_MARK = "\u27e6{}\u27e7"
_MARKS = re.compile("\u27e6([A-Za-z0-9_]+)\u27e7")


@dataclass(frozen=True)
class BuildSpec:
    """How a view is kept: `view` or `table` (incremental by `key`), in which schema."""

    kind: str = "view"
    schema: str = MAIN
    key: str | None = None

    @property
    def qualified_prefix(self) -> str:
        return "" if self.schema == MAIN else f"{self.schema}."


def parse_build(text: str, where: str) -> BuildSpec:
    """The `-- build:` header line of a view file (its first such line), or the default: a view in main."""
    found = _BUILD_LINE.search(text)
    if found is None:
        return BuildSpec()
    parts = [p.strip() for p in found.group(1).split(",") if p.strip()]
    if not parts or parts[0] not in ("view", "table"):
        raise ViewError(f"{where}: `-- build:` starts with view or table, got {found.group(1)!r}")
    kind, schema, key = parts[0], MAIN, None
    for part in parts[1:]:
        words = part.split()
        if words[:2] == ["incremental", "by"] and len(words) == 3 and kind == "table":
            key = words[2]
        elif words[:1] == ["schema"] and len(words) == 2 and _SCHEMA_NAME.match(words[1]):
            schema = words[1]
        else:
            raise ViewError(f"{where}: unknown `-- build:` option {part!r} (incremental by log_id, schema NAME)")
    if kind == "table" and key != "log_id":
        raise ViewError(f"{where}: a table is built `incremental by log_id` (one match at a time)")
    return BuildSpec(kind, schema, key)


@dataclass(frozen=True)
class ViewFile:
    name: str
    stage: str
    path: Path

    @property
    def build(self) -> BuildSpec:
        """How the file says its view is kept, read from the file's text without rendering it."""
        return _file_build(self.path)


@lru_cache(maxsize=None)
def _file_build(path: Path) -> BuildSpec:
    return parse_build(path.read_text(), str(path))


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


def qualified(name: str) -> str:
    """The name other SQL uses for a relation: `internal.x` for a helper kept out of main, else the name."""
    files = catalog()
    return f"{files[name].build.qualified_prefix}{name}" if name in files else name


def _environment() -> "jinja2.Environment":
    import jinja2  # here, not at the top: every command imports this module, few render

    return jinja2.Environment(
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )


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


def render(name: str, domain: dict[str, Any], **params: Any) -> RenderedView:
    """Render one view's SQL with its references resolved to the names the database knows them by."""
    files = catalog()
    if name not in files:
        raise KeyError(f"no view named {name!r}; known: {', '.join(sorted(files))}")
    refs: list[str] = []

    def ref(target: str) -> str:
        if not re.fullmatch(r"[A-Za-z0-9_]+", target):
            raise ViewError(f"{files[name].path}: ref({target!r}) is not a relation name")
        refs.append(target)
        return _MARK.format(target)

    spec = files[name].build
    this = f"{spec.qualified_prefix}{name}"
    template = _environment().from_string(files[name].path.read_text())
    text = template.render(ref=ref, domain=domain, params=params, this=this).strip()
    build = parse_build(text, str(files[name].path))
    sql = _MARKS.sub(lambda m: qualified(m.group(1)), text)
    return RenderedView(name, sql, tuple(dict.fromkeys(refs)), text, build)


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
        {n: [r for r in v.refs if r in files] for n, v in sorted(rendered.items())}
    ).static_order()
    return [rendered[n] for n in order]


def _is_statement(sql: str) -> bool:
    """A file whose first statement (after its header comments) is `create ...` (a macro, a table) runs as is."""
    body = "\n".join(line for line in sql.splitlines() if not line.lstrip().startswith("--"))
    return body.lower().lstrip().startswith("create ")


def _statement(view: RenderedView) -> str:
    schema = "" if view.build.schema == MAIN else f"create schema if not exists {view.build.schema};\n"
    if _is_statement(view.sql):
        return schema + view.sql
    return f"{schema}create or replace view {view.qualified} as\n{view.sql}"


def check(view: RenderedView) -> None:
    """Parse the rendered SQL with sqlglot, so a template error shows before DuckDB sees it."""
    import sqlglot

    try:
        sqlglot.parse(_statement(view), read="duckdb")
    except sqlglot.errors.ParseError as error:
        raise ValueError(f"view {view.name} does not parse: {error}") from error


def create_views(
    con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str] | None = None
) -> list[str]:
    """Bring the named views (default: all) and what they read up to date; return their names in creation order.

    Views are (re)created, tables built for the matches they lack (pylogmine.build); what is already fresh is
    left as it is, so calling this before every read costs a render and a few catalog queries.
    """
    from .build import build

    return build(con, domain, names).names


def transpile(view: RenderedView, dialect: str) -> str:
    """The view's SQL in another engine's dialect (spark, trino, ...)."""
    import sqlglot

    return ";\n".join(sqlglot.transpile(view.sql, read="duckdb", write=dialect, pretty=True))
