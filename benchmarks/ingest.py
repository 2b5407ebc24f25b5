"""Time `pylogmine ingest` of each full match (rcg ~22 MB + rcl ~12.5 MB) into a fresh database.

Per match, whole CLI calls (start-up included): "ingest alone" (`pylogmine ingest --no-build`) of the uncompressed
pair and of the .gz pair, best of --repeat, each beside `cat` (`zcat` for .gz) of the same files; then "ingest +
build" (`pylogmine ingest`, which builds every view and the stored tables of the match) of the .gz pair, once.
Targets: <= 1.5 s for the plain pair, <= 4 s for ingest + build. Every figure comes with its CPU seconds, the load
average and the ratio to the harness's reference loop, since the host's speed drifts by up to a third in minutes.

Usage: python benchmarks/ingest.py [STEM ...] [--repeat N]   (default: every full match in ../shared/data/robocup/full)
       python benchmarks/ingest.py --jsonl [STEM]   the same match as JSONL (exported with `pylogmine export-jsonl`)
       against its rcg+rcl, and the time to answer "already loaded" for it
"""

from __future__ import annotations

import gzip
import sys
import tempfile
from functools import partial
from pathlib import Path

from harness import FULL_MATCH, FULL_MATCHES, Run, cli, match_files, parser

TARGET_PLAIN_S, TARGET_BUILD_S = 1.5, 4.0


def short(stem: Path) -> str:
    """A match's teams without the timestamp: what a table row needs to tell the matches apart."""
    return stem.name.split("-", 1)[-1]


def ingest_command(files: list[Path], db: Path, build: bool) -> list[str]:
    return [*cli(), "ingest", *map(str, files), "--db", str(db), *([] if build else ["--no-build"])]


def match_case(run: Run, stem: Path, work: Path, repeat: int) -> None:
    """Ingest alone (plain and .gz) and ingest + build (.gz) of one match, each in a fresh database."""
    gz = match_files(stem)
    plain = []
    for f in gz:
        out = work / f.name[:-3]
        out.write_bytes(gzip.decompress(f.read_bytes()))
        plain.append(out)
    mb = round(sum(p.stat().st_size for p in plain) / 1e6, 1)
    db = work / "bench.duckdb"
    fresh = partial(db.unlink, missing_ok=True)
    alone: dict[str, float] = {}
    for kind, files in (("plain", plain), ("gz", gz)):
        cat, _ = run.command(f"{short(stem)}: {'zcat' if kind == 'gz' else 'cat'} {kind}",
                             ["zcat" if kind == "gz" else "cat", *files], repeat=repeat)
        step, _ = run.command(f"{short(stem)}: ingest alone, {kind}", ingest_command(files, db, build=False),
                              repeat=repeat, before=fresh, relative_to={"x cat": cat}, MB=mb)
        alone[kind] = step.wall
    step, _ = run.command(f"{short(stem)}: ingest + build, gz", ingest_command(gz, db, build=True), before=fresh,
                          MB=mb)
    fresh()
    print(f"{short(stem)}: the build is {step.wall - alone['gz']:.2f} s of ingest + build; targets "
          f"<= {TARGET_PLAIN_S} s ingest alone plain ({alone['plain']:.2f} s), <= {TARGET_BUILD_S} s ingest + build "
          f"({step.wall:.2f} s)")


def text_mb(files: list[Path]) -> float:
    """The files' text, uncompressed, in MB: the JSONL of a match is several times its rcg and rcl."""
    return round(sum(len(gzip.decompress(f.read_bytes())) for f in files) / 1e6, 1)


def jsonl_case(run: Run, stem: Path, repeat: int) -> None:
    """JSONL ingest of one match against the rcg+rcl ingest of the same match (target: within 2x), and the
    re-ingest of the JSONL file, answered from the file hash (target: well under a second)."""
    pair = match_files(stem)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        run.command("setup: ingest rcg+rcl", ingest_command(pair, work / "src.duckdb", build=False))
        run.command("setup: export-jsonl", [*cli(), "export-jsonl", "--db", work / "src.duckdb", "--out", work])
        jsonl = work / f"{stem.name}.jsonl.gz"
        db = work / "bench.duckdb"
        fresh = partial(db.unlink, missing_ok=True)
        best = {label: run.command(f"{label}: ingest alone, gz", ingest_command(files, db, build=False),
                                   repeat=repeat, before=fresh, MB=text_mb(files))[0]
                for label, files in (("rcg+rcl", pair), ("jsonl", [jsonl]))}
        again, _ = run.command("jsonl again: already loaded", ingest_command([jsonl], db, build=False),
                               repeat=repeat)
        start, _ = run.command("CLI start-up (import pylogmine.cli)", [sys.executable, "-c", "import pylogmine.cli"],
                               repeat=repeat)
    wall, cpu = best["jsonl"].wall / best["rcg+rcl"].wall, best["jsonl"].cpu / best["rcg+rcl"].cpu
    print(f"jsonl / rcg+rcl: {wall:.2f}x wall, {cpu:.2f}x CPU (target <= 2x)")
    print(f"already loaded (jsonl again): {again.wall:.2f} s wall, of which {start.wall:.2f} s is the CLI start-up "
          f"(target well under 1 s)")
    run.table("targets", [("target", ""), ("limit", ""), ("measured", ""), ("met", "")], [
        ["JSONL ingest / rcg+rcl ingest of the same match (CPU)", "2x", f"{cpu:.2f}x", "yes" if cpu <= 2 else "no"],
        ["JSONL ingest / rcg+rcl ingest of the same match (wall)", "2x", f"{wall:.2f}x", "yes" if wall <= 2 else "no"],
        ["JSONL again: already loaded, whole CLI call", "1 s", f"{again.wall:.2f} s",
         "yes" if again.wall < 1 else "no"],
    ])


def main() -> None:
    p = parser(__doc__)
    p.add_argument("stems", nargs="*", type=Path, help="match paths without .rcg.gz/.rcl.gz (default: the full "
                                                        "matches; --jsonl: the first of them)")
    p.add_argument("--jsonl", action="store_true", help="time the JSONL ingest against the rcg+rcl one instead")
    p.add_argument("--repeat", type=int, help="runs of each timed ingest, the fastest counts (default: 3 for ingest "
                                             "alone, 2 with --jsonl)")
    args = p.parse_args()
    if args.jsonl:
        run = Run("ingest_jsonl")
        jsonl_case(run, args.stems[0] if args.stems else FULL_MATCH, args.repeat or 2)
    else:
        run = Run("ingest")
        with tempfile.TemporaryDirectory() as tmp:
            for stem in args.stems or FULL_MATCHES:
                match_case(run, stem, Path(tmp), args.repeat or 3)
    run.save(args.json, args.results)


if __name__ == "__main__":
    main()
