"""Time to materialise perception, agent_view, belief and the five action datasets for one full match.

    python benchmarks/features.py [--match STEM] [--db FILE] [--repeat N]

Ingests the match into a fresh database (not timed), creates the views, then materialises the chain once per
repeat (pylogmine.build.materialize: each view is computed from the temp table of the one before) and prints
per-view seconds, rows and columns, and the best total. Target: <= 10 s on the 2-core development machine.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import argparse
import os
import tempfile
import time

import pylogmine
from pylogmine.build import FEATURE_VIEWS, drop_materialised, materialize

DEFAULT_MATCH = ROOT.parent / "shared" / "data" / "robocup" / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--match", type=Path, default=DEFAULT_MATCH, help="match file stem (.rcg.gz and .rcl.gz)")
    parser.add_argument("--db", type=Path, help="use this already ingested database instead of a fresh one")
    parser.add_argument("--repeat", type=int, default=2, help="materialise the chain this many times, report best")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        path = args.db or Path(tmp) / "bench.duckdb"
        with pylogmine.open(path) as ws:
            if args.db is None:
                start = time.perf_counter()
                ws.ingest([args.match.with_suffix(".rcg.gz"), args.match.with_suffix(".rcl.gz")])
                print(f"ingest {args.match.name}: {time.perf_counter() - start:.2f} s (not counted)")
            ws.build_views(FEATURE_VIEWS)
            threads = ws.con.execute("select current_setting('threads')").fetchone()[0]
            print(f"duckdb threads {threads}, cpus {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
            best = None
            for run in range(args.repeat):
                drop_materialised(ws.con, FEATURE_VIEWS)
                cpu = time.process_time()
                start = time.perf_counter()
                done = materialize(ws.con, FEATURE_VIEWS)
                total = time.perf_counter() - start
                cpu = time.process_time() - cpu
                print(f"\nrun {run + 1}: {total:.2f} s wall, {cpu:.2f} s cpu")
                for m in done:
                    print(f"  {m.name:20s} {m.seconds:6.2f} s wall {m.cpu_seconds:6.2f} s cpu"
                          f"  {m.rows:>10,} rows  {m.columns:>4} columns")
                best = (total, cpu) if best is None else min(best, (total, cpu))
    print(f"\nbest total to materialise {len(FEATURE_VIEWS)} views: {best[0]:.2f} s wall, {best[1]:.2f} s cpu "
          f"(target <= 10 s wall; the wall time grows with the machine's load, the cpu time much less)")


if __name__ == "__main__":
    main()
