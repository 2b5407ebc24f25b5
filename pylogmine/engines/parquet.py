"""Raw tables out of DuckDB as Parquet, partitioned by log_id: the input of the Spark runner.

Each table is a folder `<out>/<table>/`; a table with a log_id column and rows is written as Hive partitions
`log_id=<id>/` (each match one folder, so an archive grows by adding folders), any other as one file. The column
names and DuckDB types are kept in `<out>/_schema.json`: a partition column comes back from the folder name as a
string at the end of the row, and the reader puts it back in its place with its type.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import duckdb

from ..errors import InputError

#: the tables ingest fills and the result tables the summary views read: what the views reference
RAW_TABLES: tuple[str, ...] = (
    "log", "player_type", "env_state", "agent_state", "agent_action", "referee_event", "team_event",
    "summary_run", "summary_element", "summary_tuple",
)

SCHEMA_FILE = "_schema.json"


@dataclass(frozen=True)
class Exported:
    table: str
    rows: int
    partitioned: bool
    seconds: float


def _quote(path: Path) -> str:
    return "'" + str(path).replace("'", "''") + "'"


def export_parquet(con: duckdb.DuckDBPyConnection, out: Path, tables: tuple[str, ...] = RAW_TABLES) -> list[Exported]:
    """Write each table under `out` (replacing what a previous export wrote there) and the schema file."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    schema: dict[str, list[list[str]]] = {}
    done = []
    for table in tables:
        columns = con.execute(
            "select column_name, data_type from information_schema.columns "
            "where table_schema = 'main' and table_name = ? order by ordinal_position",
            [table],
        ).fetchall()
        if not columns:
            raise InputError(f"{table}: no such table in the database (is it a pylogmine database?)")
        schema[table] = [[name, kind] for name, kind in columns]
        started = time.perf_counter()
        rows = con.execute(f'select count(*) from main."{table}"').fetchone()[0]
        folder = out / table
        if folder.exists():
            shutil.rmtree(folder)
        partitioned = rows > 0 and any(name == "log_id" for name, _ in columns)
        if partitioned:
            con.execute(
                f'copy main."{table}" to {_quote(folder)} (format parquet, partition_by (log_id))'
            )
        else:
            folder.mkdir()
            con.execute(f'copy main."{table}" to {_quote(folder / "data.parquet")} (format parquet)')
        done.append(Exported(table, rows, partitioned, time.perf_counter() - started))
    (out / SCHEMA_FILE).write_text(json.dumps(schema, indent=1) + "\n")
    return done


def read_schema(folder: Path) -> dict[str, list[tuple[str, str]]]:
    """The column names and DuckDB types export_parquet wrote beside the tables."""
    path = Path(folder) / SCHEMA_FILE
    if not path.is_file():
        raise InputError(f"{path}: missing; is {folder} a folder written by `pylogmine export-parquet`?")
    try:
        raw = json.loads(path.read_text())
        return {table: [(str(n), str(t)) for n, t in cols] for table, cols in raw.items()}
    except (ValueError, TypeError, AttributeError) as error:
        raise InputError(f"{path}: not a schema file ({error})") from error
