"""Snapshot every view's rows on real matches, or compare a snapshot with today's views.

A refactoring that must not change behaviour is checked by running `snapshot` before it and `compare` after:
every view is written as Parquet and compared with EXCEPT ALL both ways (rows as multisets; floats rounded to
1e-9 so last-bit differences between DuckDB runs do not count).

    python benchmarks/view_parity.py snapshot /tmp/before
    python benchmarks/view_parity.py compare /tmp/before
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import duckdb
from harness import ROBOCUP, match_files

MATCHES = (
    ROBOCUP / "league" / "20261213192826-Cyrus2DBase_0-vs-HELIOS_base_0",
    ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null",
)


def _build(db: Path) -> list[str]:
    import pylogmine

    with pylogmine.open(db) as ws:
        for stem in MATCHES:
            ws.ingest(match_files(stem))
        ws.build_views()
        return [r[0] for r in ws.con.execute(
            "select view_name from duckdb_views() where not internal and database_name = current_database() "
            "order by 1").fetchall()]


def _rounded(con: duckdb.DuckDBPyConnection, relation: str) -> str:
    columns = con.execute(f"describe {relation}").fetchall()
    parts = []
    for name, kind, *_ in columns:
        quoted = '"' + name.replace('"', '""') + '"'
        parts.append(f"round({quoted}, 9) as {quoted}" if kind in ("DOUBLE", "FLOAT") else quoted)
    return f"select {', '.join(parts)} from {relation}"


def snapshot(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "parity.duckdb"
        views = _build(db)
        con = duckdb.connect(str(db))
        for view in views:
            try:
                con.execute(f"copy ({_rounded(con, view)}) to '{out / (view + '.parquet')}' (format parquet)")
            except duckdb.Error as error:  # a view that needs inputs these matches lack (a stored summary)
                print(f"{view}: not snapshotted ({str(error).splitlines()[0]})")
                continue
            print(view, con.execute(f"select count(*) from {view}").fetchone()[0])


def compare(before: Path) -> int:
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "parity.duckdb"
        views = set(_build(db))
        con = duckdb.connect(str(db))
        for path in sorted(before.glob("*.parquet")):
            view = path.stem
            if view not in views:
                print(f"{view}: missing now")
                failures += 1
                continue
            old = f"read_parquet('{path}')"
            new = f"({_rounded(con, view)})"
            gone = con.execute(f"select count(*) from (select * from {old} except all select * from {new})").fetchone()[0]
            added = con.execute(f"select count(*) from (select * from {new} except all select * from {old})").fetchone()[0]
            rows = con.execute(f"select count(*) from {old}").fetchone()[0]
            status = "same" if gone == added == 0 else f"DIFFERS: {gone} rows gone, {added} new"
            failures += status != "same"
            print(f"{view}: {rows} rows, {status}")
    print("all views identical" if not failures else f"{failures} views differ")
    return 1 if failures else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("snapshot", "compare"))
    parser.add_argument("folder", type=Path)
    args = parser.parse_args()
    if args.mode == "snapshot":
        snapshot(args.folder)
        return 0
    return compare(args.folder)


if __name__ == "__main__":
    sys.exit(main())
