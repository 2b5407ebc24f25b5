"""What every benchmark shares: where the data is, how a step is measured, and where the figures go.

The machine is shared and its speed drifts, so a wall time alone does not compare across days. Each measured step
records wall and CPU seconds, the peak RSS, and the load average while it ran; each run also times a fixed CPU loop
in the same process (`reference_loop`, at the start and again at the end), and a figure divided by that loop is what
compares between runs. CPU seconds count this process, its finished children and its live descendants (a worker
pool, Spark's JVM), read from /proc. Results are printed and written as JSON to benchmarks/results/<name>.json,
with the command that produced them; benchmarks/readme.py makes the README's figure tables from those files.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shlex
import subprocess
import sys
import threading
import time
from contextlib import contextmanager, nullcontext
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
ROBOCUP = DATA / "robocup"
FULL_MATCH = ROBOCUP / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"
#: the full matches' stems (rcg + rcl), in name order
FULL_MATCHES = sorted(p.with_name(p.name[:-len(".rcg.gz")]) for p in (ROBOCUP / "full").glob("*.rcg.gz"))
REAL_2018 = ROBOCUP / "real" / "20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz"
RESULTS = ROOT / "benchmarks" / "results"

# a benchmark measures the checkout it is in, in this process and in the `pylogmine` commands it starts, whatever
# copy of the package is installed
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])


def match_files(stem: Path) -> list[Path]:
    """The .rcg.gz and .rcl.gz of a match stem that exist (a partial log may have only one)."""
    return [p for p in (stem.with_name(stem.name + ".rcg.gz"), stem.with_name(stem.name + ".rcl.gz")) if p.exists()]


def cli() -> list[str]:
    """The `pylogmine` console script beside this interpreter (a pyenv or asdf shim on PATH adds ~0.2 s of bash),
    else `python -m pylogmine`."""
    script = Path(sys.executable).parent / "pylogmine"
    return [str(script)] if script.exists() else [sys.executable, "-m", "pylogmine"]


def reference_loop() -> float:
    """Seconds for a fixed pure-Python loop in this process: the yardstick for figures from different days."""
    start = time.perf_counter()
    sum(i * i for i in range(5 * 10**6))
    return time.perf_counter() - start


_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _live_descendants_cpu() -> float:
    """CPU seconds of this process's live descendants (and of the children they reaped), from /proc/<pid>/stat.

    A process is counted here while it lives and in RUSAGE_CHILDREN once this process has reaped it, never in both.
    """
    try:
        entries = [e for e in os.listdir("/proc") if e.isdigit()]
    except OSError:
        return 0.0
    parent: dict[int, int] = {}
    ticks: dict[int, int] = {}
    for entry in entries:
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        parent[int(entry)] = int(fields[1])
        ticks[int(entry)] = sum(int(x) for x in fields[11:15])  # utime, stime, cutime, cstime
    me, total = os.getpid(), 0
    for pid in parent:
        p = parent[pid]
        while p not in (0, 1, me) and p in parent:
            p = parent[p]
        if p == me:
            total += ticks[pid]
    return total / _TICK


def cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime + _live_descendants_cpu()


def _hwm_mb(pid: int | str) -> float:
    """A live process's peak resident memory (VmHWM, MB) since its last exec; 0 when it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            return next((int(line.split()[1]) / 1024 for line in f if line.startswith("VmHWM")), 0.0)
    except OSError:
        return 0.0


def _peak_rss_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, kids) / 1024


def _tree(pid: int) -> list[int]:
    """A process and all its live descendants, from /proc (Linux)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parent = int(f.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
            children.setdefault(parent, []).append(int(entry))
    found, stack = [], [pid]
    while stack:
        p = stack.pop()
        found.append(p)
        stack += children.get(p, [])
    return found


def tree_rss(pid: int) -> tuple[int, int]:
    """Resident bytes of a process and of all its descendants together, from /proc (Linux): the kernel's peak RSS
    is one process's, a worker pool's memory is the sum."""
    own, others = 0, 0
    for p in _tree(pid):
        try:
            with open(f"/proc/{p}/status") as f:
                rss = next((int(line.split()[1]) * 1024 for line in f if line.startswith("VmRSS")), 0)
        except OSError:
            rss = 0
        own, others = (rss, others) if p == pid else (own, others + rss)
    return own, others


def _tree_hwm_mb(pid: int) -> float:
    """The largest peak resident memory (VmHWM, MB) of one process of the tree: the kernel's figure for a command
    and the children it waited for, without what a vforked command inherits from this process."""
    return max((_hwm_mb(p) for p in _tree(pid)), default=0.0)


def _watch(sample: Callable[[int], int], pid: int, stop: threading.Event, into: Callable[[], Step]) -> None:
    """Keep the largest of `sample(pid)` (bytes) in into().extra["tree RSS MB"] until `stop` is set."""
    while True:
        mb = round(sample(pid) / 2**20)
        step = into()
        step.extra["tree RSS MB"] = max(step.extra.get("tree RSS MB", 0), mb)
        if stop.wait(0.2):
            return


@contextmanager
def sampling(sample: Callable[[int], int], pid: int, into: Callable[[], Step]) -> Iterator[None]:
    """Call `sample(pid)` (bytes, e.g. the sum of `tree_rss(pid)`) every 0.2 s while the block runs, keeping the
    largest in extra["tree RSS MB"] of the step `into()` returns: the step being measured at that moment, so one
    sampler can follow a run through several steps."""
    stop = threading.Event()
    watcher = threading.Thread(target=_watch, args=(sample, pid, stop, into), daemon=True)
    watcher.start()
    try:
        yield
    finally:
        stop.set()
        watcher.join()


def _format(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    return f"{value:,}" if isinstance(value, int) else f"{value:.4g}"


def _command_line() -> str:
    """How this benchmark was started, as a shell line (with `nice` when it ran niced)."""
    script = Path(sys.argv[0])
    try:
        script = script.resolve().relative_to(ROOT)
    except ValueError:
        pass
    niced = "nice " if os.nice(0) > 0 else ""
    return niced + shlex.join(["python", str(script), *sys.argv[1:]])


@dataclass
class Step:
    """One measured step: wall and CPU seconds, peak RSS (MB), 1-minute load average at its end, and what else the
    script found (rows, accuracy, ...)."""

    label: str
    wall: float = 0.0
    cpu: float = 0.0
    rss_mb: float = 0.0
    load: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Run:
    """The figures of one benchmark run, printed as they come and saved at the end.

    `script` is the results file's stem: the script's name, or script_mode for a script with several modes.
    """

    script: str
    steps: list[Step] = field(default_factory=list)
    tables: dict[str, dict[str, Any]] = field(default_factory=dict)
    command_line: str = field(default_factory=_command_line)
    started: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    load_start: float = field(default_factory=lambda: os.getloadavg()[0])
    reference: float = field(default_factory=reference_loop)
    #: what a reader of the figures must know about this run (what was left out and why); the README's captions
    #: say it
    note: str = ""

    def _done(self, step: Step) -> Step:
        step.load = os.getloadavg()[0]
        self.steps.append(step)
        details = "".join(f", {k} {_format(v)}" for k, v in step.extra.items())
        print(f"{step.label}: {step.wall:.2f} s wall, {step.cpu:.2f} s CPU, peak RSS {step.rss_mb:.0f} MB, "
              f"load {step.load:.1f} ({step.wall / self.reference:.2f}x the reference loop){details}", flush=True)
        return step

    @contextmanager
    def measure(self, label: str, **extra: Any) -> Iterator[Step]:
        """Time the block (the step's `extra` may be filled inside it); peak RSS is this process's or a finished
        child's, whichever is larger, so far."""
        step = Step(label, extra=dict(extra))
        wall, cpu = time.perf_counter(), cpu_seconds()
        yield step
        step.wall = time.perf_counter() - wall
        step.cpu = cpu_seconds() - cpu
        step.rss_mb = _peak_rss_mb()
        self._done(step)

    def command(self, label: str, cmd: Sequence[str | Path], repeat: int = 1,
                before: Callable[[], object] | None = None, relative_to: dict[str, Step] | None = None,
                sample: Callable[[int], int] | None = None, **extra: Any) -> tuple[Step, str]:
        """Run a command `repeat` times (output discarded; `before`, untimed, ahead of each run, e.g. to remove the
        database the last run wrote): the fastest run's wall and CPU seconds, the largest peak RSS of the command's
        own process or of one it waited for (the kernel's figure, or the largest VmHWM of its process tree sampled
        while it ran when the kernel's starts from this process's peak at the spawn), and the last
        run's stderr. `relative_to` names earlier steps whose wall time this one's is
        divided by (`{"x cat": cat}` adds extra["x cat"]). `sample(pid)`, called every 0.2 s while the command
        runs, gives bytes (e.g. the resident memory of its whole process tree, which the kernel's peak of one
        process does not see); the largest goes into extra["tree RSS MB"]. A failing command ends the benchmark."""
        step = Step(label, wall=float("inf"), extra=dict(extra))
        args = [str(c) for c in cmd]
        stderr = ""
        for _ in range(repeat):
            if before is not None:
                before()
            start = time.perf_counter()
            inherited = _hwm_mb("self")
            proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            own = Step("the command's own peak")
            with sampling(sample, proc.pid, lambda: step) if sample is not None else nullcontext(), \
                    sampling(lambda pid: int(_tree_hwm_mb(pid) * 2**20), proc.pid, lambda: own):
                stderr = proc.stderr.read() if proc.stderr else ""
            _, status, usage = os.wait4(proc.pid, 0)
            wall = time.perf_counter() - start
            proc.returncode = os.waitstatus_to_exitcode(status)
            if proc.returncode != 0:
                raise SystemExit(f"{shlex.join(args)} failed ({proc.returncode}):\n{stderr[-2000:]}")
            if wall < step.wall:
                step.wall, step.cpu = wall, usage.ru_utime + usage.ru_stime
            # the kernel's figure starts from this process's own peak when the child is spawned with vfork, so
            # it is the child's only when it is larger; otherwise the largest peak of one process of the child's
            # tree, as sampled while it ran
            exact = usage.ru_maxrss / 1024
            step.rss_mb = max(step.rss_mb, exact if exact > inherited * 1.01 else own.extra["tree RSS MB"])
        for name, other in (relative_to or {}).items():
            step.extra[name] = round(step.wall / other.wall, 1)
        return self._done(step), stderr.strip()

    def table(self, name: str, columns: Sequence[tuple[str, str]], rows: Sequence[Sequence[Any]]) -> None:
        """Keep a table of figures for the results file: columns as (name, format spec, e.g. '.3f', '+.3f', ',',
        or '' for text), rows in order. benchmarks/readme.py prints it with those formats."""
        self.tables[name] = {"columns": [{"name": n, "format": f} for n, f in columns],
                             "rows": [list(r) for r in rows]}

    def record(self) -> dict[str, Any]:
        return {"script": self.script, "command": self.command_line, "when": self.started,
                "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "host": platform.node(), "cpus": os.cpu_count(),
                "load_start": self.load_start, "load_end": os.getloadavg()[0], "reference_loop_s": self.reference,
                "reference_loop_end_s": reference_loop(), "steps": [asdict(s) for s in self.steps],
                "tables": self.tables, **({"note": self.note} if self.note else {})}

    def save(self, as_json: bool | str | None = None, results: Path | None = None) -> Path:
        """Write the results file (in `results`, default benchmarks/results); with `as_json` True or '-' also print
        it as JSON, with a path also write it there."""
        record = self.record()
        folder = results or RESULTS
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{self.script}.json"
        text = json.dumps(record, indent=2) + "\n"
        path.write_text(text)
        print(f"reference loop {self.reference:.2f} s at the start, {record['reference_loop_end_s']:.2f} s at the "
              f"end; load {self.load_start:.1f} -> {record['load_end']:.1f}; results: {path}")
        if as_json is True or as_json == "-":
            sys.stdout.write(text)
        elif as_json:
            Path(as_json).write_text(text)
        return path


def parser(doc: str | None, **kwargs: Any) -> argparse.ArgumentParser:
    """An argument parser with the options every benchmark takes (`kwargs` go to ArgumentParser)."""
    kwargs.setdefault("description", (doc or "").splitlines()[0] if doc else None)
    p = argparse.ArgumentParser(**kwargs)
    p.add_argument("--json", nargs="?", const="-", metavar="FILE",
                   help="also print the results as JSON (or write them to FILE)")
    p.add_argument("--results", type=Path, default=RESULTS,
                   help="folder of the results file (default: benchmarks/results)")
    return p
