"""Time to generate one full synthetic match (6000 cycles, rcg + rcl + truth.json); the budget is 10 s.

    python benchmarks/synth.py [--cycles 6000] [--seed 1] [--version 6] [--gz]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import Counter
from pathlib import Path

from pylogmine.synth import generate_match


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=6000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--version", type=int, default=6, choices=(5, 6))
    ap.add_argument("--gz", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        m = generate_match(tmp, a.seed, cycles=a.cycles, version=a.version, gz=a.gz)
        seconds = time.perf_counter() - t0
        truth = json.loads(Path(m.truth).read_text())
        sizes = {p.name: p.stat().st_size for p in (m.rcg, m.rcl, m.truth)}
        shows = sum(1 for line in m.rcg.open("rb") if line.startswith(b"(show ")) if not a.gz else None
        intents = Counter(k["intent"] for k in truth["kicks"])
    print(f"match        {m.stem}")
    print(f"seconds      {seconds:.2f}  (budget 10 s for 6000 cycles)")
    if shows is not None:
        print(f"show lines   {shows}")
    print(f"kicks        {m.kicks}  " + "  ".join(f"{k}={v}" for k, v in sorted(intents.items())))
    for name, size in sizes.items():
        print(f"{size / 1e6:8.1f} MB  {name}")


if __name__ == "__main__":
    main()
