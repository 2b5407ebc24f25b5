"""The DuckDB session the counting runs in, and the shared SQL it reads from sql/sequences/."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Iterator

import duckdb

from .. import db, views

#: DuckDB's own memory cap for a file-mode counting run unless the user chose one (pylogmine.db): with Python's
#: share it keeps the whole command under 4 GB RSS, and past it DuckDB spills to disk instead of failing.
MEMORY_LIMIT = "3GB"


@contextmanager
def tuned(con: duckdb.DuckDBPyConnection, threads: int | None = None) -> Iterator[duckdb.DuckDBPyConnection]:
    """Settings that make the bulk aggregates fast (insertion order is never needed: results are sorted) for one
    counting or export on a user's connection; afterwards drop its work tables and put the settings back."""
    with db.settings(con, preserve_insertion_order=False, threads=threads):
        try:
            yield con
        finally:
            drop_work_tables(con)


def drop_work_tables(con: duckdb.DuckDBPyConnection) -> None:
    """Drop every temporary table counting made (they are all named _mine...), from a user's session."""
    names = [r[0] for r in con.execute(
        "select table_name from duckdb_tables() where temporary and starts_with(table_name, '_mine')"
    ).fetchall()]
    for name in names:
        con.execute(f'drop table if exists temp."{name}"')


def private_connection(memory_limit: str | None = None) -> duckdb.DuckDBPyConnection:
    """A private in-memory database with pylogmine's base settings: its spill files go to the process's own folder
    in the system temp directory (removed at exit, Ctrl-C included), never to `.tmp` of the working directory."""
    limit = memory_limit or (db.memory_limit() if db.chosen_memory_limit() else MEMORY_LIMIT)
    return db.duckdb_connection(memory_limit=limit)


def close_private(con: duckdb.DuckDBPyConnection) -> None:
    """Close a private_connection."""
    con.close()


@contextmanager
def mining_connection(threads: int | None = None) -> Iterator[duckdb.DuckDBPyConnection]:
    """A private in-memory database for file mode (private_connection), tuned for counting."""
    con = private_connection()
    try:
        with tuned(con, threads):
            yield con
    finally:
        close_private(con)


def render_with(name: str, domain: dict[str, Any], relations: dict[str, str]) -> str:
    """A view file's SQL with some of its `ref()`s pointed at other relations.

    Counting reuses the views' own SQL on a selection (one team's commands, a taxonomy read from a file) instead of
    restating it, so the database's views and what `mine` counts cannot drift apart. A ref() not redirected names
    the relation as the database keeps it (`internal.x` for a helper out of main).
    """
    # the catalog of `domain` itself: for a plain mapping (the closure's {}) the shipped domain file is never loaded
    template = views._environment().from_string(views.catalog(domain)[name].path.read_text())

    def ref(target: str) -> str:
        return relations[target] if target in relations else views.qualified(target)

    return template.render(ref=ref, domain=domain, params={}).strip()


def closure_sql(edges: str) -> str:
    """sql/sequences/taxonomy_closure.sql over the (child, parent) relation `edges`."""
    return render_with("taxonomy_closure", {}, {"taxonomy_edge": edges})
