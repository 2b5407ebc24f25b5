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
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import duckdb

from .checks import Column, bad_values, first_reason_per_line, shown
from .source import SourceText, report_bad_lines, stage, stage_lines

STAGE = stage("jsonl")

STEP_MS = 100
RECORD_TABLES = {
    "EnvState": "env_state",
    "AgentState": "agent_state",
    "AgentAction": "agent_action",
    "PlayerType": "player_type",
}
EVENT_TABLES = ("referee_event", "team_event")
LOG_KEYS_SKIPPED = {"log_id", "jsonl_file", "ingested_at"}
RECORD_KEYS = {"TimeStamp", "RecordType"}
# keys a record of each type may carry besides its table's columns; `LogId` and `stem` name the match the
# file was exported from and are not used: a match's id is the hash of its content, its stem the file's name
EXTRA_KEYS = {"Log": {"StepMs", "LogId"}, "Event": {"Table"}}
TIMED = ("env_state", "agent_state", "agent_action", "referee_event", "team_event")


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



#: the staged tables' own columns, which no raw table has: the line in the file, the record's TimeStamp as a
#: number, why its numbers could not be read (when every value was read as text) and how many keys it has
STAGED_ONLY = ("jsonl_line", "TimeStamp", "jsonl_reason", "jsonl_keys")
NOT_WRITTEN = "* exclude (" + ", ".join(f'"{c}"' for c in STAGED_ONLY) + ")"
# a JSON true or false as a value: the typed transform would read it as 1 or 0
FLAG = r":\s*(?:true|false)\s*[,}]"


@dataclass
class JsonlInfo:
    """One staged JSONL match: its Log record's columns and where its rows wait."""

    log: dict[str, Any]
    tables: list[str]
    skipped: list[tuple[int, str]]
    kind: str = "jsonl"

    @property
    def teams(self) -> list[str]:
        return [t for t in (self.log.get("team_l"), self.log.get("team_r")) if t is not None]

    def log_row(self, team_l: str | None, team_r: str | None) -> dict[str, Any]:
        """The Log record's columns (the teams too: the rows carry their own team and side)."""
        return dict(self.log)

    def write(self, con: duckdb.DuckDBPyConnection, log_id: str, team_l: str | None, team_r: str | None) -> None:
        # rows carry their own order (line_no, cycle, stopped), as the rcg's and the rcl's do: no sort
        for table in self.tables:
            con.execute(f"insert into {table} by name select $log_id as log_id, {NOT_WRITTEN} "
                        f"from {STAGE}.jsonl_{table}", {"log_id": log_id})


def _carried(schema: dict[str, list[Column]], table: str) -> list[Column]:
    """The columns a record of `table` carries by name (the id, the cycle and derived columns are not carried)."""
    skip = LOG_KEYS_SKIPPED | {"stem"} if table == "log" else {"log_id", "cycle"}
    return [c for c in schema[table] if c.name not in skip and not c.generated]


def _record_columns(schema: dict[str, list[Column]]) -> dict[str, list[Column]]:
    """RecordType -> the columns of its table."""
    out = {record: _carried(schema, table) for record, table in RECORD_TABLES.items()}
    out["Log"] = _carried(schema, "log")
    out["Event"] = [c for t in EVENT_TABLES for c in _carried(schema, t)]
    return out


def _structure(columns: list[Column], typed: bool) -> str:
    """The json_transform structure of one record type: JSON columns as JSON; numbers as DOUBLE when `typed`,
    else (like every other value) as their text, so that a string or an object where a number belongs is
    reported, not read as NULL."""
    number = "DOUBLE" if typed else "VARCHAR"
    kinds = {"TimeStamp": number,
             **{c.name: number if c.numeric else "JSON" if c.type == "JSON" else "VARCHAR" for c in columns}}
    return "{" + ", ".join(f'"{k}": "{v}"' for k, v in kinds.items()) + "}"


def _unknown_keys(con: duckdb.DuckDBPyConnection, allowed: dict[str, set[str]],
                  suspects: list[str]) -> list[tuple[int, str]]:
    """(first line, reason) per key a record of its type does not carry, looked for in the lines of `suspects`
    (queries of line numbers: the lines with more keys than their record's columns, and every line of a type
    read as text, which may lack keys too).

    The suspects share one or a few key lists per type, so grouping them by the list (as its JSON text, which
    tells any two lists apart) leaves a handful of rows to check here.
    """
    if not suspects:
        return []
    rows = con.execute(
        f"""
        select kind[1], to_json(json_keys(line)), min(line_no) from jsonl_kind
        where line_no in ({' union all '.join(suspects)}) group by all
        """
    ).fetchall()
    first: dict[tuple[str, str], int] = {}
    for record, keys, line in rows:
        for key in json.loads(keys):
            first[record, key] = min(line, first.get((record, key), line))
    return [(line, f"unknown key {key} for RecordType {record}") for (record, key), line in first.items()
            if record in allowed and key not in allowed[record]]


def parse_jsonl(con: duckdb.DuckDBPyConnection, source: SourceText, lenient: bool,
                schema: dict[str, list[Column]]) -> JsonlInfo:
    """Check every record and stage typed rows, one table per raw table (jsonl_env_state, ...).

    A line is parsed three times: for its RecordType (as the text is split into lines, and searched for a
    true or false), into the columns of its table, and for the number of its keys (a line with more keys
    than its record's columns is looked at again: a key no record of its type carries is refused by name);
    the values are then checked like an rcg's or an rcl's (`checks.bad_values`).
    """
    skipped: list[tuple[int, str]] = []
    # try(): a line that is not JSON has no RecordType, and is reported as such below, with its number; flag: the
    # line holds a JSON true or false, which the typed transform would take for 1 or 0
    kind = "try(json_extract_string(line, ['RecordType', 'Table'])) as kind"
    stage_lines(con, source, "jsonl_kind", derived=f"{kind}, regexp_matches(line, '{FLAG}') as flag")
    per_record = _record_columns(schema)
    flagged = {r for r, in con.execute("select distinct kind[1] from jsonl_kind where flag and kind[1] is not null")
               .fetchall()}
    allowed = {r: RECORD_KEYS | EXTRA_KEYS.get(r, set()) | {c.name for c in cols} | ({"stem"} if r == "Log" else set())
               for r, cols in per_record.items()}
    header = con.execute(
        "select count(*), min(line_no), arg_min(json_extract_string(line, 'StepMs'), line_no) from jsonl_kind "
        "where kind[1] = 'Log'"
    ).fetchone()
    step = _step_ms(header[2]) if header[0] else STEP_MS
    bad = con.execute(
        f"""
        select line_no, case
            when rt is null and try(json_type(line)) = 'OBJECT' then 'not a JSON object with a RecordType'
            when rt is null then 'not a JSON object'
            when rt not in {tuple(per_record)} then 'unknown RecordType ' || rt
            when rt = 'Event' and coalesce(tbl, '') not in {EVENT_TABLES}
                then 'an Event record names its Table: referee_event or team_event'
            when rt = 'Log' and line_no <> $first_log then 'a second Log record'
            when rt = 'Log' and $step is null then 'StepMs is not a positive number'
        end as reason
        from (select line_no, line, kind[1] as rt, kind[2] as tbl from jsonl_kind) where reason is not null
        """,
        {"first_log": header[1] or 0, "step": step},
    ).fetchall()
    step_ms = step or STEP_MS
    tables = ["log", *RECORD_TABLES.values(), *EVENT_TABLES]
    suspects = []
    for table in tables:
        bad += _stage_table(con, schema, table, step_ms, flagged, suspects)
    bad = _unknown_keys(con, allowed, suspects) + bad  # first: a line with an unknown key is refused for it
    con.execute("drop table jsonl_kind")
    bad = first_reason_per_line(bad)
    report_bad_lines(source, bad, lenient, skipped)
    _drop_lines(con, tables, bad)
    bad = []
    for table in tables:
        bad += bad_values(con, f"jsonl_{table}", schema[table], line="jsonl_line")
    bad += con.execute(
        """
        select max(jsonl_line), 'the same player twice at one time (cycle ' || cycle::bigint || ', stopped '
               || stopped::bigint || ', ' || side || ' ' || unum::bigint || ')'
        from jsonl_agent_state where isfinite(cycle) and isfinite(stopped) and isfinite(unum)
        group by cycle, stopped, side, unum having count(*) > 1
        union all
        select max(jsonl_line), 'two EnvState records at one time (cycle ' || cycle::bigint || ', stopped '
               || stopped::bigint || ')'
        from jsonl_env_state where isfinite(cycle) and isfinite(stopped) group by cycle, stopped having count(*) > 1
        """
    ).fetchall()
    bad = first_reason_per_line(bad)
    report_bad_lines(source, bad, lenient, skipped)
    _drop_lines(con, tables, bad)
    row = con.execute(f"select {NOT_WRITTEN} from jsonl_log limit 1")
    names = [d[0] for d in row.description]
    values = row.fetchone()
    log = dict(zip(names, values)) if values else {}
    return JsonlInfo(log, tables[1:], skipped)


def _drop_lines(con: duckdb.DuckDBPyConnection, tables: list[str], bad: list[tuple[int, str]]) -> None:
    """Lenient mode: the bad lines' rows leave the stage."""
    if bad:
        for table in tables:
            con.execute(f"delete from jsonl_{table} where jsonl_line in (select unnest($lines))",
                        {"lines": [b[0] for b in bad]})


def _step_ms(text: str | None) -> float | None:
    """The Log record's StepMs (milliseconds per cycle; 100 when absent), or None when it is not a positive number."""
    if text is None or text == "null":
        return STEP_MS
    try:
        step = float(text)
    except ValueError:
        return None
    return step if math.isfinite(step) and 0 < step <= 1e6 else None


def _stage_records(con: duckdb.DuckDBPyConnection, table: str, columns: list[Column], where: str, step: float,
                   typed: bool) -> None:
    """jsonl_<table>: the records of one table in one pass over their lines, numbers as DOUBLE, TimeStamp
    beside them, and (values read as text) why a number is not one: `jsonl_reason`, checked before anything
    is written."""
    ts = '"TimeStamp"' if typed else 'try_cast("TimeStamp" as double)'
    exprs = ["jsonl_line", f'{ts} as "TimeStamp"']  # jsonl_line: the line in the JSONL file (line_no is the rcg's)
    if table in TIMED:
        exprs.append(f"{ts} / {float(step)!r} as cycle")
    exprs += [f'try_cast("{c.name}" as double) as "{c.name}"' if c.numeric and not typed else f'"{c.name}"'
              for c in columns]
    reasons = " ".join(
        f"when \"{c.name}\" is not null and try_cast(\"{c.name}\" as double) is null "
        f"then '{c.name} is not a number: ' || \"{c.name}\""
        for c in columns if c.numeric and not typed
    )
    exprs.append(f"case {reasons} end as jsonl_reason" if reasons else "null::varchar as jsonl_reason")
    # typed, every line has every column's key: one with more keys than that may have one it should not
    keys = "len(json_keys(line))" if typed else "null::bigint"
    transform = "json_transform_strict" if typed else "json_transform"
    con.execute(
        f"""
        create or replace table jsonl_{table} as
        select {', '.join(exprs)}, jsonl_keys
        from (select line_no as jsonl_line, {keys} as jsonl_keys, unnest({transform}(line, $structure))
              from jsonl_kind where {where})
        """,
        {"structure": _structure(columns, typed)},
    )


def _typed(con: duckdb.DuckDBPyConnection, table: str, columns: list[Column], where: str, step: float) -> bool:
    """Whether the strict transform staged the records (it refuses a missing key or a value that is no number)."""
    try:
        _stage_records(con, table, columns, where, step, typed=True)
    except duckdb.Error:
        return False
    return True


def _stage_table(con: duckdb.DuckDBPyConnection, schema: dict[str, list[Column]], table: str,
                 step: float, flagged: set[str], suspects: list[str]) -> list[tuple[int, str]]:
    """jsonl_<table>: the records of one table, numbers as DOUBLE (checked before they are cast); returns the
    lines whose TimeStamp or numbers are not numbers, and adds to `suspects` a query of the lines whose keys
    are to be looked at (see `_unknown_keys`).

    When every record has every key and every number is a JSON number (what export-jsonl writes), the strict
    transform reads the numbers as DOUBLE at once; it fails on a missing key or a value that is no number, and
    then (or when a line of the type holds a JSON true/false, which it would take for 1/0: `flagged`) every
    value is read as text and checked one by one, so that the message can name the line.
    """
    if table == "log":
        record, where = "Log", "kind[1] = 'Log'"
    elif table in EVENT_TABLES:
        record, where = "Event", f"kind[1] = 'Event' and kind[2] = '{table}'"
    else:
        record = next(r for r, t in RECORD_TABLES.items() if t == table)
        where = f"kind[1] = '{record}'"
    columns = _carried(schema, table)
    if record in flagged or not _typed(con, table, columns, where, step):
        _stage_records(con, table, columns, where, step, typed=False)
        suspects.append(f"select jsonl_line from jsonl_{table}")
    else:  # every line has TimeStamp, RecordType, an Event's Table and the columns: look at those with more
        known = len(columns) + 2 + (record == "Event")
        suspects.append(f"select jsonl_line from jsonl_{table} where jsonl_keys > {known}")
    ts = '"TimeStamp"'
    return con.execute(
        f"""
        select jsonl_line, case
            when {ts} is null then 'no numeric TimeStamp'
            when not isfinite({ts}) then 'TimeStamp is not a finite number'
            when {ts} < 0 then 'negative TimeStamp ' || {shown(ts)}
            when {ts} % {float(step)!r} <> 0 then 'TimeStamp ' || {shown(ts)} || ' is not a multiple of StepMs'
            else jsonl_reason
        end as reason
        from jsonl_{table} where reason is not null
        """
    ).fetchall()
