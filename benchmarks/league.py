"""Flat per match: each stage's CPU seconds and memory per match on generated leagues of 1, 4 and 16 full matches.

    nice python benchmarks/league.py [--matches 1,4,16] [--cycles 6000] [--support-per-match 50] [--team Power_A]
                                     [--seed 0] [--workdir DIR] [--keep]

One seeded league of 4 teams is generated once (`python -m pylogmine.synth`, which runs generate_league; the
first N matches of a longer league are the league of N). For each N, a fresh database gets the first N matches
and each stage runs as a user runs it, one `pylogmine` command in a subprocess, whose own CPU seconds and peak RSS
come from the kernel (os.wait4) and whose process tree's resident memory is sampled every 0.2 s (learn's fitting
workers are separate processes):

    ingest       pylogmine ingest --no-build (the gz rcg + rcl of the N matches)
    goal labels  pylogmine build --select kick_outcome --select tackle_outcome --select team_summary
    build        pylogmine build (every other view and stored table)
    mining       pylogmine mine --min-support SUPPORT_PER_MATCH * N --gap 1 --max-len 3
    summary      pylogmine summarize --team TEAM --length 3 --k 10
    learning     pylogmine learn --action kick --feature-sets S,S+B --models RandomForestRegressor

Per stage and N it prints the CPU seconds per match (the summary's per team match: it reads one team's windows),
the peak RSS and the ratio of the per-match CPU to that at the smallest N; the targets are at most 1.2x at 16 and
under 4 GB for every stage. A stage whose ratio passes 1.1x (the drift of the shared host's CPU time between
runs) grows faster than linearly. Then it projects a 1,000-match archive per stage from the measured figures, and
says which of this machine's resources (cores, memory, free disk) runs out first. Results go to
benchmarks/results/league.json and, through benchmarks/readme.py, into the README.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from harness import Run, cli, parser, tree_rss
from readme import kept_table

DEFAULT_MATCHES = (1, 4, 16)
STAGES = ("ingest", "goal labels", "build", "mining", "summary", "learning")
GOAL_TABLES = ("kick_outcome", "tackle_outcome", "team_summary")
#: the archive the projection is for, in matches
ARCHIVE = 1000
#: per-match CPU at the largest N over that at the smallest: the target, and past what a stage grows faster than
#: linearly (the CPU seconds of one command drift by about this much on the shared host)
TARGET_RATIO = 1.2
GROWTH_RATIO = 1.1
RSS_TARGET_MB = 4096
#: a later peak RSS within this factor of the earlier one is the same (one command's peak varies by a few per cent
#: from run to run): the stage's memory is taken as flat
MEMORY_NOISE = 1.05
#: the stages whose data lives in DuckDB: what their peak RSS gains per match is DuckDB's buffer pool filling up
#: to its memory cap, past which DuckDB evicts and spills to the temp directory instead of growing; their line stops
#: at the cap plus DUCKDB_SLACK_MB for what the process holds outside the pool. Checked for the build: under a
#: 954 MB cap (`--memory-limit 1GB`) it built 4 full matches in about 1.1 GB, against 1.3 GB uncapped, at about the
#: CPU it took uncapped. Summary and learning also hold their data in Python (the windows; the kick frame and the
#: fitting workers), and learning's process still reached 1.2 GB under that cap: their line does not stop.
DUCKDB_BOUND = ("ingest", "goal labels", "build", "mining")
DUCKDB_SLACK_MB = 512
MB = 2**20
_UNITS = {"bytes": 1, "KB": 1e3, "MB": 1e6, "GB": 1e9, "TB": 1e12, "KiB": 2**10, "MiB": 2**20, "GiB": 2**30,
          "TiB": 2**40}


@dataclass(frozen=True)
class Match:
    """One generated match: its two log files and what truth.json says of it."""

    files: tuple[Path, Path]
    teams: tuple[str, str]
    score: tuple[int, int]


@dataclass(frozen=True)
class Figure:
    """One stage at one N: `per` is what its per-match figures divide by (N, or the summarised team's matches)."""

    stage: str
    n: int
    per: int
    cpu: float
    wall: float
    rss_mb: float
    tree_mb: float
    db_bytes: int
    added_bytes: int
    work: str = ""

    @property
    def per_match(self) -> float:
        return self.cpu / self.per

    @property
    def memory_mb(self) -> float:
        """The most this stage held at once: its largest process or its whole tree, whichever is more."""
        return max(self.rss_mb, self.tree_mb)


@dataclass(frozen=True)
class Projection:
    """A stage's figures at ARCHIVE matches, from its smallest and largest N."""

    stage: str
    ratio: float
    exponent: float
    cpu_hours: float
    memory_mb: float
    memory_per_match_mb: float
    duckdb_cap_at: float | None
    out_of_memory_at: float
    db_bytes: float
    under_target: bool

    @property
    def superlinear(self) -> bool:
        return self.ratio > GROWTH_RATIO


def match_list(text: str) -> list[int]:
    """`1,4,16` -> [1, 4, 16] (sorted, each at least 1)."""
    try:
        values = sorted({int(part) for part in text.split(",") if part.strip()})
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of match counts: {text!r}") from None
    if not values or values[0] < 1:
        raise argparse.ArgumentTypeError(f"match counts are whole numbers of at least 1: {text!r}")
    return values


def even_cycles(text: str) -> int:
    value = int(text)
    if value < 2 or value % 2:
        raise argparse.ArgumentTypeError("cycles must be an even number >= 2 (two halves)")
    return value


def read_league(folder: Path) -> list[Match]:
    """The generated matches in league order (their names start with the kick-off time, 15 minutes apart)."""
    matches = []
    for truth in sorted(folder.glob("*.truth.json")):
        doc = json.loads(truth.read_text())
        matches.append(Match((folder / doc["rcg"], folder / doc["rcl"]),
                             (doc["teams"]["l"]["name"], doc["teams"]["r"]["name"]),
                             (doc["score"]["l"], doc["score"]["r"])))
    return matches


def commands(db: Path, matches: Sequence[Match], args: argparse.Namespace, out: Path) -> list[list[str]]:
    """The command line of each stage, in STAGES order."""
    base = [*cli()]
    on = ["--db", str(db)]
    return [
        [*base, "ingest", "--no-build", *on, *(str(f) for m in matches for f in m.files)],
        [*base, "build", *on, *(x for table in GOAL_TABLES for x in ("--select", table))],
        [*base, "build", *on],
        [*base, "mine", *on, "--min-support", str(args.support_per_match * len(matches)), "--gap", "1",
         "--max-len", "3"],
        [*base, "summarize", *on, "--team", args.team, "--length", "3", "--k", "10"],
        [*base, "learn", *on, "--action", "kick", "--feature-sets", "S,S+B", "--models", "RandomForestRegressor",
         "--out", str(out)],
    ]


def file_bytes(db: Path) -> int:
    """The database's size on disk: the file and its write-ahead log, if one is left."""
    return sum(p.stat().st_size for p in (db, db.with_name(db.name + ".wal")) if p.exists())


def query(db: Path, sql: str) -> list[dict]:
    """Rows of a query, through `pylogmine sql --json` (this process stays small: a child's peak RSS counts from
    its parent's at the fork)."""
    done = subprocess.run([*cli(), "sql", "--db", str(db), "--json", sql], capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"query on {db} failed: {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout)


def check_goals(db: Path, matches: Sequence[Match]) -> int:
    """The goal stage labelled every match, and team_summary's goals are the generated scores; returns the kicks."""
    expected: dict[str, int] = {}
    for m in matches:
        for team, goals in zip(m.teams, m.score):
            expected[team] = expected.get(team, 0) + goals
    rows = query(db, "select team, sum(goals)::int as goals from team_summary group by team")
    found = {r["team"]: r["goals"] for r in rows}
    if found != expected:
        raise SystemExit(f"{db}: team_summary's goals {found} are not the generated scores {expected}")
    (kicks,) = query(db, "select count(*) as kicks, count(distinct log_id) as logs from kick_outcome")
    if kicks["logs"] != len(matches):
        raise SystemExit(f"{db}: kick_outcome labels {kicks['logs']} of {len(matches)} matches")
    return kicks["kicks"]


def size_mb(text: str) -> float:
    """A size as DuckDB prints a setting ('7.6 GiB', '512.0 MiB'), in MiB."""
    number, unit = text.split()
    return float(number) * _UNITS[unit] / MB


def work_done(db: Path, learn_out: Path, kicks: int) -> tuple[dict[str, str], float]:
    """How much each stage had to do at this N, by stage (rows read or written, patterns, windows, fits), and the
    DuckDB memory cap the commands ran under (MiB)."""
    (row,) = query(db, "select (select count(*) from agent_action) as commands, "
                       "(select count(*) from action_symbol) as symbols, (select count(*) from pattern) as patterns, "
                       "(select count(*) from summary_element) as windows, current_setting('memory_limit') as cap")
    records = json.loads((learn_out / "results.json").read_text())["records"]
    fits = sum(1 for r in records if r.get("status") == "ok")
    return ({"ingest": f"{row['commands']:,} commands", "goal labels": f"{kicks:,} kicks",
             "build": f"{row['symbols']:,} action symbols", "mining": f"{row['patterns']:,} patterns",
             "summary": f"{row['windows']:,} windows", "learning": f"{fits} of {len(records)} fits"},
            size_mb(row["cap"]))


def measure_league(run: Run, n: int, matches: Sequence[Match], args: argparse.Namespace,
                   folder: Path) -> tuple[list[Figure], float]:
    """Every stage on a fresh database of the first n matches; and DuckDB's memory cap (MiB) they ran under."""
    folder.mkdir(parents=True, exist_ok=True)
    db, out = folder / "league.duckdb", folder / "learn"
    team_matches = sum(1 for m in matches if args.team in m.teams)
    measured, size, kicks = [], 0, 0
    for stage, cmd in zip(STAGES, commands(db, matches, args, out)):
        step, _ = run.command(f"N={n} {stage}", cmd, sample=lambda pid: sum(tree_rss(pid)))
        now = file_bytes(db)
        measured.append((stage, step, now, now - size))
        size = now
        if stage == "goal labels":
            kicks = check_goals(db, matches)
    work, cap = work_done(db, out, kicks)
    print(f"N={n}: " + ", ".join(f"{stage} {what}" for stage, what in work.items())
          + f"; database {size / MB:,.0f} MB; DuckDB's memory cap {cap:,.0f} MB")
    return [Figure(stage, n, team_matches if stage == "summary" else n, step.cpu, step.wall, step.rss_mb,
                   step.extra.get("tree RSS MB", 0), now, added, work[stage])
            for stage, step, now, added in measured], cap


def project(figures: Sequence[Figure], memory_mb: float, duckdb_cap_mb: float | None = None) -> Projection:
    """One stage at ARCHIVE matches. CPU: the growth exponent of its total between the smallest and the largest
    N, never below 1 (a stage is not taken to get cheaper per match past what was measured). Memory: a straight
    line through the smallest and largest N (a fixed start plus what each match adds), flat when the peak grew by
    less than MEMORY_NOISE; with `duckdb_cap_mb` (a DUCKDB_BOUND stage) it stops at the cap plus DUCKDB_SLACK_MB;
    where it meets `memory_mb` is where the stage runs out. Disk: what the stage added to the database per match
    at the largest N (none when the file shrank). The summary's figures are per team match: the archive has
    ARCHIVE times the team's share of them."""
    first, last = figures[0], figures[-1]
    share = last.per / last.n
    target = ARCHIVE * share
    ratio = last.per_match / first.per_match if first.per_match > 0 else math.inf
    exponent = (math.log(last.cpu / first.cpu) / math.log(last.per / first.per)
                if last.per > first.per and first.cpu > 0 and last.cpu > 0 else 1.0)
    cpu = last.cpu * (target / last.per) ** max(exponent, 1.0)
    grows = last.per > first.per and last.memory_mb > first.memory_mb * MEMORY_NOISE
    slope = (last.memory_mb - first.memory_mb) / (last.per - first.per) if grows else 0.0

    def reaches(mb: float) -> float:
        """The league size at which the line reaches `mb`."""
        if last.memory_mb >= mb:
            return float(last.n)
        return (last.per + (mb - last.memory_mb) / slope) / share if slope > 0 else math.inf

    ceiling = math.inf if duckdb_cap_mb is None else max(last.memory_mb, duckdb_cap_mb + DUCKDB_SLACK_MB)
    memory = min(ceiling, last.memory_mb + slope * (target - last.per))
    runs_out = reaches(memory_mb) if ceiling > memory_mb else math.inf
    cap_at = None if duckdb_cap_mb is None else reaches(duckdb_cap_mb)
    return Projection(last.stage, ratio, exponent, cpu / 3600, memory, slope, cap_at, runs_out,
                      max(0, last.added_bytes) / last.n * ARCHIVE, all(f.memory_mb < RSS_TARGET_MB for f in figures))


def by_stage(figures: Iterable[Figure]) -> dict[str, list[Figure]]:
    grouped: dict[str, list[Figure]] = {}
    for f in figures:
        grouped.setdefault(f.stage, []).append(f)
    return grouped


def machine_memory_mb() -> float:
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / MB


def _finite(value: float) -> float | None:
    """None (printed '-') for a resource that does not run out."""
    return None if math.isinf(value) else value


def limits(projections: Sequence[Projection], figures: Sequence[Figure], cores: int, memory_mb: float,
           free_bytes: int, duckdb_cap_mb: float) -> tuple[list[list], str]:
    """The limits table's rows (resource, this machine, per match at the largest N, what ARCHIVE matches need,
    the matches at which it runs out, whether it is the first to) and a sentence saying what ends the archive."""
    last_n = max(f.n for f in figures)
    cpu_per_match = sum(f.cpu for f in figures if f.n == last_n) / last_n
    cpu_hours = sum(p.cpu_hours for p in projections)
    worst = min(projections, key=lambda p: (p.out_of_memory_at, -p.memory_mb))
    db_per_match = max(f.db_bytes for f in figures if f.n == last_n) / last_n
    disk_out = free_bytes / db_per_match if db_per_match > 0 else math.inf
    at = min(disk_out, worst.out_of_memory_at)
    first = None if math.isinf(at) else "disk" if disk_out <= worst.out_of_memory_at else "memory"
    rows = [
        ["CPU", f"{cores} cores", f"{cpu_per_match:,.0f} s (all stages)",
         f"{cpu_hours:,.1f} CPU h, {cpu_hours / cores / 24:,.1f} days of all {cores} cores", None, False],
        ["memory", f"{memory_mb / 1024:,.1f} GiB (DuckDB's cap {duckdb_cap_mb / 1024:,.1f} GiB)",
         f"{worst.stage}: +{worst.memory_per_match_mb:,.0f} MB" if worst.memory_per_match_mb else "flat, every stage",
         f"{worst.memory_mb / 1024:,.1f} GiB ({worst.stage})", _finite(worst.out_of_memory_at), first == "memory"],
        ["disk (database)", f"{free_bytes / 1e9:,.1f} GB free", f"{db_per_match / 1e6:,.0f} MB",
         f"{db_per_match * ARCHIVE / 1e9:,.1f} GB", _finite(disk_out), first == "disk"],
    ]
    what = ("the database fills the free disk" if first == "disk"
            else f"{worst.stage} needs more than the machine's {memory_mb / 1024:.1f} GiB")
    if math.isinf(at):
        return rows, (f"neither memory nor disk runs out; a {ARCHIVE:,}-match archive costs {cpu_hours:,.1f} CPU h "
                      f"({cpu_hours / cores:,.1f} h on all {cores} cores at best)")
    when = "before" if at < ARCHIVE else "after"
    return rows, (f"{first} ends it first: {what} at ~{at:,.0f} matches, {when} the {ARCHIVE:,}-match archive "
                  f"(which costs {cpu_hours:,.1f} CPU h, {cpu_hours / cores:,.1f} h on all {cores} cores at best)")


def not_run_note(figures: Sequence[Figure], measured: Sequence[int], cores: int) -> str:
    """What the results must say when a default N above the largest measured one was left out (to save time): how
    long it would have taken, from this run."""
    last = max(measured)
    skipped = [n for n in DEFAULT_MATCHES if n > last]
    if not skipped:
        return ""
    cpu = sum(f.cpu for f in figures if f.n == last) / last
    wall = sum(f.wall for f in figures if f.n == last) / last
    takes = " and ".join(f"{n} matches would take ~{n * wall / 60:,.0f} min" for n in skipped)
    return (f"N = {', '.join(map(str, skipped))} not run: at this run's {cpu:,.0f} s of CPU and {wall:,.0f} s wall "
            f"per match (all stages at N = {last}), {takes} on this {cores}-CPU host shared with other work")


def keep_tables(run: Run, figures: Sequence[Figure], projections: Sequence[Projection],
                limit_rows: list[list]) -> None:
    """The three tables the README shows: every stage at every N, the projection, and the machine's limits."""
    base = figures[0].n
    last = max(f.n for f in figures)
    firsts = {f.stage: f for f in reversed(figures)}
    run.table("stages", [("stage", ""), ("N", ","), ("matches", ","), ("work", ""), ("CPU s", ".1f"),
                         ("CPU s / match", ".2f"), (f"x N={base}", ".2f"), ("peak RSS MB", ",.0f"),
                         ("tree RSS MB", ",.0f"), ("wall s", ".1f"), ("database MB", ",.0f")],
              [[f.stage, f.n, f.per, f.work, f.cpu, f.per_match, f.per_match / firsts[f.stage].per_match, f.rss_mb,
                f.tree_mb, f.wall, f.db_bytes / MB] for f in sorted(figures, key=lambda f: STAGES.index(f.stage))])
    run.table("projection", [("stage", ""), (f"x N={base} at N={last}", ".2f"), ("CPU exponent", ".2f"),
                             ("faster than linear", ""), (f"CPU h for {ARCHIVE:,}", ",.2f"),
                             ("MB more per match", ",.0f"), ("DuckDB's cap at matches", ",.0f"),
                             (f"memory GiB at {ARCHIVE:,}", ",.1f"), ("out of memory at matches", ",.0f"),
                             (f"database GB for {ARCHIVE:,}", ",.1f"), ("under 4 GB", "")],
              [[p.stage, p.ratio, p.exponent, p.superlinear, p.cpu_hours, p.memory_per_match_mb,
                None if p.duckdb_cap_at is None else _finite(p.duckdb_cap_at), p.memory_mb / 1024,
                _finite(p.out_of_memory_at), p.db_bytes / 1e9, p.under_target] for p in projections])
    run.table("limits", [("resource", ""), ("this machine", ""), (f"per match at N={last}", ""),
                         (f"{ARCHIVE:,} matches need", ""), ("runs out at matches", ",.0f"), ("first", "")],
              limit_rows)


def generate(run: Run, folder: Path, args: argparse.Namespace) -> list[Match]:
    """The league's matches: generated once for the largest N, or those a kept --workdir already holds."""
    wanted = max(args.matches)
    league = read_league(folder) if folder.is_dir() else []
    if len(league) < wanted:
        run.command(f"generate {wanted} matches of {args.cycles} cycles",
                    [sys.executable, "-m", "pylogmine.synth", folder, "--matches", wanted, "--teams", 4,
                     "--seed", args.seed, "--cycles", args.cycles, "--gz"])
        league = read_league(folder)
    return league[:wanted]


def report(figures: Sequence[Figure], projections: Sequence[Projection], verdict: str) -> None:
    """The verdicts: which stages grow faster than linearly, the two targets, and what ends the archive."""
    first, last = min(f.n for f in figures), max(f.n for f in figures)
    if first == last:
        print(f"one league size (N={last}): no growth measured")
    else:
        grows = [f"{p.stage} {p.ratio:.2f}x" for p in projections if p.superlinear]
        print(f"faster than linearly (per-match CPU at N={last} over {GROWTH_RATIO}x that at N={first}): "
              + (", ".join(grows) or "none"))
        over = [p.stage for p in projections if p.ratio > TARGET_RATIO]
        print(f"target {TARGET_RATIO}x at 16" + ("" if last == 16 else f" (measured at N={last})")
              + ": " + (f"missed by {', '.join(over)}" if over else "met by every stage"))
    heavy = [p.stage for p in projections if not p.under_target]
    print(f"peak RSS under {RSS_TARGET_MB:,} MB: " + (f"not for {', '.join(heavy)}" if heavy else "every stage"))
    print(f"{ARCHIVE:,}-match archive: {verdict}")


def main() -> int:
    p = parser(__doc__)
    p.add_argument("--matches", type=match_list, default=list(DEFAULT_MATCHES),
                   help="league sizes, comma-separated (default: 1,4,16)")
    p.add_argument("--cycles", type=even_cycles, default=6000, help="cycles per match (default: 6000, a full match)")
    p.add_argument("--seed", type=int, default=0, help="the league's seed (default: 0)")
    p.add_argument("--support-per-match", type=int, default=50,
                   help="mining's --min-support is this times N (default: 50, ~6%% of a full match's sequences)")
    p.add_argument("--team", default="Power_A", help="the team summarize summarises (default: Power_A)")
    p.add_argument("--workdir", type=Path, help="keep the logs here (and, with --keep, each N's database)")
    p.add_argument("--keep", action="store_true", help="leave each N's database and learn output in --workdir")
    p.add_argument("--memory-limit", help="DuckDB's memory cap in every command, e.g. 3GB (PYLOGMINE_MEMORY_LIMIT; "
                                          "default: pylogmine's, half the machine's memory and at most 8 GB)")
    args = p.parse_args()
    if args.memory_limit:
        os.environ["PYLOGMINE_MEMORY_LIMIT"] = args.memory_limit
    if args.keep and args.workdir is None:
        p.error("--keep needs --workdir")
    # a capped run is another experiment: its figures go to their own results file
    run = Run("league_memory_limit" if args.memory_limit else "league")
    with tempfile.TemporaryDirectory(prefix="pylogmine-league-") as tmp:
        work = args.workdir or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        free = shutil.disk_usage(work).free
        league = generate(run, work / f"logs-seed{args.seed}-{args.cycles}", args)
        if args.team not in league[0].teams:
            p.error(f"--team {args.team!r} does not play the first match ({' vs '.join(league[0].teams)})")
        figures: list[Figure] = []
        for n in args.matches:
            folder = work / f"n{n}"
            shutil.rmtree(folder, ignore_errors=True)
            measured, cap = measure_league(run, n, league[:n], args, folder)
            figures += measured
            if not args.keep:
                shutil.rmtree(folder)
    cores, memory = os.cpu_count() or 1, machine_memory_mb()
    projections = [project(group, memory, cap if stage in DUCKDB_BOUND else None)
                   for stage, group in by_stage(figures).items()]
    rows, verdict = limits(projections, figures, cores, memory, free, cap)
    keep_tables(run, figures, projections, rows)
    run.note = not_run_note(figures, args.matches, cores)
    for name in run.tables:
        print("\n".join(["", *kept_table({"script": run.script, "tables": run.tables}, name)]))
    print()
    report(figures, projections, verdict)
    run.save(args.json, args.results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
