"""Row-for-row comparison of a DuckDB relation with the Parquet another engine wrote for it.

Order-insensitive (EXCEPT ALL both ways, so duplicates count), NULLs equal, floating-point values rounded to a
number of digits (float sums differ in the last bits even between two DuckDB runs), the other engine's columns
cast to DuckDB's types first (Spark writes DECIMAL(38,0) where DuckDB has HUGEINT, BIGINT for INTEGER, ...).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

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
    return Parity(view, rows, other, only_here, only_there, there_columns == [n for n, _ in columns])
