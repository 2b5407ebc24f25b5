"""benchmarks/league.py's arithmetic: per-match growth, the 1,000-match projection, what runs out first, and the
note a run that left out a league size carries (figures made up here; the benchmark itself is not run)."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import pytest
from benchmark_scripts import load

league = load("league")

MiB = 2**20


def figure(stage: str, n: int, cpu: float, memory_mb: float, db_mb: float = 0.0, per: int | None = None,
           wall: float | None = None) -> "league.Figure":
    return league.Figure(stage, n, per or n, cpu, wall or cpu, memory_mb, memory_mb / 2, int(db_mb * MiB),
                         int(db_mb * MiB / 2))


def test_a_flat_stage_projects_linearly_and_never_runs_out_of_memory() -> None:
    p = league.project([figure("build", 1, 10.0, 1000), figure("build", 4, 40.0, 1040)], memory_mb=24_000)
    assert p.ratio == pytest.approx(1.0)
    assert p.exponent == pytest.approx(1.0)
    assert not p.superlinear
    assert p.cpu_hours == pytest.approx(40.0 * 250 / 3600)
    # 1,040 MB is within 5 % of 1,000 MB: the same peak, not 13 MB more per match
    assert p.memory_per_match_mb == 0 and p.memory_mb == 1040 and math.isinf(p.out_of_memory_at)


def test_a_stage_that_grows_is_named_and_extrapolated_along_its_exponent() -> None:
    p = league.project([figure("learning", 1, 10.0, 1000), figure("learning", 4, 80.0, 2000)], memory_mb=24_000)
    assert p.ratio == pytest.approx(2.0) and p.superlinear
    assert p.exponent == pytest.approx(1.5)
    assert p.cpu_hours == pytest.approx(80.0 * 250**1.5 / 3600)
    assert p.memory_per_match_mb == pytest.approx(1000 / 3)
    assert p.out_of_memory_at == pytest.approx(4 + 22_000 / (1000 / 3))
    # a stage that got cheaper per match is not projected below its largest N's per-match cost
    cheaper = league.project([figure("mining", 1, 10.0, 100), figure("mining", 4, 20.0, 100)], memory_mb=24_000)
    assert cheaper.ratio == pytest.approx(0.5) and cheaper.cpu_hours == pytest.approx(20.0 * 250 / 3600)


def test_a_duckdb_stage_stops_at_the_cap_where_a_python_stage_runs_out() -> None:
    # build's peak 4,000 -> 7,000 MB from 1 to 4 matches: 1,000 MB a match, but DuckDB's 7,600 MB cap stops it
    figures = [figure("build", 1, 40.0, 4000), figure("build", 4, 160.0, 7000)]
    capped = league.project(figures, memory_mb=24_000, duckdb_cap_mb=7600)
    assert capped.memory_per_match_mb == pytest.approx(1000)
    assert capped.duckdb_cap_at == pytest.approx(4.6)
    assert capped.memory_mb == 7600 + league.DUCKDB_SLACK_MB and math.isinf(capped.out_of_memory_at)
    free = league.project(figures, memory_mb=24_000)
    assert free.duckdb_cap_at is None and free.out_of_memory_at == pytest.approx(21)
    assert free.memory_mb == pytest.approx(7000 + 1000 * 996)
    assert league.size_mb("7.6 GiB") == pytest.approx(7.6 * 1024)
    assert league.size_mb("3.0 GB") == pytest.approx(3e9 / 2**20)


def test_the_summary_is_per_team_match_and_projected_on_the_teams_share() -> None:
    # the team plays 1 of 1 and 3 of 4 matches: 1,000 league matches are 750 of its own
    p = league.project([figure("summary", 1, 6.0, 400, per=1), figure("summary", 4, 18.0, 400, per=3)], 24_000)
    assert p.ratio == pytest.approx(1.0)
    assert p.cpu_hours == pytest.approx(18.0 * 250 / 3600)


def test_the_first_resource_to_run_out() -> None:
    figures = [figure("build", 1, 80.0, 7000, db_mb=500), figure("build", 4, 320.0, 7000, db_mb=2000)]
    projections = [league.project(figures, 24_000)]
    rows, verdict = league.limits(projections, figures, cores=2, memory_mb=24_000, free_bytes=40 * 10**9,
                                  duckdb_cap_mb=8000)
    disk = rows[2]
    assert disk[0] == "disk (database)" and disk[5] is True and rows[1][5] is False
    assert disk[4] == pytest.approx(40 * 10**9 / (2000 * MiB / 4))
    assert verdict.startswith("disk ends it first") and "~76 matches, before the 1,000-match" in verdict
    # memory first: a stage that adds 1 GB a match
    growing = [figure("learning", 1, 10.0, 1000), figure("learning", 4, 40.0, 4000)]
    rows, verdict = league.limits([league.project(growing, 24_000)], growing, 2, 24_000, 10**15, 8000)
    assert rows[1][5] is True and rows[1][4] == pytest.approx(24)
    assert verdict.startswith("memory ends it first: learning needs more than")


def test_a_left_out_league_size_is_said_with_its_time() -> None:
    figures = [figure(s, n, 10.0 * n, 100, wall=30.0 * n) for n in (1, 4) for s in league.STAGES]
    note = league.not_run_note(figures, [1, 4], cores=2)
    # six stages of 30 s wall per match: 16 matches are 48 min
    assert note.startswith("N = 16 not run: at this run's 60 s of CPU and 180 s wall per match")
    assert "16 matches would take ~48 min" in note
    assert league.not_run_note(figures, [1, 4, 16], cores=2) == ""
    # a run of N = 4 alone (an experiment) left out 16 for time; 1 is no reader's question
    alone = [f for f in figures if f.n == 4]
    assert league.not_run_note(alone, [4], cores=2).startswith("N = 16 not run:")


def test_league_sizes_and_cycles_are_checked() -> None:
    assert league.match_list("16,1,4,4") == [1, 4, 16]
    for bad in ("", "0,4", "1,x"):
        with pytest.raises(argparse.ArgumentTypeError):
            league.match_list(bad)
    assert league.even_cycles("600") == 600
    with pytest.raises(argparse.ArgumentTypeError):
        league.even_cycles("601")


def test_a_commands_process_tree_is_sampled_while_it_runs() -> None:
    # a child whose two workers hold 40 MB each at once: the kernel's peak is one process's, the sample their sum
    holder = "import time; b = bytearray(40 * 2**20); b[::4096] = b'x' * len(b[::4096]); time.sleep(1.0)"
    child = (f"import subprocess, sys; ps = [subprocess.Popen([sys.executable, '-c', {holder!r}]) for _ in '12']; "
             "[p.wait() for p in ps]")
    run = league.Run("test")
    step, _ = run.command("two workers", [sys.executable, "-c", child], sample=lambda pid: sum(league.tree_rss(pid)))
    assert step.extra["tree RSS MB"] >= 80
    assert 40 <= step.rss_mb < 80
    assert step.wall >= 1.0


def test_a_commands_peak_is_its_own_after_this_process_grew() -> None:
    # a child spawned with vfork starts the kernel's peak from its parent's: the 8 GB a long test run reached
    # was once credited to a command holding 40 MB
    ballast = bytearray(400 * MiB)
    ballast[::4096] = b"x" * len(ballast[::4096])
    del ballast
    holder = "import time; b = bytearray(40 * 2**20); b[::4096] = b'x' * len(b[::4096]); time.sleep(0.6)"
    step, _ = league.Run("test").command("one holder", [sys.executable, "-c", holder])
    assert 40 <= step.rss_mb < 80


def test_one_sampler_follows_the_step_being_measured() -> None:
    # benchmarks/demo.py samples its own process tree once and credits each sample to the stage running then
    harness = sys.modules[league.Run.__module__]
    first, second = harness.Step("first"), harness.Step("second")
    now = {"step": first, "bytes": 30 * 2**20}
    with harness.sampling(lambda pid: now["bytes"], os.getpid(), lambda: now["step"]):
        time.sleep(0.5)
        now.update(step=second, bytes=10 * 2**20)
        time.sleep(0.5)
    assert first.extra["tree RSS MB"] == 30
    assert second.extra["tree RSS MB"] == 10
    own, workers = league.tree_rss(os.getpid())
    assert own > 0 and workers >= 0
