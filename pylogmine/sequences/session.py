"""The DuckDB session the counting runs in, and the shared SQL it reads from sql/sequences/."""

from __future__ import annotations

import shutil
import tempfile
import weakref
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import duckdb

from .. import views

#: DuckDB's own memory cap for a counting run: with Python's share it keeps the whole command under 4 GB RSS, and
#: past it DuckDB spills to disk instead of failing.
MEMORY_LIMIT = "3GB"


def tune(con: duckdb.DuckDBPyConnection, threads: int | None = None) -> None:
    """Settings that make the bulk aggregates fast: insertion order is never needed (results are sorted)."""
    con.execute("set preserve_insertion_order = false")
    con.execute("set enable_progress_bar = false")
    if threads is not None:
        con.execute(f"set threads = {int(threads)}")


@contextmanager
def tuned(con: duckdb.DuckDBPyConnection, threads: int | None = None) -> Iterator[duckdb.DuckDBPyConnection]:
    """`tune` a user's connection for one counting or export; afterwards drop its work tables and reset it."""
    tune(con, threads)
    try:
        yield con
    finally:
        drop_work_tables(con)
        con.execute("reset preserve_insertion_order")
        con.execute("reset enable_progress_bar")
        if threads is not None:
            con.execute("reset threads")


def drop_work_tables(con: duckdb.DuckDBPyConnection) -> None:
    """Drop every temporary table counting made (they are all named _mine...), from a user's session."""
    names = [r[0] for r in con.execute(
        "select table_name from duckdb_tables() where temporary and starts_with(table_name, '_mine')"
    ).fetchall()]
    for name in names:
        con.execute(f'drop table if exists temp."{name}"')


def private_connection(memory_limit: str = MEMORY_LIMIT) -> duckdb.DuckDBPyConnection:
    """A private in-memory database whose spill files go to a fresh folder of the system's temp directory.

    DuckDB's default for an in-memory database is `.tmp` in the working directory, where a large run left gigabytes
    behind. The folder is removed when the connection is garbage collected or the interpreter exits (also after
    Ctrl-C); `close_private` removes it at once.
    """
    spill = tempfile.mkdtemp(prefix="pylogmine-spill-")
    con = duckdb.connect(":memory:", config={"memory_limit": memory_limit, "temp_directory": spill})
    _SPILL[id(con)] = weakref.finalize(con, shutil.rmtree, spill, True)
    return con


def close_private(con: duckdb.DuckDBPyConnection) -> None:
    """Close a private_connection and remove its spill folder."""
    con.close()
    cleanup = _SPILL.pop(id(con), None)
    if cleanup is not None:
        cleanup()


_SPILL: dict[int, weakref.finalize] = {}


@contextmanager
def mining_connection(threads: int | None = None) -> Iterator[duckdb.DuckDBPyConnection]:
    """A private in-memory database for file mode (private_connection), tuned for counting."""
    con = private_connection()
    try:
        tune(con, threads)
        yield con
    finally:
        close_private(con)


def render_with(name: str, domain: dict[str, Any], relations: dict[str, str]) -> str:
    """A view file's SQL with some of its `ref()`s pointed at other relations.

    Counting reuses the views' own SQL on a selection (one team's commands, a taxonomy read from a file) instead of
    restating it, so the database's views and what `mine` counts cannot drift apart.
    """
    template = views._environment().from_string(views.catalog()[name].path.read_text())
    return template.render(ref=lambda target: relations.get(target, target), domain=domain, params={}).strip()


def closure_sql(edges: str) -> str:
    """sql/sequences/taxonomy_closure.sql over the (child, parent) relation `edges`."""
    return render_with("taxonomy_closure", {}, {"taxonomy_edge": edges})
