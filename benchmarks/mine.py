"""Time `pylogmine mine` on the real 2018 log's sequences (target: <= 4.5 s whole command, <= 2 GB RSS).

Ingests ../shared/data/robocup/real/20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz (no rcg) into a fresh database,
exports its sequences with `pylogmine export-sequences`, then times the whole CLI call
`pylogmine mine --sequences .. --taxonomy .. --min-support 100 --gap 1 --max-len 3 --patterns ..` (start-up, reading,
counting and writing included; best of --repeat runs) and reports the peak RSS of that process. For comparison on
this machine: DESQ-DFS (Java) 17.9 s, DESQ's counting baseline 104 s; the target is a quarter of DESQ-DFS, on the
domain's nested taxonomy (1-unit / 1-degree leaves). Also times the fixture's second setting (hh.seq, sigma 150,
gamma 1) and the database mode (`mine --db`, symbolisation included). The figures are wall-clock seconds on a
shared machine, so the harness prints the load average, the CPU seconds and the ratio to its reference loop beside
them.

Usage: python benchmarks/mine.py [--repeat N]
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from harness import DATA, REAL_2018, Run, cli, parser

FIXTURE = DATA / "sequences"
TARGET_SECONDS = 4.5
TARGET_RSS_MB = 2048


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    run = Run("mine")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        db = work / "real.duckdb"
        run.command("setup: ingest the real 2018 log", [*cli(), "ingest", REAL_2018, "--db", db])
        run.command("setup: export-sequences", [*cli(), "export-sequences", "--db", db, "--prefix", work / "real"])

        step, report = run.command(
            "real 2018 log, file mode, sigma 100 gamma 1 lambda 3",
            [*cli(), "mine", "--sequences", work / "real.seq", "--taxonomy", work / "real.tax",
             "--min-support", "100", "--gap", "1", "--max-len", "3", "--patterns", work / "real.tsv"],
            repeat=args.repeat)
        verdict = "ok" if step.wall <= TARGET_SECONDS and step.rss_mb < TARGET_RSS_MB else "OVER TARGET"
        print(f"  [{verdict}: <= {TARGET_SECONDS} s, <= {TARGET_RSS_MB} MB; DESQ-DFS 17.9 s]")
        print(f"  {report}")

        _, report = run.command(
            "fixture hh.seq, sigma 150 gamma 1 lambda 3",
            [*cli(), "mine", "--sequences", FIXTURE / "hh.seq.gz", "--taxonomy", FIXTURE / "hh.tax.gz",
             "--min-support", "150", "--gap", "1", "--max-len", "3", "--patterns", work / "hh.tsv"], repeat=args.repeat)
        print(f"  {report}")

        _, report = run.command(
            "real 2018 log, database mode (symbols from agent_action, pattern table written)",
            [*cli(), "mine", "--db", db, "--min-support", "100", "--gap", "1", "--max-len", "3"])
        print(f"  {report}")
    run.save(args.json, args.results)


if __name__ == "__main__":
    main()
