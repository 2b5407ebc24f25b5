"""The domain a database was built from, kept in it (table build_domain).

A database built with `--domain my.toml` and later opened without `--domain` must render the same views, not the
shipped robocup ones: otherwise the next command would rebuild (or call stale) every view. A shipped domain is kept
by name, so an upgraded package's version of it is used; any other file by its checked content, so the database
still works when the file has moved or changed.
"""

from __future__ import annotations

import json
from pathlib import Path

import duckdb

from ..resources import domains_dir
from . import load
from .model import Domain


def _shipped_name(domain: Domain) -> str | None:
    path = Path(domain.path)
    return path.stem if path.parent.resolve() == domains_dir().resolve() else None


def _kept(con: duckdb.DuckDBPyConnection) -> bool:
    """Whether the database has the table (a connection a caller opened without pylogmine's migrations may not)."""
    return con.execute(
        "select count(*) from duckdb_tables() where database_name = current_database() and schema_name = 'main' "
        "and table_name = 'build_domain'"
    ).fetchone()[0] > 0


def record_domain(con: duckdb.DuckDBPyConnection, domain: Domain) -> None:
    """Keep `domain` as the one the database's views are rendered from (inside the build's transaction)."""
    if not _kept(con):
        return
    row = [_shipped_name(domain), str(Path(domain.path).resolve()), domain.sha256,
           json.dumps(dict(domain.sections), default=str)]
    kept = con.execute("select shipped, path, sha256, sections from build_domain").fetchall()
    if kept == [tuple(row)]:
        return  # unchanged: a command that only reads leaves the file byte for byte as it was
    con.execute("delete from build_domain")
    con.execute("insert into build_domain values (?, ?, ?, ?, now())", row)


def stored_domain(con: duckdb.DuckDBPyConnection) -> Domain | None:
    """The domain the database was last built from, or None when it was never built (or predates the table)."""
    row = con.execute("select shipped, path, sha256, sections from build_domain").fetchone() if _kept(con) else None
    if row is None:
        return None
    shipped, path, sha256, sections = row
    if shipped is not None:
        return load.load_domain(shipped)
    return load.build_domain(json.loads(sections), Path(path), sha256)


def database_domain(con: duckdb.DuckDBPyConnection, domain: str | Path | Domain | None = None) -> Domain:
    """The domain a command on this database uses: the one asked for, else the one it was built from, else
    the shipped default."""
    if domain is not None:
        return load.load_domain(domain)
    return stored_domain(con) or load.load_domain()
