"""`pylogmine demo`'s cost: wall and CPU seconds per stage, the longest waits between two progress updates, and the
peak memory of the demo's process tree (the process and its fitting workers, summed, sampled every 0.2 s).

    python benchmarks/demo.py [--out DIR] [--matches 2] [--cycles 6000] [--json [FILE]] [--results DIR]

Prints one line per progress update (seconds since the start, seconds since the previous update, stage, count and
the step inside the stage that moved: a view of the build, a team's greedy pick), a harness line per stage as it
ends (wall, CPU with the workers, peak RSS, load, the tree's peak), then the stage totals, the five longest waits
between two updates with the step each ended in, and the figures against the targets: no wait over a few seconds
(MAX_WAIT_S) between two updates, and at most 1 GB (MAX_TREE_MB) for the process tree. The stages' steps and the
tables `waits`, `targets` and `stages` (run_demo's own stage totals) go to benchmarks/results/demo.json, with the
command, for benchmarks/readme.py.
"""

from __future__ import annotations

import os
import tempfile
import time
from contextlib import ExitStack
from pathlib import Path

from harness import Run, Step, parser, sampling, tree_rss

#: the targets: the longest a user waits between two progress updates, and the process tree's memory
MAX_WAIT_S = 5.0
MAX_TREE_MB = 1024
#: how many of the longest waits are printed and stored
LONGEST = 5


def main() -> None:
    from pylogmine.pipeline import run_demo

    p = parser(__doc__)
    p.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "pylogmine-demo-benchmark")
    p.add_argument("--matches", type=int, default=2)
    p.add_argument("--cycles", type=int, default=6000)
    args = p.parse_args()

    run = Run("demo", note=f"{args.matches} generated matches of {args.cycles} cycles; tree RSS MB = the process "
                           "and its workers summed, sampled every 0.2 s; process MB and workers MB at that peak")
    stages = ExitStack()  # the stage being measured: closed, and the next one opened, when the stage changes
    stage_steps: list[Step] = []
    where = "start"  # the last progress update
    peaks: dict[int, tuple[int, int, str]] = {}  # id(step) -> (process, workers, last update) at its tree's peak

    def sample(pid: int) -> int:
        """The tree's bytes now, keeping their split and the last update at the peak of the step they fall in."""
        own, workers = tree_rss(pid)
        step = current()
        if own + workers > sum(peaks.get(id(step), (0, 0, ""))[:2]):
            peaks[id(step)] = (own, workers, where)
            step.extra["process MB"], step.extra["workers MB"] = round(own / 2**20), round(workers / 2**20)
        return own + workers

    def wait(step: Step, seconds: float) -> None:
        step.extra["longest wait s"] = round(max(step.extra["longest wait s"], seconds), 1)

    started = last = time.perf_counter()
    last_cpu = time.process_time()
    gaps: list[tuple[float, float, float, str]] = []  # (wall s, CPU s of this process, at s, the update ending it)

    def progress(stage: str, done: float, total: int | None, step: str) -> None:
        nonlocal last, last_cpu, where
        now, cpu = time.perf_counter(), time.process_time()
        where = f"{stage} {done:.1f}/{total}" + (f" ({step})" if step else "")
        gaps.append((now - last, cpu - last_cpu, now - started, where))
        if stage_steps:  # the wait was spent in the stage open until now (the next stage opens at its first update)
            wait(stage_steps[-1], now - last)
        if not stage_steps or stage_steps[-1].label != stage:
            stages.close()
            stage_steps.append(stages.enter_context(run.measure(stage, updates=0, **{"longest wait s": 0.0})))
        stage_steps[-1].extra["updates"] += 1
        print(f"{now - started:7.1f} s (+{now - last:5.1f} s wall, +{cpu - last_cpu:5.1f} s CPU here)  {where}",
              flush=True)
        last, last_cpu = now, cpu

    label = f"demo ({args.matches} x {args.cycles} cycles)"
    with run.measure(label) as whole:
        def current() -> Step:
            return stage_steps[-1] if stage_steps else whole

        with sampling(sample, os.getpid(), current):
            with stages:
                result = run_demo(args.out, matches=args.matches, cycles=args.cycles, progress=progress)
                end = time.perf_counter()
                gaps.append((end - last, time.process_time() - last_cpu, end - started, "the end of run_demo"))
                wait(stage_steps[-1], end - last)
        top = max([whole, *stage_steps], key=lambda s: s.extra.get("tree RSS MB", 0))
        own, workers, peak_after = peaks[id(top)]
        whole.extra.update({"tree RSS MB": top.extra["tree RSS MB"], "process MB": round(own / 2**20),
                            "workers MB": round(workers / 2**20), "updates": len(gaps) - 1,
                            "longest wait s": round(max(gaps)[0], 1)})

    print("stages (s): " + ", ".join(f"{k} {v:.1f}" for k, v in result.seconds.items()))
    longest = sorted(gaps, reverse=True)[:LONGEST]
    print(f"{len(gaps) - 1} progress updates; the {LONGEST} longest waits between two (wall, CPU of this process, "
          "the update that ended it): " + "; ".join(f"{w:.1f} s, {c:.1f} s, `{what}`" for w, c, _, what in longest))
    tree_mb, wait = whole.extra["tree RSS MB"], longest[0][0]
    print(f"peak RSS of the process tree {tree_mb:,} MB ({whole.extra['process MB']:,} MB the process, "
          f"{whole.extra['workers MB']:,} MB its workers; after `{peak_after}`)")
    print(f"targets: longest wait {wait:.1f} s (target <= {MAX_WAIT_S:g} s: {'met' if wait <= MAX_WAIT_S else 'NOT met'}),"
          f" tree peak {tree_mb:,} MB (target <= {MAX_TREE_MB:,} MB: {'met' if tree_mb <= MAX_TREE_MB else 'NOT met'})")
    run.table("waits", [("wall s", ".1f"), ("CPU s (process)", ".1f"), ("at s", ".0f"), ("ended in", "")],
              [[round(w, 2), round(c, 2), round(at, 1), what] for w, c, at, what in longest])
    run.table("targets", [("target", ""), ("limit", ""), ("measured", ""), ("where", ""), ("met", "")],
              [["longest wait between two progress updates", f"{MAX_WAIT_S:g} s", f"{wait:.1f} s", longest[0][3],
                wait <= MAX_WAIT_S],
               ["peak RSS of the process tree", f"{MAX_TREE_MB:,} MB", f"{tree_mb:,} MB", f"after {peak_after}",
                tree_mb <= MAX_TREE_MB]])
    run.table("stages", [("stage", ""), ("seconds", ".1f")], [[k, round(v, 2)] for k, v in result.seconds.items()])
    run.save(args.json, args.results)


if __name__ == "__main__":
    main()
