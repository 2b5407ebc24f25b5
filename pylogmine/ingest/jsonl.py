"""The domain-neutral line format (thesis Appendix A): one JSON object per line.

Every record has `TimeStamp` (milliseconds: cycle x step_ms) and `RecordType`. The three record types of
the thesis carry the rows of the three core tables: `EnvState` (env_state), `AgentState` (agent_state),
`AgentAction` (agent_action). Three more let a file carry a whole match, so rcg+rcl -> jsonl -> tables
gives identical rows: `Log` (the first line: the match, `StepMs`), `PlayerType`, and `Event` (`Table`:
referee_event or team_event). Every other key is a column of the record's table, by name. A second
domain writes the same keys from its own logs and loads through the same path.
"""

from __future__ import annotations

import gzip
import hashlib
from pathlib import Path

import duckdb

from .result import TABLES, IngestResult
from .source import LogFormatError, read_source, stage_lines

STEP_MS = 100
RECORD_TABLES = {
    "EnvState": "env_state",
    "AgentState": "agent_state",
    "AgentAction": "agent_action",
    "PlayerType": "player_type",
}
EVENT_TABLES = ("referee_event", "team_event")
LOG_KEYS_SKIPPED = {"log_id", "jsonl_file", "ingested_at"}


def _columns(con: duckdb.DuckDBPyConnection, table: str) -> list[tuple[str, str]]:
    """A table's stored columns (generated ones are derived, not carried)."""
    rows = con.execute(
        """
        select column_name, data_type from duckdb_columns()
        where table_name = ? and schema_name = 'main' and database_name = current_database() and not (column_name like 'is\\_%' escape '\\' and ? = 'agent_state')
        order by column_index
        """,
        [table, table],
    ).fetchall()
    return [(n, t) for n, t in rows if n != "log_id"]


def export_jsonl(con: duckdb.DuckDBPyConnection, log_id: str, out: Path) -> int:
    """Write one match as JSONL (gzip when the name ends in .gz); return the number of records."""
    out.parent.mkdir(parents=True, exist_ok=True)
    parts = []
    log_cols = [n for n, _ in _columns(con, "log") if n not in LOG_KEYS_SKIPPED]
    parts.append(
        f"select -1 as ts, -1 as st, 0 as kind, 0 as k1, 0 as k2, "
        f"to_json(struct_pack(\"TimeStamp\" := 0, \"RecordType\" := 'Log', \"StepMs\" := {STEP_MS}, "
        f"\"LogId\" := log_id, {', '.join(f'{c} := {c}' for c in log_cols)})) as line from log where log_id = $log_id"
    )
    for order, (record, table) in enumerate(RECORD_TABLES.items(), start=1):
        cols = [n for n, _ in _columns(con, table)]
        has_time = "cycle" in cols
        ts = f"cycle::bigint * {STEP_MS}" if has_time else "0"
        keys = [c for c in cols if c != "cycle"]
        sort = ("coalesce(stopped, 0)" if "stopped" in cols else "0",
                "line_no" if "line_no" in cols else "id" if "id" in cols else "0",
                "cmd_index" if "cmd_index" in cols else ("unum + (side = 'r')::int * 100" if table == "agent_state" else "0"))
        parts.append(
            f"select {ts if has_time else -1} as ts, {sort[0]} as st, {order} as kind, {sort[1]} as k1, {sort[2]} as k2, "
            f"to_json(struct_pack(\"TimeStamp\" := {ts}, \"RecordType\" := '{record}', "
            f"{', '.join(f'{c} := {c}' for c in keys)})) from {table} where log_id = $log_id"
        )
    for table in EVENT_TABLES:
        cols = [n for n, _ in _columns(con, table)]
        keys = [c for c in cols if c != "cycle"]
        parts.append(
            f"select cycle::bigint * {STEP_MS}, {'stopped' if 'stopped' in cols else 0}, 9, line_no, 0, "
            f"to_json(struct_pack(\"TimeStamp\" := cycle::bigint * {STEP_MS}, \"RecordType\" := 'Event', "
            f"\"Table\" := '{table}', {', '.join(f'{c} := {c}' for c in keys)})) from {table} where log_id = $log_id"
        )
    query = "select line from (" + " union all ".join(parts) + ") order by ts, st, kind, k1, k2"
    lines = [row[0] for row in con.execute(query, {"log_id": log_id}).fetchall()]
    text = "\n".join(lines) + "\n"
    if out.name.endswith(".gz"):
        with gzip.open(out, "wt", encoding="utf-8", compresslevel=6) as handle:
            handle.write(text)
    else:
        out.write_text(text, encoding="utf-8")
    return len(lines)


def ingest_jsonl(con: duckdb.DuckDBPyConnection, stem: str, path: Path, replace: bool = False) -> IngestResult:
    """Load one JSONL match in one transaction; errors name the file and line."""

    source = read_source(path)
    stage_lines(con, source, "_jsonl_line", temp=True)
    try:
        bad = con.execute(
            """
            select line_no, case
                when not json_valid(line) or json_type(line::json) <> 'OBJECT' then 'not a JSON object'
                when line::json->>'RecordType' is null then 'no RecordType'
                when line::json->>'RecordType' not in ('Log', 'EnvState', 'AgentState', 'AgentAction', 'PlayerType', 'Event')
                    then 'unknown RecordType ' || (line::json->>'RecordType')
                when try_cast(line::json->>'TimeStamp' as bigint) is null then 'no numeric TimeStamp'
            end as reason
            from _jsonl_line where reason is not null order by line_no limit 1
            """
        ).fetchall()
        if bad:
            raise LogFormatError(path, bad[0][0], bad[0][1])
        con.execute("create or replace temp table _jsonl as select line_no, line::json as j from _jsonl_line")
        header = con.execute(
            "select j->>'LogId', coalesce(try_cast(j->>'StepMs' as integer), ?) from _jsonl where j->>'RecordType' = 'Log' limit 1",
            [STEP_MS],
        ).fetchone()
        log_id = header[0] if header and header[0] else hashlib.blake2b(source.digest.encode(), digest_size=8).hexdigest()
        step = header[1] if header else STEP_MS
        result = IngestResult(stem, log_id, "loaded", [str(path)], [])
        if con.execute("select count(*) from log where log_id = ?", [log_id]).fetchone()[0]:
            if not replace:
                result.status = "already loaded"
                return result
            result.status = "replaced"
        con.execute("begin transaction")
        try:
            if result.status == "replaced":
                for table in TABLES:
                    con.execute(f"delete from {table} where log_id = ?", [log_id])
            _insert_log(con, log_id, stem, path)
            for record, table in RECORD_TABLES.items():
                _insert_records(con, path, table, f"j->>'RecordType' = '{record}'", log_id, step)
            for table in EVENT_TABLES:
                _insert_records(con, path, table, f"j->>'RecordType' = 'Event' and j->>'Table' = '{table}'", log_id, step)
            con.execute("commit")
        except Exception:
            con.execute("rollback")
            raise
    finally:
        con.execute("drop table if exists _jsonl_line")
        con.execute("drop table if exists _jsonl")
    for table in TABLES:
        result.rows[table] = con.execute(f"select count(*) from {table} where log_id = ?", [log_id]).fetchone()[0]
    return result


def _insert_log(con: duckdb.DuckDBPyConnection, log_id: str, stem: str, path: Path) -> None:
    cols = [(n, t) for n, t in _columns(con, "log") if n not in LOG_KEYS_SKIPPED]
    values = ", ".join(f"cast(j->>'{n}' as {t}) as {n}" if t != "JSON" else f"j->'{n}' as {n}" for n, t in cols
                       if n != "stem")
    con.execute(
        f"""
        insert into log by name
        select $log_id as log_id, $stem as stem, $file as jsonl_file, current_timestamp as ingested_at, {values}
        from (select j from _jsonl where j->>'RecordType' = 'Log' limit 1)
        union all
        select $log_id, $stem, $file, current_timestamp, {', '.join('null' for n, _ in cols if n != 'stem')}
        where not exists (select 1 from _jsonl where j->>'RecordType' = 'Log')
        """,
        {"log_id": log_id, "stem": stem, "file": str(path)},
    )


def _insert_records(con: duckdb.DuckDBPyConnection, path: Path, table: str, where: str, log_id: str, step: int) -> None:
    cols = _columns(con, table)
    exprs = []
    for name, dtype in cols:
        if name == "cycle":
            exprs.append(f"(cast(j->>'TimeStamp' as bigint) // {step})::integer as cycle")
        elif dtype == "JSON":
            exprs.append(f"j->'{name}' as {name}")
        else:
            exprs.append(f"cast(j->>'{name}' as {dtype}) as {name}")
    try:
        con.execute(
            f"insert into {table} by name select $log_id as log_id, {', '.join(exprs)} from _jsonl where {where} order by line_no",
            {"log_id": log_id},
        )
    except duckdb.Error as error:
        first = con.execute(f"select min(line_no) from _jsonl where {where}").fetchone()[0]
        raise LogFormatError(path, first, f"{table} records do not fit the table ({error})") from error
