"""Time `pylogmine ingest` of one full match (rcg ~22 MB + rcl ~12.5 MB) into a fresh database.

Prints seconds for the whole CLI call (start-up included) of `ingest --no-build` (ingest alone), for the
uncompressed pair and for the .gz pair, each as a ratio to `cat` (`zcat` for .gz) of the same files; then of
`ingest` of the .gz pair with its build (every view, the stored tables of the match); and the peak RSS of each.
The host's speed drifts by up to a third over minutes, so it also times a fixed CPU loop on both cores
before and after, and prints the ingest time as a multiple of it: that ratio is what compares across runs.
Usage: python benchmarks/ingest.py [STEM]   (default: the first full match in ../shared/data/robocup/full)
       python benchmarks/ingest.py --jsonl [STEM]   the same match as JSONL (exported with `pylogmine export-jsonl`)
       against its rcg+rcl, and the time to answer "already loaded" for it
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import gzip
import os
import resource
import subprocess
import tempfile
import time
DEFAULT = ROOT.parent / "shared" / "data" / "robocup" / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"


def timed(cmd: list[str], repeat: int = 3) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - start)
    return best


def ingest_time(files: list[Path], work: Path, repeat: int = 3, build: bool = False) -> float:
    best = float("inf")
    # the console script pip installed beside this interpreter (a pyenv or asdf shim on PATH adds ~0.2 s of bash)
    script = Path(sys.executable).parent / "pylogmine"
    prefix = [str(script)] if script.exists() else [sys.executable, "-m", "pylogmine"]
    for i in range(repeat):
        db = work / f"bench{i}.duckdb"
        start = time.perf_counter()
        subprocess.run([*prefix, "ingest", *map(str, files), "--db", str(db), *([] if build else ["--no-build"])],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - start)
        db.unlink()
    return best


def reference_loop() -> float:
    """Seconds for a fixed pure-Python loop run on both cores at once (the slower of the two)."""
    code = "import time; t = time.perf_counter(); sum(i * i for i in range(10**7)); print(time.perf_counter() - t)"
    runs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True) for _ in range(2)]
    return max(float(run.communicate()[0]) for run in runs)


def main() -> None:
    base = Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT
    before = reference_loop()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        gz = [base.with_suffix(".rcg.gz"), base.with_suffix(".rcl.gz")]
        plain = []
        for f in gz:
            out = work / f.name[:-3]
            out.write_bytes(gzip.decompress(f.read_bytes()))
            plain.append(out)
        mb = sum(p.stat().st_size for p in plain) / 1e6
        times: dict[str, float] = {}
        for label, files in (("plain", plain), ("gz", gz)):
            cat = timed(["zcat" if label == "gz" else "cat", *map(str, files)])
            seconds = ingest_time(files, work)
            times[label] = seconds
            print(f"{label:5s} {mb:.1f} MB: ingest {seconds:.2f} s (whole CLI call, --no-build), cat {cat:.3f} s, "
                  f"ratio {seconds / cat:.0f}x")
        ingest_rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        times["build"] = ingest_time(gz, work, repeat=1, build=True)
        print(f"gz    {mb:.1f} MB: ingest + build {times['build']:.2f} s (whole CLI call, every view built)")
    loop = (before + reference_loop()) / 2
    print(f"reference loop {loop:.2f} s (before {before:.2f}): ingest = {times['plain'] / loop:.2f}x it plain, "
          f"{times['gz'] / loop:.2f}x gz")
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"peak RSS: ingest {ingest_rss:.0f} MB, ingest + build {rss:.0f} MB; targets <= 1.5 s for the plain pair, "
          f"<= 4 s for ingest + build")


def cli_prefix() -> list[str]:
    script = Path(sys.executable).parent / "pylogmine"
    return [str(script)] if script.exists() else [sys.executable, "-m", "pylogmine"]


def run_cpu(cmd: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds (user + system, of the child) of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def jsonl_case(base: Path, repeat: int = 2) -> None:
    """JSONL ingest of one match against the rcg+rcl ingest of the same match (target: within 2x), and the
    re-ingest of the JSONL file, answered from the file hash (target: well under a second)."""
    prefix = cli_prefix()
    pair = [str(base.with_suffix(".rcg.gz")), str(base.with_suffix(".rcl.gz"))]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        subprocess.run([*prefix, "ingest", *pair, "--db", str(work / "src.duckdb")], check=True, stdout=subprocess.DEVNULL)
        subprocess.run([*prefix, "export-jsonl", "--db", str(work / "src.duckdb"), "--out", str(work)], check=True,
                       stdout=subprocess.DEVNULL)
        jsonl = work / f"{base.name}.jsonl.gz"
        best: dict[str, tuple[float, float]] = {}
        for label, files in (("rcg+rcl", pair), ("jsonl", [str(jsonl)])):
            for i in range(repeat):
                db = work / f"{label}{i}.duckdb"
                timing = run_cpu([*prefix, "ingest", *files, "--db", str(db)])
                best[label] = min(best.get(label, timing), timing)
                if i < repeat - 1:
                    db.unlink()
        again = min(run_cpu([*prefix, "ingest", str(jsonl), "--db", str(work / f"jsonl{repeat - 1}.duckdb")])
                    for _ in range(repeat))
        start = run_cpu([sys.executable, "-c", "import pylogmine.cli"])
    for label, (wall, cpu) in best.items():
        print(f"{label:8s} ingest {wall:.2f} s wall, {cpu:.2f} s CPU (whole CLI call)")
    ratio_wall = best["jsonl"][0] / best["rcg+rcl"][0]
    ratio_cpu = best["jsonl"][1] / best["rcg+rcl"][1]
    print(f"jsonl / rcg+rcl: {ratio_wall:.2f}x wall, {ratio_cpu:.2f}x CPU (target <= 2x)")
    print(f"already loaded (jsonl again): {again[0]:.2f} s wall, of which {start[0]:.2f} s is the CLI start-up "
          f"(target well under 1 s)")
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    if "--jsonl" in sys.argv[1:]:
        rest = [a for a in sys.argv[1:] if a != "--jsonl"]
        jsonl_case(Path(rest[0]) if rest else DEFAULT)
    else:
        main()
