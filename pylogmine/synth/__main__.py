"""`python -m pylogmine.synth OUT_DIR [--matches N] [--seed S] ...`: write a synthetic league."""

from __future__ import annotations

import argparse
import time

from .league import TEAM_POOL, generate_league


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pylogmine.synth", description=__doc__)
    ap.add_argument("out_dir")
    ap.add_argument("--matches", type=int, default=2)
    ap.add_argument("--teams", type=int, default=2, help=f"2 to {len(TEAM_POOL)}")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cycles", type=int, default=6000)
    ap.add_argument("--gz", action="store_true", help="gzip the rcg and rcl")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    for m in generate_league(a.out_dir, a.matches, a.seed, n_teams=a.teams, cycles=a.cycles, gz=a.gz):
        print(f"{m.rcg.name}  {m.rcl.name}  {m.truth.name}  kicks={m.kicks}")
    print(f"{a.matches} match(es) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
