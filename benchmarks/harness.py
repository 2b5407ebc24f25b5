"""What every benchmark shares: where the data is, how a step is measured, and where the figures go.

The machine is shared and its speed drifts, so a wall time alone does not compare across days. Each measured step
records wall and CPU seconds, the peak RSS (of the process so far, and on Linux of the step alone), and the load
average while it ran; each run also times a fixed CPU loop
in the same process (`reference_loop`), and a figure divided by that loop is what compares between runs.
Results are printed and written as JSON to benchmarks/results/<script>.json, from which README tables are made.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterator

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
ROBOCUP = DATA / "robocup"
FULL_MATCH = ROBOCUP / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"
RESULTS = ROOT / "benchmarks" / "results"


def match_files(stem: Path) -> list[Path]:
    """The .rcg.gz and .rcl.gz of a match stem that exist (a partial log may have only one)."""
    return [p for p in (stem.with_name(stem.name + ".rcg.gz"), stem.with_name(stem.name + ".rcl.gz")) if p.exists()]


def reference_loop() -> float:
    """Seconds for a fixed pure-Python loop in this process: the yardstick for figures from different days."""
    start = time.perf_counter()
    sum(i * i for i in range(5 * 10**6))
    return time.perf_counter() - start


def cpu_seconds() -> float:
    """User and system CPU seconds of this process (all its threads) and its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _peak_rss_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, kids) / 1024


_STATUS = Path("/proc/self/status")


#: the process's peak RSS before the last reset of the kernel's record (so "peak so far" survives the reset)
_peak_before_reset = 0.0


def _reset_step_peak() -> bool:
    """Restart the kernel's record of this process's peak RSS (Linux: clear_refs 5); False where it cannot."""
    global _peak_before_reset
    _peak_before_reset = max(_peak_before_reset, _peak_rss_mb())
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def _step_peak_mb() -> float:
    """This process's peak RSS since the last reset (VmHWM), MB."""
    for line in _STATUS.read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return 0.0


@dataclass
class Step:
    """One measured step: wall and CPU seconds, peak RSS so far and of this step alone (MB; 0 where the platform
    cannot say), 1-minute load average at its end."""

    label: str
    wall: float = 0.0
    cpu: float = 0.0
    rss_mb: float = 0.0
    step_rss_mb: float = 0.0
    load: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Run:
    """The figures of one benchmark run, printed as they come and saved at the end."""

    script: str
    steps: list[Step] = field(default_factory=list)
    reference: float = field(default_factory=reference_loop)

    @contextmanager
    def measure(self, label: str, **extra: Any) -> Iterator[Step]:
        step = Step(label, extra=dict(extra))
        own_peak = _reset_step_peak()
        wall, cpu = time.perf_counter(), cpu_seconds()
        yield step
        step.wall = time.perf_counter() - wall
        step.cpu = cpu_seconds() - cpu
        step.rss_mb = max(_peak_before_reset, _peak_rss_mb())
        step.step_rss_mb = _step_peak_mb() if own_peak else 0.0
        step.load = os.getloadavg()[0]
        self.steps.append(step)
        details = "".join(f", {k} {v}" for k, v in step.extra.items())
        alone = f" ({step.step_rss_mb:.0f} MB in this step)" if own_peak else ""
        print(f"{label}: {step.wall:.2f} s wall, {step.cpu:.2f} s CPU, peak RSS {step.rss_mb:.0f} MB{alone}, "
              f"load {step.load:.1f} ({step.wall / self.reference:.1f}x the reference loop){details}", flush=True)

    def save(self, as_json: bool = False) -> Path:
        RESULTS.mkdir(parents=True, exist_ok=True)
        record = {"script": self.script, "when": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "host": platform.node(),
                  "cpus": os.cpu_count(), "reference_loop_s": self.reference,
                  "steps": [asdict(s) for s in self.steps]}
        path = RESULTS / f"{self.script}.json"
        path.write_text(json.dumps(record, indent=2) + "\n")
        if as_json:
            json.dump(record, sys.stdout, indent=2)
            print()
        return path


def parser(doc: str | None) -> argparse.ArgumentParser:
    """An argument parser with the options every benchmark takes."""
    p = argparse.ArgumentParser(description=(doc or "").splitlines()[0])
    p.add_argument("--json", action="store_true", help="also print the results as JSON")
    return p
