"""Row-for-row comparison of a DuckDB relation with the Parquet another engine wrote for it.

Order-insensitive (EXCEPT ALL both ways, so duplicates count), NULLs equal, floating-point values rounded to a
number of digits (float sums differ in the last bits even between two DuckDB runs), the other engine's columns
cast to DuckDB's types first (Spark writes DECIMAL(38,0) where DuckDB has HUGEINT, BIGINT for INTEGER, ...).
Two values a last bit apart can round apart (114.0980708045 rounds to ...804 on one engine and ...805 on the
other): the rows left over on both sides are then paired, one to one, when every other column is equal and each
float is at most one rounding step from its partner's; only the rows left unpaired count as differing.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import duckdb

_FLOAT = re.compile(r"^(DOUBLE|FLOAT|REAL)$")
_FLOAT_LIST = re.compile(r"^(DOUBLE|FLOAT|REAL)\[\]$")


@dataclass(frozen=True)
class Parity:
    view: str
    rows: int
    other_rows: int
    only_here: int
    only_there: int
    columns_equal: bool

    @property
    def equal(self) -> bool:
        return self.columns_equal and self.only_here == 0 and self.only_there == 0


def _ident(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def _rounded(name: str, kind: str, digits: int) -> str:
    column = _ident(name)
    if _FLOAT.match(kind):
        return f"round({column}, {digits}) as {column}"
    if _FLOAT_LIST.match(kind):
        return f"list_transform({column}, lambda x: round(x, {digits})) as {column}"
    return column


#: the most rows left over on a side that are paired one by one (more: a real difference; they all count)
MAX_PAIRED = 10_000


def _near(a: Any, b: Any, step: float) -> bool:
    if a is None or b is None:
        return a is b
    if isinstance(a, float) or isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= step
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_near(x, y, step) for x, y in zip(a, b))
    return a == b


def _unpaired(here: list[tuple], there: list[tuple], floats: list[bool], step: float) -> tuple[int, int]:
    """How many rows of each side are left when rows one rounding step apart are paired (greedily, one to one)."""
    exact = [i for i, f in enumerate(floats) if not f]
    waiting: dict[tuple, list[tuple]] = {}
    for row in there:
        waiting.setdefault(tuple(repr(row[i]) for i in exact), []).append(row)
    left = 0
    for row in here:
        candidates = waiting.get(tuple(repr(row[i]) for i in exact), [])
        match = next((k for k, other in enumerate(candidates) if all(
            _near(x, y, step) for x, y in zip(row, other))), None)
        if match is None:
            left += 1
        else:
            candidates.pop(match)
    return left, sum(len(rows) for rows in waiting.values())


def compare(con: duckdb.DuckDBPyConnection, view: str, parquet: Path, digits: int = 9) -> Parity:
    """Compare DuckDB's `view` with the rows in the Parquet folder `parquet` (one file or many); a view of sql/ kept
    in another schema (internal.touch_lookahead) is read there."""
    from .. import views

    relation = ".".join(_ident(part) for part in views.qualified(view).split("."))
    here = con.execute(f"select * from {relation} limit 0")
    columns = [(d[0], str(d[1])) for d in here.description]
    kinds = dict(
        con.execute(f"select column_name, column_type from (describe select * from {relation})").fetchall()
    )
    source = "read_parquet(" + "'" + str(Path(parquet) / "**" / "*.parquet").replace("'", "''") + "'" + ")"
    there_columns = [d[0] for d in con.execute(f"select * from {source} limit 0").description]
    mine = ", ".join(_rounded(n, kinds[n], digits) for n, _ in columns)
    theirs = ", ".join(
        _rounded(n, kinds[n], digits).replace(_ident(n), f"cast({_ident(n)} as {kinds[n]})", 1)
        if _FLOAT.match(kinds[n]) or _FLOAT_LIST.match(kinds[n])
        else f"cast({_ident(n)} as {kinds[n]}) as {_ident(n)}"
        for n, _ in columns
    ) if set(there_columns) >= {n for n, _ in columns} else None
    rows = con.execute(f"select count(*) from {relation}").fetchone()[0]
    other = con.execute(f"select count(*) from {source}").fetchone()[0]
    if theirs is None:
        return Parity(view, rows, other, rows, other, False)
    a = f"select {mine} from {relation}"
    b = f"select {theirs} from {source}"
    only_here = con.execute(f"select count(*) from ({a} except all {b})").fetchone()[0]
    only_there = con.execute(f"select count(*) from ({b} except all {a})").fetchone()[0]
    if 0 < only_here <= MAX_PAIRED and 0 < only_there <= MAX_PAIRED:
        floats = [bool(_FLOAT.match(kinds[n]) or _FLOAT_LIST.match(kinds[n])) for n, _ in columns]
        only_here, only_there = _unpaired(
            con.execute(f"{a} except all {b}").fetchall(), con.execute(f"{b} except all {a}").fetchall(), floats,
            1.5 * 10.0 ** -digits,
        )
    return Parity(view, rows, other, only_here, only_there, there_columns == [n for n, _ in columns])
