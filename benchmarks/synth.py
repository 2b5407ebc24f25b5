"""Time to generate one full synthetic match (6000 cycles, rcg + rcl + truth.json); the budget is 10 s.

    python benchmarks/synth.py [--cycles 6000] [--seed 1] [--version 6] [--gz]
"""

from __future__ import annotations

import json
import tempfile
from collections import Counter
from pathlib import Path

from harness import Run, parser

from pylogmine.synth import generate_match

BUDGET_SECONDS = 10.0


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--cycles", type=int, default=6000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--version", type=int, default=6, choices=(5, 6))
    p.add_argument("--gz", action="store_true")
    a = p.parse_args()
    run = Run("synth")
    with tempfile.TemporaryDirectory() as tmp:
        with run.measure(f"generate a match of {a.cycles} cycles (budget {BUDGET_SECONDS:.0f} s for 6000)") as step:
            m = generate_match(tmp, a.seed, cycles=a.cycles, version=a.version, gz=a.gz)
            step.extra.update(kicks=m.kicks)
        truth = json.loads(Path(m.truth).read_text())
        sizes = {p.name: p.stat().st_size for p in (m.rcg, m.rcl, m.truth)}
        shows = sum(1 for line in m.rcg.open("rb") if line.startswith(b"(show ")) if not a.gz else None
        intents = Counter(k["intent"] for k in truth["kicks"])
    print(f"match        {m.stem}")
    if shows is not None:
        print(f"show lines   {shows}")
    print(f"kicks        {m.kicks}  " + "  ".join(f"{k}={v}" for k, v in sorted(intents.items())))
    for name, size in sizes.items():
        print(f"{size / 1e6:8.1f} MB  {name}")
    run.save(a.json, a.results)


if __name__ == "__main__":
    main()
