"""The value rules every format's staged rows pass before anything is written: one place, every numeric field.

A staged table holds one format's rows with the columns of the raw table they go to, numbers still as DOUBLE
(so a number no column type can hold is a value to refuse, not a conversion error halfway through a load).
`bad_values` checks them against the raw table's column types and against `BOUNDS`: what a simulator can write,
with a wide margin. `out_of_order` finds lines whose clock runs backwards.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

import duckdb

# Inclusive bounds by column name, wherever the column appears (rcg, rcl and JSONL rows alike). The pitch is
# 105 x 68 m, speeds stay below 3 m/cycle, angles within one turn, stamina below 8000 (plus extra stamina),
# effort and recovery in [0, 1], view width 45-180 degrees; a match has about 6000 cycles plus extra time.
BOUNDS: dict[str, tuple[float, float]] = {
    "cycle": (0, 1_000_000),
    "stopped": (0, 1_000_000),
    "unum": (1, 11),
    "attention_unum": (1, 11),
    "player_type": (0, 1000),
    "id": (0, 1000),
    **{c: (-1000, 1000) for c in ("x", "y", "ball_x", "ball_y", "point_x", "point_y")},
    **{c: (-100, 100) for c in ("vx", "vy", "ball_vx", "ball_vy")},
    **{c: (-360, 360) for c in ("body", "neck", "focus_dir")},
    "focus_dist": (0, 1000),
    "view_width": (1e-9, 360),
    "stamina": (0, 1e7),
    "effort": (0, 10),
    "recovery": (0, 10),
    "capacity": (-1, 1e9),
    **{c: (0, 10_000) for c in ("score_l", "score_r", "pen_score_l", "pen_miss_l", "pen_score_r", "pen_miss_r")},
    **{f"count_{c}": (0, 1e8) for c in ("kick", "dash", "turn", "catch", "move", "turn_neck", "change_view", "say",
                                         "tackle", "pointto", "attentionto", "change_focus")},
    "p1": (-1e6, 1e6),
    "p2": (-1e6, 1e6),
    "rcg_version": (4, 6),
    "protocol_l": (0, 1000),
    "protocol_r": (0, 1000),
}
DEFAULT_BOUND = 1e9          # any other number: finite and at most this far from zero
PARAM_BOUND = 1e12           # server_param / player_param / player_type values (seeds, sizes, times)

INTEGER_RANGES = {
    "TINYINT": (-(2 ** 7), 2 ** 7 - 1), "SMALLINT": (-(2 ** 15), 2 ** 15 - 1), "INTEGER": (-(2 ** 31), 2 ** 31 - 1),
    "BIGINT": (-(2 ** 63), 2 ** 63 - 1), "UTINYINT": (0, 2 ** 8 - 1), "USMALLINT": (0, 2 ** 16 - 1),
    "UINTEGER": (0, 2 ** 32 - 1), "UBIGINT": (0, 2 ** 64 - 1),
}
FLOAT_TYPES = {"DOUBLE", "FLOAT", "REAL"}


@dataclass(frozen=True)
class Column:
    """One column of a raw table, as the database declares it."""

    name: str
    type: str
    nullable: bool
    generated: bool = False

    @property
    def numeric(self) -> bool:
        return self.type in INTEGER_RANGES or self.type in FLOAT_TYPES

    @property
    def enum_values(self) -> list[str] | None:
        if not self.type.startswith("ENUM("):
            return None
        return re.findall(r"'((?:[^']|'')*)'", self.type)


def read_schema(con: duckdb.DuckDBPyConnection, tables: list[str]) -> dict[str, list[Column]]:
    """The raw tables' columns in the connection's current database, read once per ingest."""
    rows = con.execute(
        """
        select table_name, column_name, data_type, is_nullable
        from duckdb_columns()
        where database_name = current_database() and schema_name = 'main' and list_contains($tables, table_name)
        order by table_name, column_index
        """,
        {"tables": tables},
    ).fetchall()
    schema: dict[str, list[Column]] = {t: [] for t in tables}
    for table, name, dtype, nullable in rows:
        # the STATE bits of agent_state are virtual columns (is_*), derived, never carried
        generated = table == "agent_state" and name.startswith("is_")
        schema[table].append(Column(name, dtype, nullable, generated))
    return schema


def shown(expr: str) -> str:
    """SQL text of a staged number as the file wrote it: 57, not 57.0 (numbers are staged as DOUBLE)."""
    return (f"(case when {expr} = trunc({expr}) and abs({expr}) < 1e15 then cast(({expr})::bigint as varchar) "
            f"else cast({expr} as varchar) end)")


def first_reason_per_line(bad: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """One reason per line (the first found), in line order: several checks may refuse the same line."""
    first: dict[int, str] = {}
    for line, reason in bad:
        first.setdefault(line, reason)
    return sorted(first.items())


def _literal(text: str) -> str:
    return "'" + text.replace("'", "''") + "'"


def _number(value: float) -> str:
    return repr(float(value)) if value != int(value) or abs(value) > 2 ** 53 else str(int(value))


def _column_rules(column: Column, staged_type: str) -> list[str]:
    """CASE branches (`when ... then reason`) for one staged column against its raw column."""
    name = f'"{column.name}"'
    value = shown(name) if staged_type in FLOAT_TYPES else f"cast({name} as varchar)"
    rules = []
    if not column.nullable:
        rules.append(f"when {name} is null then {_literal(f'{column.name} is missing or not a number' if column.numeric else f'{column.name} is missing')}")
    if column.numeric and staged_type in FLOAT_TYPES:
        rules.append(f"when not isfinite({name}) then {_literal(f'{column.name} is not a finite number: ')} || {value}")
        if column.type in INTEGER_RANGES:
            rules.append(f"when {name} <> trunc({name}) then {_literal(f'{column.name} is not a whole number: ')} || {value}")
    if column.numeric:
        low, high = BOUNDS.get(column.name, (-DEFAULT_BOUND, DEFAULT_BOUND))
        if column.type in INTEGER_RANGES:
            low, high = max(low, INTEGER_RANGES[column.type][0]), min(high, INTEGER_RANGES[column.type][1])
        reason = f"absurd {column.name} (allowed {_number(low)} to {_number(high)}): "
        rules.append(f"when {name} < {_number(low)} or {name} > {_number(high)} then {_literal(reason)} || {value}")
    labels = column.enum_values
    if labels is not None:
        allowed = ", ".join(_literal(v) for v in labels)
        rules.append(f"when {name} not in ({allowed}) then {_literal(f'{column.name} must be one of {labels}: ')} || {name}")
    return rules


def bad_values(con: duckdb.DuckDBPyConnection, staged: str, columns: list[Column], context: str | None = None,
               line: str = "line_no") -> list[tuple[int, str]]:
    """(line, reason) of every staged row with a value its raw column cannot hold or no simulator writes.

    Only the staged table's columns that the raw table has are checked; `context` is an SQL expression of the
    staged row appended to the reason (say the command as written).
    """
    staged_types = dict(con.execute(
        "select column_name, data_type from duckdb_columns() "
        "where database_name = current_database() and schema_name = 'main' and table_name = ?", [staged]
    ).fetchall())
    rules = [rule for c in columns if c.name in staged_types and not c.generated
             for rule in _column_rules(c, staged_types[c.name])]
    if not rules:
        return []
    suffix = f" || ': ' || {context}" if context else ""
    return con.execute(
        f"""
        select {line}, reason{suffix} from (
            select *, case {' '.join(rules)} end as reason from {staged}
        ) where reason is not null order by {line}
        """
    ).fetchall()


def out_of_order(con: duckdb.DuckDBPyConnection, table: str, key: str, shown_as: Callable[[str], str],
                 line: str = "line_no") -> list[tuple[int, str]]:
    """Lines whose `key` (a number that only grows through the file) runs backwards.

    The line to blame is the one that stands out: a lone value too high (cycle 999999 between 57 and 58, or the
    first of two swapped lines) is reported itself, not the line after it; any other step back is reported at
    the line where it happens. `shown_as(expr)` is the SQL text of a key in the message (only flagged lines are
    formatted).
    """
    return con.execute(
        f"""
        with
        keyed as (
            select {line} as line, {key} as k, lag({key}) over (order by {line}) as prev,
                   lead({key}) over (order by {line}) as next
            from {table}
        ),
        spikes as (
            select *, k > next and (prev is null or prev <= next) as spike from keyed
        ),
        flagged as (
            select line, case
                when spike then 'out of order: ' || {shown_as('k')} || ' after '
                                || coalesce({shown_as('prev')}, 'the start') || ' and before ' || {shown_as('next')}
                when k < prev and not lag(spike) over (order by line)
                    then 'goes backwards: ' || {shown_as('k')} || ' after ' || {shown_as('prev')}
            end as reason
            from spikes
        )
        select line, reason from flagged where reason is not null order by line
        """
    ).fetchall()
