"""The build of one full match: the stored tables (agent_view, belief, the datasets, the goal tables, action_symbol)
and the views they read, as `pylogmine ingest` ends and `pylogmine build` does it.

    python benchmarks/features.py [--match STEM] [--repeat N]

Ingests the match into a fresh database (timed apart), then builds it from scratch `--repeat` times (each time in
a copy of the ingested file) and prints per stored table its rows, the whole build's wall seconds,
process CPU seconds (all DuckDB threads), the growth of peak RSS, the stored MB of the database file, and the load
average and a fixed CPU loop beside them, so figures from days with other load compare.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import pylogmine

DEFAULT_MATCH = ROOT.parent / "shared" / "data" / "robocup" / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"


def reference_loop() -> float:
    """Seconds for a fixed pure-Python loop in a fresh process (the yardstick for the host's speed)."""
    code = "import time; t = time.perf_counter(); sum(i * i for i in range(10**7)); print(time.perf_counter() - t)"
    return float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--match", type=Path, default=DEFAULT_MATCH, help="match file stem (.rcg.gz and .rcl.gz)")
    parser.add_argument("--repeat", type=int, default=1, help="build this many times from scratch, report the best")
    args = parser.parse_args()
    loop = reference_loop()
    with tempfile.TemporaryDirectory() as tmp:
        raw = Path(tmp) / "raw.duckdb"
        with pylogmine.open(raw) as ws:
            start, cpu = time.perf_counter(), time.process_time()
            ws.ingest([args.match.with_suffix(".rcg.gz"), args.match.with_suffix(".rcl.gz")])
            print(f"ingest {args.match.name}: {time.perf_counter() - start:.2f} s wall, "
                  f"{time.process_time() - cpu:.2f} s cpu (not counted)")
            ws.con.execute("checkpoint")
        raw_mb = raw.stat().st_size / 1e6
        best = None
        for run in range(args.repeat):
            path = Path(tmp) / f"built{run}.duckdb"
            shutil.copy(raw, path)
            with pylogmine.open(path) as ws:
                ws.domain  # the domain file is read and checked before the clock starts
                rss = peak_mb()
                start, cpu, load = time.perf_counter(), time.process_time(), os.getloadavg()[0]
                report = ws.build()
                ws.con.execute("checkpoint")
                wall, cpu = time.perf_counter() - start, time.process_time() - cpu
                grown = peak_mb() - rss
                stored = {name: ws.con.execute(f"select count(*) from {name}").fetchone()[0] for name in report.matches}
            mb = path.stat().st_size / 1e6
            print(f"\nrun {run + 1}: {wall:.2f} s wall, {cpu:.2f} s cpu, peak RSS +{grown:.0f} MB (now {peak_mb():.0f}), "
                  f"load average {load:.2f}; database {raw_mb:.0f} MB raw -> {mb:.0f} MB built "
                  f"(+{mb - raw_mb:.0f} MB of stored tables)")
            for name, rows in stored.items():
                print(f"  {name:16s} {rows:>9,} rows")
            best = (wall, cpu, mb - raw_mb) if best is None else min(best, (wall, cpu, mb - raw_mb))
    print(f"\nbest build of one full match: {best[0]:.2f} s wall, {best[1]:.2f} s cpu, +{best[2]:.0f} MB stored; "
          f"reference loop {loop:.2f} s (build = {best[0] / loop:.1f}x it); targets (issue of performance): "
          "<= 3 s wall, <= 5 s cpu, < 150 MB stored per real match")


if __name__ == "__main__":
    main()
