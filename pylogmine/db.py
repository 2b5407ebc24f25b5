"""Connecting to a pylogmine database, the settings every connection runs under, and its schema.

Files are written with storage_compatibility_version 'v1.5.0' so the duckdb CLI from PyPI (1.5.x) opens
them; the migrations in migrations/ run in order, each in one transaction, and `schema_version` records
which ran so an old file is migrated forward and a newer one is refused instead of misread.

Every connection is opened the same way (`duckdb_connection`): DuckDB never installs or loads an extension
by itself (a `--db md:x` or `s3://...` would otherwise reach the network), its memory is capped
(`memory_limit`: PYLOGMINE_MEMORY_LIMIT, default half the machine's memory and at most 8 GB) and it spills
into this process's folder of the system temp directory (pylogmine.spill: removed on any exit; DuckDB's default
is `.tmp` in the working directory). A command that reads only its database opens every connection without
access to other files (`set_external_access`). A command that only reads opens a file it may not write read-only
(`connect_reading`), so reads work on a write-protected file or folder. Code that changes a setting for one
step does it with `settings(...)`, which puts back what it changed, also after a failure.
"""

from __future__ import annotations

import os
import re
import weakref
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import duckdb

from .errors import DatabaseError, OptionError, SchemaError
from .resources import migrations_dir
from .spill import spill_folder

STORAGE_COMPATIBILITY = "v1.5.0"
_MIGRATION_NAME = re.compile(r"^(\d{4})_([a-z0-9_]+)\.sql$")

#: the environment variable that overrides the default memory cap of every connection, e.g. "2GB"
MEMORY_LIMIT_ENV = "PYLOGMINE_MEMORY_LIMIT"
#: the default cap: half the machine's memory, at most this
MAX_DEFAULT_MEMORY = 8 * 1024**3
_MEMORY = re.compile(r"^\s*\d+(\.\d+)?\s*(b|kb|mb|gb|tb|kib|mib|gib|tib)\s*$", re.IGNORECASE)
_SETTING_NAME = re.compile(r"^[a-z_]+$")
_IDENTIFIER = re.compile(r"^\w+$")
#: a location with a scheme (md:, s3://, https://, ...) needs an extension and the network: never a pylogmine file
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]+:")
_OTHER_FORMATS = {".sqlite", ".sqlite3", ".db3", ".parquet", ".csv", ".json", ".jsonl"}
#: bytes 8-11 of every DuckDB database file
_DUCKDB_MAGIC = b"DUCK"
_memory_override: str | None = None
#: whether the connections opened from now on may read and write files besides their database (set_external_access)
_external_access = True
#: every connection this process opened and has not dropped: what Ctrl-C interrupts
_open: "weakref.WeakSet[duckdb.DuckDBPyConnection]" = weakref.WeakSet()


def set_memory_limit(limit: str | None) -> None:
    """Cap the memory of the connections opened from now on (None: back to the environment or the default)."""
    global _memory_override
    if limit is not None and not _MEMORY.match(limit):
        raise OptionError(f"memory limit {limit!r}: give a size such as 2GB or 512MB")
    _memory_override = limit


def set_external_access(allowed: bool) -> None:
    """Let the connections opened from now on read and write files besides their database and spill folder
    (DuckDB's enable_external_access), or not. A command that reads only its database turns it off, so that no
    SQL it runs, a domain expression that got past the checks included, can read or write any other file."""
    global _external_access
    _external_access = allowed


def chosen_memory_limit() -> str | None:
    """The cap the user chose (--memory-limit, else PYLOGMINE_MEMORY_LIMIT), or None for the default."""
    return _memory_override or os.environ.get(MEMORY_LIMIT_ENV) or None


def memory_limit() -> str:
    """The memory cap for a new connection, as DuckDB reads it."""
    chosen = chosen_memory_limit()
    if chosen:
        if not _MEMORY.match(chosen):
            raise OptionError(f"{MEMORY_LIMIT_ENV}={chosen!r}: give a size such as 2GB or 512MB")
        return chosen.strip()
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        physical = 2 * MAX_DEFAULT_MEMORY
    return f"{min(MAX_DEFAULT_MEMORY, physical // 2) // 1024**2}MB"


#: what `release_memory` lowers the cap to for a moment
_RELEASE_LIMIT = "1MB"


def release_memory(con: duckdb.DuckDBPyConnection) -> None:
    """Hand back what DuckDB keeps between queries (its cache of table blocks; a temp table's blocks go to the
    spill folder) and the C heap's free pages, before a long stretch of work outside DuckDB.

    DuckDB has no statement that drops its cache: lowering memory_limit evicts it, then the cap goes back. DuckDB
    shows a cap cut to one decimal (1500MB reads back as 1.3 GiB, and 1.3 GiB as 1.2 GiB), so it is put back as the
    string the connection was opened with (`memory_limit()`) when that is what it shows, else as the middle of what
    the shown figure stands for (1.35 GiB: off by at most half its last digit, and shown as before).
    """
    import ctypes
    import ctypes.util
    import gc

    def shown() -> str:
        return str(con.execute("select current_setting('memory_limit')").fetchone()[0])

    before = shown()
    try:
        con.execute(f"set memory_limit = {_literal(_RELEASE_LIMIT)}")
    except duckdb.Error:  # more than that is pinned: nothing to evict
        pass
    finally:
        for value in (memory_limit(), _middle(before)):
            con.execute(f"set memory_limit = {_literal(value)}")
            if shown() == before:
                break
    gc.collect()
    libc = ctypes.util.find_library("c")
    trim = getattr(ctypes.CDLL(libc), "malloc_trim", None) if libc else None
    if trim is not None:  # glibc: give the heap's free pages back to the system (numpy and pandas churn it)
        trim(0)


def _middle(shown: str) -> str:
    """The middle of the sizes DuckDB shows as `shown` ("1.3 GiB" -> "1.35GiB"), or `shown` when it is no size."""
    match = re.fullmatch(r"(\d+)(?:\.(\d+))?\s*([A-Za-z]+)", shown.strip())
    if not match:
        return shown
    digits = len(match.group(2) or "")
    value = float(f"{match.group(1)}.{match.group(2) or 0}") + 0.5 * 10 ** -digits
    return f"{value:.{digits + 1}f}{match.group(3)}"


def duckdb_connection(database: str | None = ":memory:", **config: object) -> duckdb.DuckDBPyConnection:
    """A DuckDB connection with pylogmine's base settings (no extension autoload, memory cap, spill folder, and no
    access to other files when the command reads only its database). None: an in-memory one the caller attaches
    its database to first, then calls `close_files`."""
    base: dict[str, object] = {
        "autoinstall_known_extensions": False,
        "autoload_known_extensions": False,
        "memory_limit": memory_limit(),
        "temp_directory": str(spill_folder()),
    }
    base.update(config)
    con = duckdb.connect(database or ":memory:", config=base)
    _open.add(con)
    con.execute("set enable_progress_bar = false")  # commands draw their own progress; stdout may be JSON or CSV
    if database == ":memory:" and not _external_access:
        close_files(con)
    return con


def close_files(con: duckdb.DuckDBPyConnection) -> None:
    """Turn off the connection's access to files other than its databases and spill folder, for good (DuckDB
    refuses to turn it back on), when the command reads only its database (`set_external_access`). After the
    attach: attaching the database file is itself a file access."""
    if not _external_access:
        con.execute("set enable_external_access = false")


def interrupt_all() -> None:
    """Stop the query each open connection is running (Ctrl-C, SIGTERM: DuckDB does not watch for them itself)."""
    try:
        connections = list(_open)
    except RuntimeError:  # the main thread opened or dropped one meanwhile: the caller tries again
        return
    for con in connections:
        try:
            con.interrupt()
        except duckdb.Error:  # closed meanwhile
            pass


def _literal(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    return "'" + str(value).replace("'", "''") + "'"


@contextmanager
def settings(con: duckdb.DuckDBPyConnection, **values: object) -> Iterator[duckdb.DuckDBPyConnection]:
    """Set DuckDB settings for the block and put back what each was, also when the block fails.

    A value of None leaves that setting alone, so callers pass optional options (``threads=threads``) as they are.
    """
    before: dict[str, object] = {}
    try:
        for name, value in values.items():
            if value is None:
                continue
            if not _SETTING_NAME.match(name):
                raise ValueError(f"not a DuckDB setting name: {name!r}")
            before[name] = con.execute(f"select current_setting('{name}')").fetchone()[0]
            con.execute(f"set {name} = {_literal(value)}")
        yield con
    finally:
        for name, value in reversed(list(before.items())):
            con.execute(f"set {name} = {_literal(value)}")


def identifier(name: str, what: str = "name", dotted: bool = True) -> str:
    """A user's table, view or schema name as a quoted SQL identifier; a name with a part that is not a plain
    identifier (letters, digits, underscores; with `dotted`, dots between schema and table) is refused, never
    pasted into SQL."""
    parts = str(name).split(".") if dotted else [str(name)]
    if not all(_IDENTIFIER.match(part) for part in parts):
        dots = " (and dots between a schema and a table)" if dotted else ""
        raise OptionError(f"{what} {name!r}: use letters, digits and underscores{dots}")
    return ".".join(f'"{part}"' for part in parts)


def check_location(path: str | Path) -> Path:
    """Refuse, before DuckDB sees it, a location that is not a local DuckDB file: a URL or an other format."""
    text = str(path)
    if _SCHEME.match(text) and not re.match(r"^[A-Za-z]:[\\/]", text):
        raise DatabaseError(f"{text}: a database is a local .duckdb file, not a URL or a remote location")
    path = Path(path)
    if path.suffix.lower() in _OTHER_FORMATS:
        raise DatabaseError(f"{path}: a database is a DuckDB file, not {path.suffix} (give a .duckdb path)")
    if path.is_dir():
        raise DatabaseError(f"{path}: is a folder, not a database file")
    if path.is_file() and path.stat().st_size > 0:
        try:
            with path.open("rb") as handle:
                head = handle.read(12)
        except OSError as error:
            raise DatabaseError(f"{path}: {error.strerror or error}") from error
        if head[8:12] != _DUCKDB_MAGIC:
            raise DatabaseError(f"{path}: not a DuckDB database")
    return path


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
    if path is not None and str(path) == ":memory:":
        path = None
    if path is not None:
        path = check_location(path)
        if not read_only:
            _check_writable(path)
    con = duckdb_connection(None)
    name = "memory"
    if path is not None:
        name = re.sub(r"\W", "_", path.stem) or "db"
        options = []
        if read_only:
            options.append("read_only")
        elif not path.exists():
            options.append(f"storage_version '{STORAGE_COMPATIBILITY}'")
        suffix = f" ({', '.join(options)})" if options else ""
        try:
            con.execute(f"attach {_literal(str(path))} as \"{name}\"{suffix}")
        except duckdb.Error as error:
            con.close()
            raise DatabaseError(f"{path}: {_first_line(error)}") from error
        con.execute(f'use "{name}"')
    close_files(con)
    if read_only:
        check_version(con)
    else:
        migrate(con)
    con.complete()  # a fetchone() above leaves its result open, and DuckDB 2 then refuses con.sql(...)
    return con


def writable(path: str | Path) -> bool:
    """Whether this process may write the database: the file, and its folder (DuckDB writes `<file>.wal` there
    and removes it at each checkpoint)."""
    path = Path(path)
    return os.access(path, os.W_OK) and os.access(path.parent, os.W_OK | os.X_OK)


def _check_writable(path: Path) -> None:
    if path.exists() and not os.access(path, os.W_OK):
        raise DatabaseError(f"{path}: the database is read-only (this command writes to it)")
    if path.parent.is_dir() and not os.access(path.parent, os.W_OK | os.X_OK):
        what = "writes to the database" if path.exists() else "creates the database"
        raise DatabaseError(f"{path}: its folder is read-only (this command {what}, and DuckDB keeps "
                            f"{path.name}.wal beside it)")


def reads_only(path: str | Path) -> bool:
    """Whether a command that only reads must open this file read-only: it exists and this process may not write it."""
    return Path(path).exists() and not writable(path)


def connect_reading(path: str | Path) -> duckdb.DuckDBPyConnection:
    """A database for a command that only reads: read-write when this process may write it (a read may build
    a view first), read-only when it may not, where a view that needs a build is refused with the command."""
    return connect(path, read_only=reads_only(path))


def is_read_only(con: duckdb.DuckDBPyConnection) -> bool:
    """Whether the connection's current database is attached read-only."""
    rows = con.execute("select readonly from duckdb_databases() where database_name = current_database()").fetchall()
    return bool(rows and rows[0][0])


def database_path(con: duckdb.DuckDBPyConnection) -> str | None:
    """The file of the connection's current database (None in memory)."""
    rows = con.execute("select path from duckdb_databases() where database_name = current_database()").fetchall()
    return rows[0][0] if rows and rows[0][0] else None


def _first_line(error: BaseException) -> str:
    """DuckDB's message without its type prefix and the lines it adds under it."""
    text = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    return re.sub(r"^(IO|Binder|Catalog|Invalid Input|Conversion|Parser|Permission) Error: ", "", text)


def check_version(con: duckdb.DuckDBPyConnection) -> None:
    """A database opened read-only cannot be migrated: refuse one whose schema is not this pylogmine's."""
    known, version = len(migrations()), current_version(con)
    if version != known:
        newer = "newer than this pylogmine knows: upgrade pylogmine" if version > known else "older: open it " \
            "once writable (any pylogmine command that writes) to migrate it"
        raise SchemaError(f"this database has schema version {version} and this pylogmine {known} ({newer})")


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
