"""Snapshot every view's rows on real matches, or compare a snapshot with today's views.

A refactoring that must not change behaviour is checked by running `snapshot` before it and `compare` after:
every relation the build creates (views and stored tables, in every schema; a relation may change from one kind to
the other between the two) is written as Parquet and compared with EXCEPT ALL both ways (rows as multisets; floats
rounded to 1e-9 so last-bit differences between DuckDB runs do not count).

    python benchmarks/view_parity.py snapshot /tmp/before
    python benchmarks/view_parity.py compare /tmp/before
    python benchmarks/view_parity.py snapshot /tmp/full --match ../shared/data/robocup/full/<stem>  (other matches)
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


def _build(db: Path, matches: tuple[Path, ...]) -> dict[str, str]:
    """Ingest the matches into `db`, build everything; name -> qualified relation of what the build created."""
    import pylogmine

    with pylogmine.open(db) as ws:
        for stem in matches:
            ws.ingest(match_files(stem))
        ws.build_views()
        return {name: f'"{schema}"."{name}"' for name, schema in ws.con.execute(
            "select name, schema_name from rendered_view where kind in ('view', 'table') order by 1").fetchall()}


def _rounded(con: duckdb.DuckDBPyConnection, relation: str) -> str:
    columns = con.execute(f"describe {relation}").fetchall()
    parts = []
    for name, kind, *_ in columns:
        quoted = '"' + name.replace('"', '""') + '"'
        parts.append(f"round({quoted}, 9) as {quoted}" if kind in ("DOUBLE", "FLOAT") else quoted)
    return f"select {', '.join(parts)} from {relation}"


def snapshot(out: Path, matches: tuple[Path, ...] = MATCHES) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "parity.duckdb"
        views = _build(db, matches)
        con = duckdb.connect(str(db))
        for view, relation in views.items():
            try:
                con.execute(f"copy ({_rounded(con, relation)}) to '{out / (view + '.parquet')}' (format parquet)")
            except duckdb.Error as error:  # a view that needs inputs these matches lack (a stored summary)
                print(f"{view}: not snapshotted ({str(error).splitlines()[0]})")
                continue
            print(view, con.execute(f"select count(*) from {relation}").fetchone()[0])


def compare(before: Path, matches: tuple[Path, ...] = MATCHES) -> int:
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "parity.duckdb"
        views = _build(db, matches)
        con = duckdb.connect(str(db))
        for path in sorted(before.glob("*.parquet")):
            view = path.stem
            if view not in views:
                print(f"{view}: missing now")
                failures += 1
                continue
            old = f"read_parquet('{path}')"
            new = f"({_rounded(con, views[view])})"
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
    parser.add_argument("--match", type=Path, action="append",
                        help="a match file stem (repeatable; default: a short league match and a real partial one); "
                             "compare must be given the matches snapshot was")
    args = parser.parse_args()
    matches = tuple(args.match) if args.match else MATCHES
    if args.mode == "snapshot":
        snapshot(args.folder, matches)
        return 0
    return compare(args.folder, matches)


if __name__ == "__main__":
    sys.exit(main())
