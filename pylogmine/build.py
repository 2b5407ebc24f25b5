"""Building the views: create each relation the way its file's `-- build:` header says, one match at a time.

A `view` is created as a view. A `table, incremental by log_id` is stored rows under the view's own name, so
`select * from kick_dataset` in the duckdb shell reads them; it is filled one match at a time (the match's
raw rows in, that match's rows out), so a build's memory does not grow with the league. Within one match each
view the tables need is computed once, as a temp table the next ones read (executed_action feeds action_target and
action_symbol), and the match's rows of every stale table are replaced in one transaction.

What is fresh is recorded the way SQLMesh fingerprints models: `rendered_view` holds per relation the hash of
its rendered SQL, a fingerprint of that SQL and the fingerprints of everything it reads, the domain's hash and
the package version; `built_log` holds, per table and match, the fingerprint and the match's `ingested_at` it
was built from. A relation is stale when its fingerprint changed (a template, the domain file or the package
changed what it computes), and a table lacks a match when the match was ingested or replaced after it was
built; a match that left the database leaves no rows behind. The views a table reads must compute each match
from that match's rows alone (every view of sql/ does: they partition by log_id).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Optional

import duckdb

from . import db
from .errors import ViewError
from .ingest.load import TABLES as RAW_TABLES
from .views import MAIN, RenderedView, _statement, check, render_all

#: The chain the learning flow reads, in dependency order (`pylogmine features`).
FEATURE_VIEWS: tuple[str, ...] = (
    "see_event",
    "perception",
    "sighting",
    "world_model",
    "agent_view",
    "belief_context",
    "belief",
    "action_target",
    "kick_dataset",
    "dash_dataset",
    "turn_dataset",
    "turn_neck_dataset",
    "tackle_dataset",
)

#: (stage, done, total) -> None: a stage is "views" (creating the relations) or a table's name (its matches)
Progress = Callable[[str, int, int], None]

_TEMP = "__build_"


def _literal(value: str) -> str:
    return "'" + value.replace("'", "''") + "'"


def domain_hash(domain: dict[str, Any]) -> str:
    """A hash of the checked domain's content: the same file read from anywhere gives the same hash."""
    text = json.dumps(domain, sort_keys=True, default=str)
    return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()


def _package_version() -> str:
    from .version import __version__

    return __version__


@dataclass(frozen=True)
class Plan:
    """The rendered views of one build, in creation order, with what is known about each."""

    views: list[RenderedView]
    fingerprints: dict[str, str]
    #: views whose rows for a match depend on that match's raw rows only
    per_log: frozenset[str]
    domain_hash: str = ""
    plain: bool = False

    def kind(self, view: RenderedView) -> str:
        if view.is_statement:
            return "statement"
        return "view" if self.plain else view.build.kind

    @property
    def by_name(self) -> dict[str, RenderedView]:
        return {v.name: v for v in self.views}


def plan(domain: dict[str, Any], names: Iterable[str] | None = None, plain: bool = False) -> Plan:
    """Render the views a build of `names` (default: all) needs and fingerprint each."""
    views = render_all(domain, names)
    version = _package_version()
    prints: dict[str, str] = {}
    per_log: set[str] = set()
    for view in views:
        digest = hashlib.blake2b(digest_size=16)
        kind = "statement" if view.is_statement else ("view" if plain else view.build.kind)
        for part in (kind, view.build.schema, view.sql, version):
            digest.update(part.encode() + b"\0")
        for ref in sorted(view.refs):
            digest.update(f"{ref}={prints.get(ref, 'raw')}\0".encode())
        prints[view.name] = digest.hexdigest()
        if view.refs and all(r in RAW_TABLES or r in per_log for r in view.refs) and not view.is_statement:
            per_log.add(view.name)
    result = Plan(views, prints, frozenset(per_log), domain_hash(domain), plain)
    for view in views:
        if result.kind(view) == "table" and view.name not in per_log:
            raise ViewError(f"view {view.name} is built by log_id but reads "
                            f"{', '.join(r for r in view.refs if r not in RAW_TABLES and r not in per_log)}, "
                            "which are not computed match by match")
    return result


# -- what the database holds ---------------------------------------------------------------------------------------

def _relations(con: duckdb.DuckDBPyConnection) -> dict[tuple[str, str], str]:
    """(schema, name) -> 'table' / 'view' / 'statement' (a macro) of the current database."""
    found: dict[tuple[str, str], str] = {}
    for schema, name in con.execute(
        "select schema_name, table_name from duckdb_tables() where database_name = current_database() "
        "and not temporary").fetchall():
        found[(schema, name)] = "table"
    for schema, name in con.execute(
        "select schema_name, view_name from duckdb_views() where database_name = current_database() "
        "and not temporary and not internal").fetchall():
        found[(schema, name)] = "view"
    for schema, name in con.execute(
        "select schema_name, function_name from duckdb_functions() where database_name = current_database() "
        "and function_type in ('macro', 'table_macro') and not internal").fetchall():
        found[(schema, name)] = "statement"
    return found


def _records(con: duckdb.DuckDBPyConnection) -> dict[str, tuple[str, str, str]]:
    """name -> (schema, kind, fingerprint) of what the last build created."""
    rows = con.execute("select name, schema_name, kind, fingerprint from rendered_view").fetchall()
    return {name: (schema, kind, fp) for name, schema, kind, fp in rows}


def _missing_logs(con: duckdb.DuckDBPyConnection, name: str, fingerprint: str) -> list[tuple[str, Any]]:
    """(log_id, ingested_at) of every match the table has no fresh rows for, in stem order."""
    return con.execute(
        """
        select l.log_id, l.ingested_at from log as l
        left join built_log as b
          on b.name = ? and b.log_id = l.log_id and b.ingested_at = l.ingested_at and b.fingerprint = ?
        where b.log_id is null
        order by l.stem, l.log_id
        """,
        [name, fingerprint],
    ).fetchall()


@dataclass(frozen=True)
class ViewStatus:
    name: str
    schema: str
    kind: str
    #: 'fresh', 'missing' (never built), 'stale' (built from other SQL, domain or version) or 'partial'
    state: str
    detail: str = ""
    comment: str = ""


def status(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str] | None = None
           ) -> list[ViewStatus]:
    """Whether each view (default: all) and what it reads is built and current, without changing anything."""
    built = plan(domain, names)
    relations, records = _relations(con), _records(con)
    out = []
    for view in built.views:
        kind, fp = built.kind(view), built.fingerprints[view.name]
        record = records.get(view.name)
        exists = relations.get((view.build.schema, view.name)) == kind
        if record is None and relations.get((view.build.schema, view.name)) == "table":
            state, detail = "fresh", "a table no build created: left as it is"
        elif not exists or record is None:
            state, detail = "missing", "not built"
        elif record[2] != fp or record[1] != kind or record[0] != view.build.schema:
            state, detail = "stale", "its SQL, the domain file or pylogmine changed since it was built"
        elif kind == "table":
            lacking = len(_missing_logs(con, view.name, fp))
            state, detail = ("partial", f"{lacking} match(es) not built") if lacking else ("fresh", "")
        else:
            state, detail = "fresh", ""
        out.append(ViewStatus(view.name, view.build.schema, kind, state, detail, view.grain))
    return out


def require_fresh(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str],
                  command: str) -> None:
    """Refuse to read views that are not built and current: say which ones and the command that builds them."""
    bad = [s for s in status(con, domain, names) if s.state != "fresh"]
    if bad:
        listed = ", ".join(f"{s.name} ({s.state})" for s in bad[:6]) + (" ..." if len(bad) > 6 else "")
        raise ViewError(f"{listed}: run `{command}` first")


# -- building --------------------------------------------------------------------------------------------------------

@dataclass
class BuildReport:
    """What one build did: the relations in creation order, what it (re)created, and the matches it built."""

    names: list[str] = field(default_factory=list)
    created: list[str] = field(default_factory=list)
    #: table -> matches built into it
    matches: dict[str, int] = field(default_factory=dict)
    rows: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    cpu_seconds: float = 0.0


def create_views(con: duckdb.DuckDBPyConnection, domain: dict[str, Any],
                 names: Iterable[str] | None = None) -> list[str]:
    """Bring the named views (default: all) and what they read up to date; return their names in creation order.

    Views are (re)created, tables built for the matches they lack; what is already fresh is left as it is, so
    calling this before every read costs a render and a few catalog queries.
    """
    return build(con, domain, names).names


def build(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str] | None = None,
          progress: Optional[Progress] = None, plain: bool = False,
          log_ids: Iterable[str] | None = None) -> BuildReport:
    """Create or refresh the named views (default: all) and what they read; build each stale table by match.

    `log_ids` limits the tables' builds to those matches (ingest builds the matches it loaded); with `plain`
    every relation is created as a view (nothing stored): the from-scratch reference a test compares with.
    """
    started, cpu = time.perf_counter(), time.process_time()
    built = plan(domain, names, plain)
    report = BuildReport(names=[v.name for v in built.views])
    with db.settings(con, enable_progress_bar=False):  # the caller draws one bar per stage
        foreign = _foreign(con, built)
        _create(con, built, report, progress, foreign)
        tables = [v for v in built.views if built.kind(v) == "table" and v.name not in foreign]
        if tables:
            _fill(con, built, tables, report, progress, None if log_ids is None else set(log_ids))
    report.seconds, report.cpu_seconds = time.perf_counter() - started, time.process_time() - cpu
    return report


def _drop(con: duckdb.DuckDBPyConnection, schema: str, name: str, kind: str) -> None:
    what = {"table": "table", "view": "view", "statement": "macro"}[kind]
    con.execute(f'drop {what} if exists "{schema}"."{name}"')


def _foreign(con: duckdb.DuckDBPyConnection, built: Plan) -> set[str]:
    """Tables under a view's name that no build created (a user's or a test's own rows): left as they are."""
    relations, records = _relations(con), _records(con)
    return {v.name for v in built.views
            if v.name not in records and relations.get((v.build.schema, v.name)) == "table"}


def _create(con: duckdb.DuckDBPyConnection, built: Plan, report: BuildReport, progress: Optional[Progress],
            foreign: set[str]) -> None:
    """One transaction: (re)create every relation whose fingerprint changed, and forget removed matches."""
    relations, records = _relations(con), _records(con)
    dhash, version = built.domain_hash, _package_version()
    from importlib.metadata import version as installed

    sqlglot_version = installed("sqlglot")  # recorded beside each view; importing sqlglot costs 0.1 s

    con.execute("begin transaction")
    try:
        for i, view in enumerate(built.views):
            kind, fp = built.kind(view), built.fingerprints[view.name]
            schema = view.build.schema
            record = records.get(view.name)
            if view.name in foreign or (
                    record is not None and record[2] == fp and relations.get((schema, view.name)) == kind):
                continue
            for (old_schema, old_name), old_kind in relations.items():
                if old_name == view.name and (old_schema in (schema, record[0] if record else schema)):
                    if not (old_schema == schema and old_kind == kind and kind == "view"):
                        _drop(con, old_schema, old_name, old_kind)
            if schema != MAIN:
                con.execute(f'create schema if not exists "{schema}"')
            try:
                if kind == "table":
                    empty = _inline(built, view, "")
                    con.execute(f"create table {view.qualified} as select * from ({empty}) limit 0")
                    con.execute("delete from built_log where name = ?", [view.name])
                else:
                    con.execute(_statement(view))
            except duckdb.Error as error:
                try:  # sqlglot says where a template went wrong, when it can
                    check(view)
                except ValueError as parse_error:
                    raise ViewError(str(parse_error)) from error
                raise ViewError(f"view {view.name}: {error}") from error
            if kind != "statement":
                what = "table" if kind == "table" else "view"
                con.execute(f"comment on {what} {view.qualified} is {_literal(view.grain)}")
            con.execute(
                "insert or replace into rendered_view values (?, ?, ?, ?, ?, ?, ?, ?, ?, current_timestamp)",
                [view.name, schema, kind, view.sql, hashlib.blake2b(view.sql.encode(), digest_size=8).hexdigest(),
                 fp, dhash, version, sqlglot_version],
            )
            report.created.append(view.name)
            if progress:
                progress("views", i + 1, len(built.views))
        for view in built.views:  # a match that left the database leaves nothing behind
            if built.kind(view) == "table" and view.name not in foreign:
                con.execute(f"delete from {view.qualified} where log_id not in (select log_id from log)")
                con.execute("delete from built_log where name = ? and log_id not in (select log_id from log)",
                            [view.name])
        con.execute("commit")
    except BaseException:
        con.execute("rollback")
        raise
    if progress:
        progress("views", len(built.views), len(built.views))


def _inline(built: Plan, view: RenderedView, log_id: str) -> str:
    """The view's SQL for one match, every per-match view it reads inlined as a sub-query (for an empty
    table's columns: with log_id '' nothing is computed)."""
    lit = _literal(log_id)
    views = built.by_name

    def resolve(ref: str) -> str:
        if ref in RAW_TABLES:
            return f"(select * from {ref} where log_id = {lit})"
        if ref in built.per_log:
            return f"({_inline(built, views[ref], log_id)})"
        return views[ref].qualified if ref in views else ref

    return view.resolve(resolve)


def _fill(con: duckdb.DuckDBPyConnection, built: Plan, tables: list[RenderedView], report: BuildReport,
          progress: Optional[Progress], only: set[str] | None) -> None:
    """Build every table's missing matches (of `only`, when given), one match (one transaction) at a time."""
    lacking = {t.name: [(log, at) for log, at in _missing_logs(con, t.name, built.fingerprints[t.name])
                        if only is None or log in only] for t in tables}
    logs: dict[str, Any] = {}
    for rows in lacking.values():
        logs.update(rows)
    lacking_ids = {name: {log for log, _ in rows} for name, rows in lacking.items()}
    totals = {name: len(rows) for name, rows in lacking.items()}
    done = dict.fromkeys(totals, 0)
    for name in totals:
        if progress and totals[name]:
            progress(name, 0, totals[name])

    def one_done(name: str, rows: int) -> None:
        done[name] += 1
        report.matches[name] = report.matches.get(name, 0) + 1
        report.rows[name] = report.rows.get(name, 0) + rows
        if progress:
            progress(name, done[name], totals[name])

    with db.settings(con, preserve_insertion_order=False):  # row order means nothing here: write in parallel
        for log_id in [l for l, _ in con.execute("select log_id, stem from log order by stem, log_id").fetchall()]:
            if log_id in logs:
                due = [t.name for t in tables if log_id in lacking_ids[t.name]]
                _build_match(con, built, log_id, logs[log_id], due, one_done)


def _build_match(con: duckdb.DuckDBPyConnection, built: Plan, log_id: str, ingested_at: Any,
                 due: list[str], on_done: Callable[[str, int], None]) -> None:
    """One match's rows of the tables in `due`, each view they need computed once, in one transaction."""
    views = built.by_name
    targets = set(due)
    needed: set[str] = set()
    stack = list(due)
    while stack:
        name = stack.pop()
        if name in needed:
            continue
        needed.add(name)
        for ref in views[name].refs:
            if ref in built.per_log and not (built.kind(views[ref]) == "table" and ref not in targets):
                stack.append(ref)
    order = [v.name for v in built.views if v.name in needed]
    consumers = {n: sum(1 for m in order if n in views[m].refs) for n in order}
    lit = _literal(log_id)

    def resolve(ref: str) -> str:
        if ref in needed:
            return f'temp.main."{_TEMP}{ref}"'
        if ref in RAW_TABLES or ref in built.per_log:  # raw rows, or a table already fresh for this match
            return f"(select * from {views[ref].qualified if ref in views else ref} where log_id = {lit})"
        return views[ref].qualified if ref in views else ref

    counts: dict[str, int] = {}
    con.execute("begin transaction")
    try:
        for name in order:
            view = views[name]
            try:
                con.execute(f'create or replace temp table "{_TEMP}{name}" as {view.resolve(resolve)}')
            except duckdb.Error as error:
                raise ViewError(f"view {name}, match {log_id}: {error}") from error
            for ref in view.refs:
                if ref in consumers:
                    consumers[ref] -= 1
                    if consumers[ref] == 0 and ref not in targets:
                        con.execute(f'drop table temp.main."{_TEMP}{ref}"')
            if name in targets:
                con.execute(f"delete from {view.qualified} where log_id = ?", [log_id])
                con.execute(f'insert into {view.qualified} by name select * from temp.main."{_TEMP}{name}"')
                counts[name] = con.execute(f'select count(*) from temp.main."{_TEMP}{name}"').fetchone()[0]
                con.execute("delete from built_log where name = ? and log_id = ?", [name, log_id])
                con.execute("insert into built_log values (?, ?, ?, ?, ?, current_timestamp)",
                            [name, log_id, ingested_at, built.fingerprints[name], counts[name]])
                on_done(name, counts[name])
        con.execute("commit")
    except BaseException:
        con.execute("rollback")
        raise
    finally:
        for name in order:
            con.execute(f'drop table if exists temp.main."{_TEMP}{name}"')


# -- the old in-session materialisation ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Materialised:
    name: str
    rows: int
    columns: int
    seconds: float
    #: process CPU seconds (all DuckDB threads): comparable across runs when other work shares the machine
    cpu_seconds: float


def materialize(
    con: duckdb.DuckDBPyConnection,
    names: Iterable[str] = FEATURE_VIEWS,
    into_schema: Optional[str] = None,
) -> list[Materialised]:
    """Compute each named relation once, in the given (dependency) order, as a temp table that shadows it.

    For a session that wants every later query on plain temp tables (tests, benchmarks); a built database
    already stores the heavy relations. With `into_schema` each result is also stored as `<schema>.<name>`.
    """
    done: list[Materialised] = []
    catalog = con.execute("select current_database()").fetchone()[0]
    # Row order carries no meaning in these tables; not preserving it lets DuckDB write them in parallel.
    with db.settings(con, preserve_insertion_order=False):
        target = None
        if into_schema is not None:
            target = f"{db.identifier(catalog, dotted=False)}.{db.identifier(into_schema, dotted=False)}"
        if target is not None:
            con.execute(f"create schema if not exists {target}")
        for name in names:
            start, cpu = time.perf_counter(), time.process_time()
            con.execute(f'create or replace temp table "{name}" as select * from "{catalog}".main."{name}"')
            if target is not None:
                con.execute(f'create or replace table {target}."{name}" as select * from temp."{name}"')
            seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
            rows = con.execute(f'select count(*) from temp."{name}"').fetchone()[0]
            columns = len(con.execute(f'select * from temp."{name}" limit 0').description)
            done.append(Materialised(name, rows, columns, seconds, cpu))
    return done


def drop_materialised(con: duckdb.DuckDBPyConnection, names: Iterable[str]) -> None:
    """Drop the temp tables materialize() made, so the names resolve to the stored relations again."""
    for name in names:
        con.execute(f'drop table if exists temp."{name}"')
