"""Connecting to a pylogmine database and bringing its schema up to date.

Files are written with storage_compatibility_version 'v1.5.0' so the duckdb CLI from PyPI (1.5.x) opens
them; the migrations in migrations/ run in order, each in one transaction, and `schema_version` records
which ran so an old file is migrated forward and a newer one is refused instead of misread.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import duckdb

from .errors import SchemaError
from .resources import migrations_dir

STORAGE_COMPATIBILITY = "v1.5.0"
_MIGRATION_NAME = re.compile(r"^(\d{4})_([a-z0-9_]+)\.sql$")


@dataclass(frozen=True)
class Migration:
    version: int
    name: str
    path: Path


def migrations() -> list[Migration]:
    found = []
    for path in sorted(migrations_dir().glob("*.sql")):
        match = _MIGRATION_NAME.match(path.name)
        if not match:
            raise SchemaError(f"{path}: migration files are named NNNN_name.sql")
        found.append(Migration(int(match.group(1)), match.group(2), path))
    versions = [m.version for m in found]
    if versions != list(range(1, len(found) + 1)):
        raise SchemaError(f"migrations must be numbered 0001.. without gaps, found {versions}")
    return found


def connect(path: str | Path | None = None, read_only: bool = False) -> duckdb.DuckDBPyConnection:
    """Open (or create) a database and migrate it to the current schema.

    Row groups keep DuckDB's default size (122,880 rows): 16k-row groups made ingest ~10% slower (more
    compression work) and measured no faster in the perception, goal, dataset and action_symbol views.
    """
    con = duckdb.connect(":memory:")
    name = "memory"
    if path is not None:
        path = Path(path)
        name = re.sub(r"\W", "_", path.stem) or "db"
        options = []
        if read_only:
            options.append("read_only")
        elif not path.exists():
            options.append(f"storage_version '{STORAGE_COMPATIBILITY}'")
        literal = str(path).replace("'", "''")
        suffix = f" ({', '.join(options)})" if options else ""
        con.execute(f"attach '{literal}' as \"{name}\"{suffix}")
        con.execute(f'use "{name}"')
    if not read_only:
        migrate(con)
    return con


def current_version(con: duckdb.DuckDBPyConnection) -> int:
    exists = con.execute(
        "select count(*) from information_schema.tables where table_name = 'schema_version'"
    ).fetchone()[0]
    if not exists:
        return 0
    return con.execute("select coalesce(max(version), 0) from schema_version").fetchone()[0]


def _sqlglot_version() -> str:
    """From the package metadata: importing sqlglot itself costs ~0.1 s that ingest would pay for nothing."""
    from importlib.metadata import version

    return version("sqlglot")


def migrate(con: duckdb.DuckDBPyConnection) -> int:
    """Apply every migration newer than the database's version; return the new version."""
    known = migrations()
    con.execute(
        """
        create table if not exists schema_version (
            version integer primary key,
            name varchar not null,
            applied_at timestamp not null default current_timestamp,
            sqlglot_version varchar not null
        )
        """
    )
    version = current_version(con)
    if version > len(known):
        raise SchemaError(
            f"this database has schema version {version}, newer than this pylogmine knows "
            f"({len(known)}): upgrade pylogmine to open it"
        )
    for migration in known[version:]:
        con.execute("begin transaction")
        try:
            con.execute(migration.path.read_text())
            con.execute(
                "insert into schema_version (version, name, sqlglot_version) values (?, ?, ?)",
                [migration.version, migration.name, _sqlglot_version()],
            )
            con.execute("commit")
        except Exception:
            con.execute("rollback")
            raise
    return len(known)
