"""Progress of the long commands: what the library reports, and what the command line draws.

- pylogmine.progress: a running DuckDB query is reported in fractions of its step (DuckDB's own estimate), without
  DuckDB printing a bar of its own; a solver bounded by a time limit is reported in seconds of it;
- `mine` (file mode) and `summarize` (file mode, every method) report their real stages, each first at 0 of its
  total, never backwards, ending at its total: the lines read, one step per query of a pattern length, one step
  per greedy pick, the patterns counted on demand;
- ingest reports each match read, parsed and written; a build one stage per view computed (matches: a stored
  table's rows go straight into it, one query) and its commits;
- the commands draw bars on stderr when it is a terminal (a pseudo-terminal here), and print nothing extra when it
  is not (a pipe): `mine`, `summarize` (also with --json), `build`, and `ingest` of a JSONL match.
"""

from __future__ import annotations

import json
import math
import os
import pty
import re
import subprocess
import sys
import time
from pathlib import Path

import duckdb
import pytest

from pylogmine import progress as lib

#: Five sequences over a two-level taxonomy: every item under a class, both classes under `?`
SEQUENCES = "a b c a b\nb c a\na c b c\na b\nc a b c a\n"
TAXONOMY = "a X\nb X\nc Y\nX ?\nY ?\n"


class Recorder:
    """A progress callable that keeps every call, and checks the contract stage by stage."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, float, int | None]] = []

    def __call__(self, stage: str, done: float, total: int | None) -> None:
        self.calls.append((stage, done, total))

    def stages(self) -> list[str]:
        return list(dict.fromkeys(stage for stage, _d, _t in self.calls))

    def of(self, stage: str) -> list[tuple[float, int | None]]:
        return [(d, t) for s, d, t in self.calls if s == stage]

    def check(self) -> dict[str, int]:
        """Every stage starts at 0, never goes back, stays within its total and ends at it; returns the totals."""
        totals = {}
        for stage in self.stages():
            seen = self.of(stage)
            assert seen[0][0] == 0, (stage, seen[:3])
            dones = [d for d, _t in seen]
            assert dones == sorted(dones), (stage, dones)
            done, total = seen[-1]
            assert total is not None and done == total, (stage, seen[-3:])
            assert all(t is None or d <= t for d, t in seen), (stage, seen)
            totals[stage] = total
        return totals


@pytest.fixture()
def files(tmp_path: Path) -> tuple[Path, Path]:
    seq, tax = tmp_path / "tiny.seq", tmp_path / "tiny.tax"
    seq.write_text(SEQUENCES)
    tax.write_text(TAXONOMY)
    return seq, tax


# -- the library's helpers ---------------------------------------------------------------------------------------

def test_a_running_query_is_reported_in_fractions_and_duckdb_prints_nothing(monkeypatch, capfd) -> None:
    monkeypatch.setattr(lib, "POLL_SECONDS", 0.02)
    con = duckdb.connect()
    con.execute("set threads = 1")
    seen = Recorder()
    with lib.tracking(con, seen):
        steps = lib.Steps(con, seen, {"window": 1})
        total = steps.run("window", "select count(*), sum(s) from (select sum(i) over (partition by i % 997 "
                                    "order by i) as s from range(4000000) t(i))").fetchone()[0]
    assert total == 4_000_000
    dones = [d for d, _t in seen.of("window")]
    assert dones[0] == 0 and dones[-1] == 1.0
    assert any(0 < d < 1 for d in dones), dones  # DuckDB's estimate while the query ran
    seen.check()
    assert con.execute("select current_setting('enable_progress_bar')").fetchone()[0] is False  # put back
    assert capfd.readouterr().out == ""  # DuckDB measured, but drew no bar of its own on stdout


def test_a_time_limited_solver_is_reported_in_seconds_of_its_limit(monkeypatch) -> None:
    monkeypatch.setattr(lib, "POLL_SECONDS", 0.02)
    seen = Recorder()
    with lib.clocked(seen, "solve", 2.5):
        time.sleep(0.2)
    assert seen.check() == {"solve": 3}
    inner = [d for d, _t in seen.of("solve")[1:-1]]
    assert inner and all(0 < d < 1 for d in inner)  # 0.2 s of a 3 s limit


def test_a_stage_of_unknown_size_ends_at_what_it_counted() -> None:
    seen = Recorder()
    steps = lib.Steps(None, seen, {"counting": None})
    steps.advance("counting", 10)
    steps.finish("counting", 17)
    assert seen.calls == [("counting", 0, None), ("counting", 10.0, None), ("counting", 17.0, 17)]


# -- mine ------------------------------------------------------------------------------------------------------

def test_mine_reports_reading_loading_and_every_query_of_each_length(files) -> None:
    from pylogmine.sequences import MiningParams, mine_files

    seen = Recorder()
    out = mine_files(*files, MiningParams(2, 0, 3), progress=seen)
    assert out.stats.patterns_by_length[3] > 0
    assert seen.stages() == ["read sequences", "read taxonomy", "load into DuckDB", "prepare counting",
                             "count length 2", "count length 3", "decode patterns"]
    assert seen.check() == {"read sequences": 5, "read taxonomy": 1, "load into DuckDB": 4, "prepare counting": 5,
                            "count length 2": 3, "count length 3": 4, "decode patterns": 1}
    # one step per query: the ground tuples, one generalisation per position, the supports
    assert [d for d, _t in seen.of("count length 3")] == [0, 1, 2, 3, 4]
    assert [d for d, _t in seen.of("read sequences")] == [0, 1, 2, 3, 4, 5, 5]


def test_a_length_with_nothing_left_to_count_ends_without_its_queries(files) -> None:
    from pylogmine.sequences import MiningParams, mine_files

    seen = Recorder()
    out = mine_files(*files, MiningParams(5, 0, 5, closed=True), progress=seen)
    assert out.stats.patterns_by_length.get(3, 0) == 0 and out.stats.patterns_by_length[2] > 0
    totals = seen.check()
    assert totals["count length 4"] == 5 and totals["count length 5"] == 6 and totals["closed patterns"] == 1
    # length 3 found nothing, so the longer lengths jump to their end: apriori, no query ran for them
    assert seen.of("count length 4") == [(0, 5), (5.0, 5)] and seen.of("count length 5") == [(0, 6), (6.0, 6)]


# -- summarize ---------------------------------------------------------------------------------------------------

def test_plain_top_k_reports_each_pick_and_the_patterns_counted_on_demand(files) -> None:
    from pylogmine.summary import api

    seen = Recorder()
    result = api.summarize_files(*files, length=2, k=3, progress=seen)
    assert result.selection.method == "integrated-greedy" and len(result.summary) == 3
    assert seen.stages() == ["read sequences", "load D", "check the work", "read posting lists",
                             "count most general patterns", "count patterns on demand", "choose tuples",
                             "measure the summary"]
    totals = seen.check()
    counted = int(re.search(r"(\d+) counted", result.selection.extra["candidates"]).group(1))
    assert totals["count patterns on demand"] == counted > 0
    assert seen.of("count patterns on demand")[0] == (0, None)  # nobody knows the size before the K picks
    assert [d for d, _t in seen.of("choose tuples")] == [0, 1, 2, 3, 3]
    assert totals["count most general patterns"] == 1  # `?` is the only root: (? ?) covers every window


def test_the_other_methods_report_candidates_picks_and_the_milp(files) -> None:
    from pylogmine.summary import api

    seen = Recorder()
    greedy = api.summarize_files(*files, length=2, k=2, candidates=6, progress=seen)
    assert len(greedy.summary) == 2
    assert seen.check()["candidates"] == 4 and [d for d, _t in seen.of("choose tuples")] == [0, 1, 2, 2]

    seen = Recorder()
    knapsack = api.summarize_files(*files, length=2, method="knapsack", budget=2, candidates=5, progress=seen)
    n = knapsack.selection.extra["candidates"]
    # Sviridenko's enumeration on 5 candidates: the cost-benefit greedy, the best single tuple, every seed of 1-3
    assert n == 5 and seen.check()["choose tuples"] == 2 + n + math.comb(n, 2) + math.comb(n, 3)

    seen = Recorder()
    api.summarize_files(*files, length=2, method="exact", k=2, time_limit=5, progress=seen)
    assert "choose tuples" not in seen.stages() and 1 <= seen.check()["MILP (s of its time limit)"] <= 5


# -- ingest ------------------------------------------------------------------------------------------------------

def test_ingest_reports_each_match_read_parsed_and_written(synthetic_league, tmp_path: Path) -> None:
    import pylogmine

    paths = [f for m in synthetic_league for f in (m.rcg, m.rcl)]
    with pylogmine.open(tmp_path / "a.duckdb") as ws:
        seen = Recorder()
        assert [r.status for r in ws.ingest(paths, progress=seen)] == ["loaded", "loaded"]
        assert seen.stages() == ["read match files", "parse and check", "write matches"]
        assert seen.check() == dict.fromkeys(seen.stages(), 2)
        assert [s for s, d, _t in seen.calls if d] == ["read match files", "parse and check", "write matches"] * 2
        again = Recorder()  # the same files: found by their hash, every phase of each match done at once
        assert [r.status for r in ws.ingest(paths, progress=again)] == ["already loaded"] * 2
        assert again.check() == dict.fromkeys(seen.stages(), 2)


# -- build -------------------------------------------------------------------------------------------------------

def test_a_build_reports_each_view_of_each_match_and_the_commits(league_db: Path) -> None:
    import pylogmine
    from pylogmine import build

    seen = Recorder()
    with pylogmine.open(league_db) as ws:
        report = build.build(ws.con, ws.domain, ["action_symbol"], progress=seen)
        tables = [v.name for v in build.plan(ws.domain, ["action_symbol"]).views if v.build.kind == "table"]
    assert report.matches == {name: 2 for name in tables} and "action_symbol" in tables
    totals = seen.check()
    assert seen.stages()[0] == "views" and seen.stages()[-1] == "commit"
    assert {s: t for s, t in totals.items() if s != "views"} == {s: 2 for s in seen.stages()[1:]}
    assert "executed_action" in totals  # a view the table reads is a stage of its own
    # a stored table's match is one step: computed and stored by one query
    assert [d for d, _t in seen.of("action_symbol") if d == int(d)] == [0, 1.0, 2.0]
    assert [d for d, _t in seen.of("commit")] == [0, 1.0, 2.0]


# -- the command line --------------------------------------------------------------------------------------------

def _env() -> dict[str, str]:
    """The environment without what makes rich draw (or not draw) whatever the terminal."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("FORCE_TERMINAL", "TTY_COMPATIBLE", "TTY_INTERACTIVE", "NO_COLOR", "TERM")}
    return {**env, "TERM": "xterm-256color", "COLUMNS": "120"}


def in_terminal(*args: str, timeout: float = 300) -> tuple[int, str, str]:
    """Run `pylogmine ARGS` with stderr on a pseudo-terminal: (exit code, stdout, what the terminal showed)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "pylogmine", *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=slave, env=_env())
    os.close(slave)
    shown = bytearray()
    while True:
        try:
            chunk = os.read(master, 1 << 16)
        except OSError:  # EIO: the command closed the terminal's other end
            break
        if not chunk:
            break
        shown += chunk
    os.close(master)
    out = proc.stdout.read().decode()
    proc.stdout.close()
    return proc.wait(timeout), out, shown.decode(errors="replace")


def piped(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run `pylogmine ARGS` with stdout and stderr on pipes, as a script does."""
    return subprocess.run([sys.executable, "-m", "pylogmine", *args], capture_output=True, text=True,
                          timeout=timeout, env=_env())


def test_mine_draws_its_stages_on_a_terminal_and_nothing_extra_on_a_pipe(files, tmp_path: Path) -> None:
    seq, tax = files
    args = ("mine", "--sequences", str(seq), "--taxonomy", str(tax), "--min-support", "2", "--patterns")
    code, out, shown = in_terminal(*args, str(tmp_path / "a.tsv"))
    assert code == 0, shown
    for title in ("read sequences", "load into DuckDB", "count length 2", "count length 3", "decode patterns"):
        assert title in shown, title
    assert "━" in shown  # a bar
    run = piped(*args, str(tmp_path / "b.tsv"))
    assert run.returncode == 0 and run.stdout == ""
    assert re.fullmatch(r"5 sequences, 19 items, 6 taxonomy nodes; [^\n]+ -> \S+b\.tsv\n", run.stderr), run.stderr
    assert (tmp_path / "a.tsv").read_text() == (tmp_path / "b.tsv").read_text()


def test_summarize_draws_its_stages_on_a_terminal_and_json_stays_clean(files) -> None:
    seq, tax = files
    args = ("summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "2", "--k", "3", "--json")
    code, out, shown = in_terminal(*args)
    assert code == 0, shown
    for title in ("read sequences", "count patterns on demand", "choose tuples", "measure the summary"):
        assert title in shown, title
    assert json.loads(out)["k"] == 3  # stdout is the JSON alone, bars or not
    run = piped(*args)
    assert run.returncode == 0 and run.stderr == ""
    assert json.loads(run.stdout) == json.loads(out) | {"seconds": json.loads(run.stdout)["seconds"]}


def test_build_draws_each_view_and_the_commits_on_a_terminal(league_db: Path) -> None:
    code, out, shown = in_terminal("build", "--db", str(league_db), "--select", "action_symbol")
    assert code == 0, shown
    for title in ("create views", "build executed_action", "build action_symbol", "commit matches"):
        assert title in shown, title
    assert "2 match(es) built" in out
    run = piped("build", "--db", str(league_db), "--select", "action_symbol")  # fresh now: nothing to build
    assert run.returncode == 0 and run.stderr == "" and "0 match(es) built" in run.stdout


def test_jsonl_ingest_draws_its_bar_on_a_terminal(synthetic_league_db: Path, tmp_path: Path) -> None:
    from pylogmine.ingest.jsonl import export_jsonl

    path = tmp_path / "match.jsonl"
    with duckdb.connect(str(synthetic_league_db), read_only=True) as con:
        log_id = con.execute("select log_id from log order by stem limit 1").fetchone()[0]
        export_jsonl(con, log_id, path)
    code, out, shown = in_terminal("ingest", str(path), "--db", str(tmp_path / "a.duckdb"), "--no-build")
    assert code == 0, shown
    plain = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", shown)
    for title in ("read match files", "parse and check", "write matches"):
        assert re.search(title + r"\s+━+\s+1/1", plain), (title, plain)
    assert "match loaded" in out
    run = piped("ingest", str(path), "--db", str(tmp_path / "b.duckdb"), "--no-build")
    assert run.returncode == 0 and "\x1b" not in run.stderr
    assert run.stderr.splitlines() == [f"views not built: run `pylogmine build --db {tmp_path / 'b.duckdb'}`"]
