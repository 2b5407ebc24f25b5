"""`pylogmine demo`'s cost: wall and CPU seconds per stage, the longest wait between two progress updates, and the
peak memory of the demo's process tree (the process and its fitting workers, summed, sampled every 0.2 s).

    python benchmarks/demo.py [--out DIR] [--matches 2] [--cycles 6000]

Prints one line per progress update (seconds since the start, seconds since the previous update, stage, count and
the step inside the stage that moved: a view of the build, a team's greedy pick), then the totals, with the longest
waits between two updates and the step each ended in. The targets: no wait over a few seconds between two updates,
and at most 1 GB peak RSS. Every figure comes with the load average, since the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import threading
import time
from pathlib import Path


def tree_rss(pid: int) -> tuple[int, int]:
    """Resident bytes of a process and of all its descendants together, from /proc (Linux)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parent = int(f.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
            children.setdefault(parent, []).append(int(entry))
    own, others, stack = 0, 0, [pid]
    while stack:
        p = stack.pop()
        try:
            with open(f"/proc/{p}/status") as f:
                rss = next((int(line.split()[1]) * 1024 for line in f if line.startswith("VmRSS")), 0)
        except OSError:
            rss = 0
        own, others = (rss, others) if p == pid else (own, others + rss)
        stack += children.get(p, [])
    return own, others


def main() -> None:
    from pylogmine.pipeline import run_demo

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "pylogmine-demo-benchmark")
    parser.add_argument("--matches", type=int, default=2)
    parser.add_argument("--cycles", type=int, default=6000)
    args = parser.parse_args()

    peak, stop = [(0, 0)], threading.Event()  # (process, children) at the tree's peak
    current, peak_stage = ["start"], ["start"]

    def sample() -> None:
        while not stop.is_set():
            now = tree_rss(os.getpid())
            if sum(now) > sum(peak[0]):
                peak[0], peak_stage[0] = now, current[0]
            stop.wait(0.2)

    started = last = time.perf_counter()
    cpu_started = last_cpu = time.process_time()
    gaps: list[tuple[float, float, str]] = []

    def progress(stage: str, done: float, total: int | None, step: str) -> None:
        nonlocal last, last_cpu
        now, cpu = time.perf_counter(), time.process_time()
        where = f"{stage} {done:.1f}/{total}" + (f" ({step})" if step else "")
        gaps.append((now - last, cpu - last_cpu, where))
        print(f"{now - started:7.1f} s (+{now - last:5.1f} s wall, +{cpu - last_cpu:5.1f} s CPU here)  {where}",
              flush=True)
        last, last_cpu = now, cpu
        current[0] = where

    threading.Thread(target=sample, daemon=True).start()
    load = os.getloadavg()[0]
    times = os.times()
    result = run_demo(args.out, matches=args.matches, cycles=args.cycles, progress=progress)
    after = os.times()
    stop.set()
    cpu_self = after.user - times.user + after.system - times.system
    cpu_children = after.children_user - times.children_user + after.children_system - times.children_system
    wall = time.perf_counter() - started
    gaps.append((wall - (last - started), time.process_time() - last_cpu, "the end of run_demo"))
    longest = max(gaps)
    print("stages (s): " + ", ".join(f"{k} {v:.1f}" for k, v in result.seconds.items()))
    print(f"{len(gaps) - 1} progress updates; the longest waits between two (wall, CPU of this process, the update "
          "that ended it): " + "; ".join(f"{w:.1f} s, {c:.1f} s, `{what}`" for w, c, what in sorted(gaps)[-5:][::-1]))
    print(f"demo, {args.matches} matches of {args.cycles} cycles: {wall:.1f} s wall, {cpu_self:.1f} s CPU in the "
          f"process + {cpu_children:.1f} s in its finished children; peak RSS of the process tree "
          f"{sum(peak[0]) / 2**20:.0f} MB ({peak[0][0] / 2**20:.0f} MB the process, {peak[0][1] / 2**20:.0f} MB its "
          f"workers; after `{peak_stage[0]}`); longest wait between two progress updates {longest[0]:.1f} s wall "
          f"({longest[1]:.1f} s CPU of this process) before `{longest[2]}`; load average {load:.2f} before, "
          f"{os.getloadavg()[0]:.2f} after; process CPU {time.process_time() - cpu_started:.1f} s")


if __name__ == "__main__":
    main()
