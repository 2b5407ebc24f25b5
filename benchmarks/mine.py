"""Time `pylogmine mine` on the real 2018 log's sequences (target: <= 4.5 s whole command, <= 2 GB RSS).

Ingests ../shared/data/robocup/real/20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz (no rcg) into a fresh database,
exports its sequences with `pylogmine export-sequences`, then times the whole CLI call
`pylogmine mine --sequences .. --taxonomy .. --min-support 100 --gap 1 --max-len 3 --out ..` (start-up, reading,
counting and writing included; best of --repeat runs) and reports the peak RSS of that process. For comparison on
this machine: DESQ-DFS (Java) 17.9 s, DESQ's counting baseline 104 s; the target is a quarter of DESQ-DFS, on the
domain's nested taxonomy (1-unit / 1-degree leaves). Also times the fixture's second setting (hh.seq, sigma 150,
gamma 1) and the database mode (`mine --db`, symbolisation included). The figures are wall-clock seconds on a
shared machine, so the load average, the CPU seconds and a fixed CPU loop timed in this process are printed beside
them: a figure divided by the loop's time compares across days.

Usage: python benchmarks/mine.py [--repeat N]
"""

from __future__ import annotations

import sys


import argparse
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
REAL = SHARED / "robocup" / "real" / "20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz"
FIXTURE = SHARED / "sequences"
TARGET_SECONDS = 4.5
TARGET_RSS_MB = 2048


def cpu_loop() -> float:
    """Seconds of a fixed pure-Python loop (the yardstick printed beside every figure)."""
    start = time.process_time()
    total = 0
    for i in range(3_000_000):
        total += i * i % 7
    return time.process_time() - start


def cli() -> list[str]:
    exe = shutil.which("pylogmine")
    return [exe] if exe else [sys.executable, "-m", "pylogmine"]


def run(args: list[str]) -> tuple[float, float, float, str]:
    """Wall seconds, CPU seconds, peak RSS in MB, and stderr of one CLI call (os.wait4: this child's own rusage)."""
    start = time.perf_counter()
    proc = subprocess.Popen([*cli(), *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    stderr = proc.stderr.read() if proc.stderr else ""
    _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"pylogmine {' '.join(args)} failed:\n{stderr}")
    return seconds, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, stderr.strip()


def best(args: list[str], repeat: int) -> tuple[float, float, float, str]:
    """Fastest wall time and least CPU of `repeat` runs, the largest peak RSS, the last report."""
    results = [run(args) for _ in range(repeat)]
    return (min(r[0] for r in results), min(r[1] for r in results), max(r[2] for r in results),
            results[-1][3])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    repeat = parser.parse_args().repeat
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        db = work / "real.duckdb"
        run(["ingest", str(REAL), "--db", str(db)])
        run(["export-sequences", "--db", str(db), "--out", str(work / "real")])
        print(f"load average before: {' '.join(f'{x:.1f}' for x in os.getloadavg())} ({os.cpu_count()} cores); "
              f"fixed CPU loop {cpu_loop():.2f} s")

        seconds, cpu, rss, report = best(
            ["mine", "--sequences", str(work / "real.seq"), "--taxonomy", str(work / "real.tax"),
             "--min-support", "100", "--gap", "1", "--max-len", "3", "--out", str(work / "real.tsv")],
            repeat,
        )
        verdict = "ok" if seconds <= TARGET_SECONDS and rss < TARGET_RSS_MB else "OVER TARGET"
        print(f"real 2018 log, file mode, sigma 100 gamma 1 lambda 3: {seconds:.2f} s whole command "
              f"({cpu:.2f} s CPU), peak RSS {rss:.0f} MB "
              f"[{verdict}: <= {TARGET_SECONDS} s, <= {TARGET_RSS_MB} MB; DESQ-DFS 17.9 s]")
        print(f"  {report}")

        seconds, cpu, rss, report = best(
            ["mine", "--sequences", str(FIXTURE / "hh.seq.gz"), "--taxonomy", str(FIXTURE / "hh.tax.gz"),
             "--min-support", "150", "--gap", "1", "--max-len", "3", "--out", str(work / "hh.tsv")],
            repeat,
        )
        print(f"fixture hh.seq, sigma 150 gamma 1 lambda 3: {seconds:.2f} s whole command ({cpu:.2f} s CPU), "
              f"peak RSS {rss:.0f} MB")
        print(f"  {report}")

        seconds, cpu, rss, report = best(
            ["mine", "--db", str(db), "--min-support", "100", "--gap", "1", "--max-len", "3"], 1
        )
        print(f"real 2018 log, database mode (symbols from agent_action, pattern table written): {seconds:.2f} s "
              f"({cpu:.2f} s CPU), peak RSS {rss:.0f} MB")
        print(f"  {report}")
        print(f"load average after: {' '.join(f'{x:.1f}' for x in os.getloadavg())}; fixed CPU loop {cpu_loop():.2f} s")


if __name__ == "__main__":
    main()
