"""Building the views: create each relation the way its file's `-- build:` header says, one match at a time.

A `view` is created as a view. A `table, incremental by log_id` is stored rows under the view's own name, so
`select * from kick_dataset` in the duckdb shell reads them; it is filled one match at a time (the match's
raw rows in, that match's rows out), so a build's memory does not grow with the league. Within one match each
view the tables need is computed once, as a temp table the next ones read (executed_action feeds action_target and
action_symbol), a table's rows go straight into it (sighting, read back by belief_context), and the match's rows
of every stale table are replaced in one transaction.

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
from .progress import COMMIT, VIEWS, Progress, Steps, report as report_progress, tracking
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


def _gone_logs(con: duckdb.DuckDBPyConnection) -> dict[str, int]:
    """Per table, how many matches it holds rows of that are no longer in `log` (the next build deletes them)."""
    return dict(con.execute(
        "select name, count(distinct log_id) from built_log where log_id not in (select log_id from log) group by name"
    ).fetchall())


def status(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str] | None = None
           ) -> list[ViewStatus]:
    """Whether each view (default: all) and what it reads is built and current, without changing anything."""
    built = plan(domain, names)
    relations, records, gone = _relations(con), _records(con), _gone_logs(con)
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
            lacking, removed = len(_missing_logs(con, view.name, fp)), gone.get(view.name, 0)
            details = []
            if lacking:
                details.append(f"{lacking} match(es) not built")
            if removed:
                details.append(f"rows of {removed} match(es) no longer loaded")
            state, detail = ("partial", ", ".join(details)) if details else ("fresh", "")
        else:
            state, detail = "fresh", ""
        out.append(ViewStatus(view.name, view.build.schema, kind, state, detail, view.grain))
    return out


def require_fresh(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str] | None,
                  command: str, why: str = "") -> list[ViewStatus]:
    """Refuse to read views that are not built and current: say which ones and the command that builds them
    (`why` goes before the list: what keeps the caller from building them itself). Returns their status."""
    states = status(con, domain, names)
    bad = [s for s in states if s.state != "fresh"]
    if bad:
        listed = ", ".join(f"{s.name} ({s.state})" for s in bad[:6]) + (" ..." if len(bad) > 6 else "")
        raise ViewError(f"{why}{listed}: run `{command}` first")
    return states


def build_command(con: duckdb.DuckDBPyConnection, domain: dict[str, Any]) -> str:
    """The `pylogmine build` command line that brings this database's views up to date for this domain."""
    import shlex

    from .domain import domain_path

    path = db.database_path(con) or "DB.duckdb"
    chosen = getattr(domain, "path", None)
    option = f" --domain {shlex.quote(str(chosen))}" if chosen is not None and chosen != domain_path() else ""
    return f"pylogmine build --db {shlex.quote(path)}{option}"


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
                 names: Iterable[str] | None = None, progress: Optional[Progress] = None) -> list[str]:
    """Bring the named views (default: all) and what they read up to date; return their names in creation order.

    Views are (re)created, tables built for the matches they lack; what is already fresh is left as it is, so
    calling this before every read costs a render and a few catalog queries. A database attached read-only
    cannot be built: there the views must be fresh already, else the error names the command that builds them.
    """
    if db.is_read_only(con):
        why = f"{db.database_path(con)} is read-only, so it cannot build what this needs: "
        return [s.name for s in require_fresh(con, domain, names, build_command(con, domain), why)]
    return build(con, domain, names, progress=progress).names


def build(con: duckdb.DuckDBPyConnection, domain: dict[str, Any], names: Iterable[str] | None = None,
          progress: Optional[Progress] = None, plain: bool = False,
          log_ids: Iterable[str] | None = None) -> BuildReport:
    """Create or refresh the named views (default: all) and what they read; build each stale table by match.

    `log_ids` limits the tables' builds to those matches (ingest builds the matches it loaded); with `plain`
    every relation is created as a view (nothing stored): the from-scratch reference a test compares with.

    `progress(stage, done, total)` (pylogmine.progress) hears of stage "views" (relations (re)created), then one
    stage per view computed match by match, named after it (matches done: a stored table's match is one query
    that computes and stores its rows; fractional while a query runs), and "commit" (matches committed).
    """
    started, cpu = time.perf_counter(), time.process_time()
    built = plan(domain, names, plain)
    report = BuildReport(names=[v.name for v in built.views])
    with tracking(con, progress):  # DuckDB measures each query for the caller's bars and prints none itself
        foreign = _foreign(con, built)
        _create(con, built, report, progress, foreign, domain)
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
            foreign: set[str], domain: Any) -> None:
    """One transaction: (re)create every relation whose fingerprint changed, forget removed matches, and keep
    the domain they were rendered from (a checked Domain; a plain mapping is a test's, kept nowhere)."""
    from .domain import Domain
    from .domain.stored import record_domain

    relations, records = _relations(con), _records(con)
    dhash, version = built.domain_hash, _package_version()
    from importlib.metadata import version as installed

    sqlglot_version = installed("sqlglot")  # recorded beside each view; importing sqlglot costs 0.1 s

    report_progress(progress, VIEWS, 0, len(built.views))
    rendered: list[list[Any]] = []  # rendered_view's new rows, written in one statement (48 took 0.2 s)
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
                    # its columns as its query over the relations created before it (empty tables, views),
                    # not over their chains inlined, which DuckDB would bind once more for every table;
                    # `where false`, not `limit 0`: the optimizer drops the whole plan at once instead of
                    # optimizing every CTE of it first (a third of a second for a dataset's chain)
                    empty = view.resolve(lambda ref: built.by_name[ref].qualified if ref in built.by_name else ref)
                    con.execute(f"create table {view.qualified} as select * from ({empty}) where false")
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
            rendered.append([view.name, schema, kind, view.sql,
                             hashlib.blake2b(view.sql.encode(), digest_size=8).hexdigest(), fp, dhash, version,
                             sqlglot_version])
            report.created.append(view.name)
            report_progress(progress, VIEWS, i + 1, len(built.views))
        if rendered:
            con.execute("insert or replace into rendered_view values "
                        + ", ".join(["(?, ?, ?, ?, ?, ?, ?, ?, ?, current_timestamp)"] * len(rendered)),
                        [value for row in rendered for value in row])
        for view in built.views:  # a match that left the database leaves nothing behind
            if built.kind(view) == "table" and view.name not in foreign and _has_orphans(con, view):
                con.execute(f"delete from {view.qualified} where log_id not in (select log_id from log)")
                con.execute("delete from built_log where name = ? and log_id not in (select log_id from log)",
                            [view.name])
        if isinstance(domain, Domain):
            record_domain(con, domain)
        con.execute("commit")
    except BaseException:
        con.execute("rollback")
        raise
    report_progress(progress, VIEWS, len(built.views), len(built.views))


def _has_orphans(con: duckdb.DuckDBPyConnection, view: RenderedView) -> bool:
    """Whether the table (or built_log) keeps rows of a match no longer loaded. Asked before deleting them: a
    delete that removes nothing still rewrites the file, and a read must leave it byte for byte as it was."""
    return con.execute(
        f"""select exists (select 1 from {view.qualified} where log_id not in (select log_id from log))
            or exists (select 1 from built_log where name = ? and log_id not in (select log_id from log))""",
        [view.name],
    ).fetchone()[0]


def _fill(con: duckdb.DuckDBPyConnection, built: Plan, tables: list[RenderedView], report: BuildReport,
          progress: Optional[Progress], only: set[str] | None) -> None:
    """Build every table's missing matches (of `only`, when given), one match (one transaction) at a time."""
    lacking = {t.name: [(log, at) for log, at in _missing_logs(con, t.name, built.fingerprints[t.name])
                        if only is None or log in only] for t in tables}
    logs: dict[str, Any] = {}
    for rows in lacking.values():
        logs.update(rows)
    lacking_ids = {name: {log for log, _ in rows} for name, rows in lacking.items()}
    ordered = [l for l, _ in con.execute("select log_id, stem from log order by stem, log_id").fetchall() if l in logs]
    due = {log_id: [t.name for t in tables if log_id in lacking_ids[t.name]] for log_id in ordered}
    chains = {log_id: _chain(built, names) for log_id, names in due.items()}
    totals: dict[str, int | None] = {}
    for view in built.views:  # every view's stage in creation order, with the matches that compute it
        n = sum(view.name in chain for chain in chains.values())
        if n:
            totals[view.name] = n
    if ordered:
        totals[COMMIT] = len(ordered)
    steps = Steps(con, progress, totals)

    def one_done(name: str, rows: int) -> None:
        report.matches[name] = report.matches.get(name, 0) + 1
        report.rows[name] = report.rows.get(name, 0) + rows

    with db.settings(con, preserve_insertion_order=False):  # row order means nothing here: write in parallel
        for log_id in ordered:
            _build_match(con, built, log_id, logs[log_id], due[log_id], chains[log_id], steps, one_done)


def _chain(built: Plan, due: list[str]) -> list[str]:
    """The views one match's build of the tables in `due` computes, in creation order: the tables and every
    per-match view they read that is not a table already fresh for the match."""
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
    return [v.name for v in built.views if v.name in needed]


def _build_match(con: duckdb.DuckDBPyConnection, built: Plan, log_id: str, ingested_at: Any,
                 due: list[str], order: list[str], steps: Steps, on_done: Callable[[str, int], None]) -> None:
    """One match's rows of the tables in `due`, each view of `order` (their chain) computed once, in one
    transaction; each view is one query and one step of its stage (a table's rows go straight into it), the
    commit one of "commit"."""
    views = built.by_name
    targets = set(due)
    needed = set(order)
    consumers = {n: sum(1 for m in order if n in views[m].refs) for n in order}
    lit = _literal(log_id)

    def resolve(ref: str) -> str:
        if ref in needed and ref not in targets:
            return f'temp.main."{_TEMP}{ref}"'
        if ref in RAW_TABLES or ref in built.per_log:  # raw rows, or a table's rows of this match (fresh or new)
            return f"(select * from {views[ref].qualified if ref in views else ref} where log_id = {lit})"
        return views[ref].qualified if ref in views else ref

    con.execute("begin transaction")
    try:
        for name in order:
            view = views[name]
            try:
                if name in targets:  # its rows go straight into the table, where the views after it read them
                    con.execute(f"delete from {view.qualified} where log_id = ?", [log_id])
                    inserted = steps.run(name, f"insert into {view.qualified} by name {view.resolve(resolve)}")
                    rows = inserted.fetchone()[0]
                else:
                    steps.run(name, f'create or replace temp table "{_TEMP}{name}" as {view.resolve(resolve)}')
            except duckdb.Error as error:
                raise ViewError(f"view {name}, match {log_id}: {error}") from error
            for ref in view.refs:
                if ref in consumers:
                    consumers[ref] -= 1
                    if consumers[ref] == 0 and ref not in targets:
                        con.execute(f'drop table temp.main."{_TEMP}{ref}"')
            if name in targets:
                con.execute("delete from built_log where name = ? and log_id = ?", [name, log_id])
                con.execute("insert into built_log values (?, ?, ?, ?, ?, current_timestamp)",
                            [name, log_id, ingested_at, built.fingerprints[name], rows])
                on_done(name, rows)
        steps.run(COMMIT, "commit")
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
