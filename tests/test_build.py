"""The path a user walks: `pylogmine ingest` of one short real match builds every view, the duckdb CLI reads the
stored relations, `learn` runs every requested feature set, and re-ingest, --replace, a removed match and a changed
domain file leave the stored rows equal to a from-scratch build (every relation a plain view), EXCEPT ALL both ways.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest

import pylogmine
from pylogmine import build
from pylogmine.domain import domain_path, load_domain

from conftest import ROBOCUP

#: 1000 cycles (ULG4), both teams connected: 177 kicks
SHORT = ROBOCUP / "league" / "20261213192826-Cyrus2DBase_0-vs-HELIOS_base_0"
#: 277 cycles, only the left team connected: its rcl alone, then rcg + rcl, is one match loaded from other files
TINY = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"
CLI_RELATIONS = ("perception", "kick_outcome", "team_summary", "kick_dataset")


def pylogmine_cli(*args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pylogmine", *args], capture_output=True, text=True, timeout=timeout)


def files(stem: Path, *kinds: str) -> list[str]:
    return [str(stem.with_suffix(f".{kind}.gz")) for kind in kinds or ("rcg", "rcl")]


@pytest.fixture(scope="module")
def cli_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh database made by the command line only: `pylogmine ingest` of the short match."""
    path = tmp_path_factory.mktemp("cli") / "logs.duckdb"
    run = pylogmine_cli("ingest", *files(SHORT), "--db", str(path))
    assert run.returncode == 0, run.stderr
    assert "built 1 match(es)" in run.stderr
    return path


def scratch_copy(db: Path, out: Path, domain: dict | None = None) -> Path:
    """The same raw rows built from nothing: every stored table and build record dropped, then one build."""
    shutil.copy(db, out)
    with pylogmine.open(out) as ws:
        for schema, name in ws.con.execute("select schema_name, name from rendered_view where kind = 'table'").fetchall():
            ws.con.execute(f'drop table if exists "{schema}"."{name}"')
        ws.con.execute("delete from rendered_view")
        ws.con.execute("delete from built_log")
        build.build(ws.con, domain or load_domain())
    return out


def differences(db: Path, reference: Path, domain: dict | None = None) -> dict[str, tuple[int, int, int]]:
    """Per stored table: (rows, rows only in the build, rows only in the reference); EXCEPT ALL both ways."""
    out = {}
    with duckdb.connect(str(db), read_only=True) as con:
        con.execute(f"attach '{reference}' as ref (read_only)")
        for view in build.plan(domain or load_domain()).views:
            if view.build.kind != "table":
                continue
            q = view.qualified
            rows = con.execute(f"select count(*) from {q}").fetchone()[0]
            extra = con.execute(f"select count(*) from (from {q} except all from ref.{q})").fetchone()[0]
            lost = con.execute(f"select count(*) from (from ref.{q} except all from {q})").fetchone()[0]
            out[view.name] = (rows, extra, lost)
    return out


def assert_equal_to_scratch(db: Path, tmp_path: Path, domain: dict | None = None) -> dict[str, tuple[int, int, int]]:
    found = differences(db, scratch_copy(db, tmp_path / "scratch.duckdb", domain), domain)
    assert {name: d[1:] for name, d in found.items()} == {name: (0, 0) for name in found}, found
    return found


def test_duckdb_cli_reads_the_built_relations(cli_db: Path, tmp_path: Path) -> None:
    cli = shutil.which("duckdb") or str(Path(sys.executable).parent / "duckdb")
    version = subprocess.run([cli, "--version"], capture_output=True, text=True, check=True).stdout
    assert version.startswith("v1.5."), version  # the README's claim: the 1.5.x CLI opens the files
    # hand-checked sizes of this match: 1,149 shows x 22 players x 24 other objects; 177 executed kicks
    expected = {"perception": 1149 * 22 * 24, "kick_outcome": 177, "team_summary": 2, "kick_dataset": 177}
    query = " union all ".join(f"select '{r}', count(*) from {r}" for r in CLI_RELATIONS)
    run = subprocess.run([cli, "-readonly", "-csv", "-noheader", str(cli_db), "-c", query + ";"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    got = {name: int(n) for name, n in (line.split(",") for line in run.stdout.split())}
    assert got == expected
    with duckdb.connect(str(cli_db), read_only=True) as con:  # under the names the README documents
        stored = dict(con.execute("select table_name, comment from duckdb_tables() "
                                  "where table_name in ('kick_dataset', 'kick_outcome', 'dash_dataset')").fetchall())
        computed = dict(con.execute("select view_name, comment from duckdb_views() "
                                    "where view_name in ('kick_dataset', 'kick_outcome', 'dash_dataset')").fetchall())
    # kick's rows are few and every learning run reads them (the domain marks the action stored); a dash dataset
    # repeats the wide S_t at every show a player dashes, so it is computed at each read
    assert set(stored) == {"kick_outcome", "kick_dataset"} and set(computed) == {"dash_dataset"}
    assert stored["kick_outcome"].startswith("one row per executed kick")
    assert stored["kick_dataset"].startswith("one row per executed kick: the agent's S_t")


def test_learn_runs_every_requested_feature_set(cli_db: Path, tmp_path: Path) -> None:
    run = pylogmine_cli("learn", "--db", str(cli_db), "--feature-sets", "S,S+B,S+B+FF-Perfect", "--models",
                        "RandomForestRegressor", "--no-write", "--out", str(tmp_path / "out"), timeout=900)
    assert run.returncode == 0, run.stderr
    records = json.loads((tmp_path / "out" / "results.json").read_text())["records"]
    assert [r for r in records if r["status"] != "ok"] == []
    assert {(r["team"], r["feature_set"]) for r in records} == {
        (team, fs) for team in ("Cyrus2DBase", "HELIOS_base") for fs in ("S", "S+B", "S+B+FF-Perfect")}


def test_learn_on_an_ingest_only_database_builds_what_it_reads(tmp_path: Path) -> None:
    # the walk that once ended in a worker's BrokenPipeError: ingest --no-build, then learn with the goal features
    db = tmp_path / "raw.duckdb"
    assert pylogmine_cli("ingest", *files(SHORT), "--db", str(db), "--no-build").returncode == 0
    run = pylogmine_cli("learn", "--db", str(db), "--feature-sets", "S,S+B+FF-Perfect", "--models",
                        "RandomForestRegressor", "--no-states", "--no-write", "--out", str(tmp_path / "out"),
                        timeout=900)
    assert run.returncode == 0 and "Traceback" not in run.stderr, run.stderr
    records = json.loads((tmp_path / "out" / "results.json").read_text())["records"]
    assert sorted((r["team"], r["feature_set"], r["status"]) for r in records) == [
        (team, fs, "ok") for team in ("Cyrus2DBase", "HELIOS_base") for fs in ("S", "S+B+FF-Perfect")]
    with pylogmine.open(db, read_only=True) as ws:
        fresh = {s.name for s in build.status(ws.con, ws.domain) if s.state == "fresh"}
    assert {"see_event", "sighting", "belief", "kick_outcome"} <= fresh and "team_summary" not in fresh


def test_learn_refuses_a_set_it_cannot_build_before_any_fit(cli_db: Path, tmp_path: Path) -> None:
    run = pylogmine_cli("learn", "--db", str(cli_db), "--action", "dash", "--feature-sets", "S+FF-Perfect",
                        "--out", str(tmp_path / "out"))
    assert run.returncode == 1
    assert run.stderr.count("\n") == 1 and "goal_view" in run.stderr and "Traceback" not in run.stderr
    assert not (tmp_path / "out").exists()


def test_no_build_leaves_the_database_stale_and_reads_say_what_to_run(tmp_path: Path) -> None:
    db = tmp_path / "raw.duckdb"
    run = pylogmine_cli("ingest", *files(TINY), "--db", str(db), "--no-build")
    assert run.returncode == 0, run.stderr
    info = pylogmine_cli("info", "--db", str(db))
    assert info.returncode == 0 and "not built or stale" in info.stdout and "kick_dataset (missing)" in info.stdout
    query = pylogmine_cli("sql", "--db", str(db), "select count(*) from kick_outcome")
    assert query.returncode == 1 and f"run `pylogmine build --db {db}` first" in query.stderr
    shouted = pylogmine_cli("sql", "--db", str(db), 'SELECT count(*) FROM "Kick_Outcome"')  # names have no case
    assert shouted.returncode == 1 and "kick_outcome (missing)" in shouted.stderr
    plain = pylogmine_cli("sql", "--db", str(db), "select 41 + 1 as answer")  # names no view: nothing to check
    assert plain.returncode == 0 and "42" in plain.stdout.split(), plain.stderr
    raw = pylogmine_cli("sql", "--db", str(db), "select count(*) as n from env_state", "--csv")
    assert raw.returncode == 0 and raw.stdout.split() == ["n", "343"]
    with pylogmine.open(db) as ws:  # a Python read builds what it reads first
        assert len(ws.table("kick_outcome")) > 0
        assert {s.state for s in build.status(ws.con, ws.domain, ["kick_outcome"])} == {"fresh"}
    done = pylogmine_cli("build", "--db", str(db))
    assert done.returncode == 0, done.stderr
    assert "all" in pylogmine_cli("info", "--db", str(db)).stdout.splitlines()[-1]


def test_reingest_replace_and_a_removed_match_keep_the_rows_consistent(cli_db: Path, tmp_path: Path) -> None:
    db = tmp_path / "league.duckdb"
    shutil.copy(cli_db, db)
    again = pylogmine_cli("ingest", *files(SHORT), "--db", str(db))
    assert again.returncode == 0 and "already loaded" in again.stdout
    alone = pylogmine_cli("ingest", *files(TINY, "rcl"), "--db", str(db))
    assert alone.returncode == 0, alone.stderr
    with duckdb.connect(str(db), read_only=True) as con:
        old = con.execute("select log_id from log where rcg_file is null").fetchone()[0]
        assert con.execute("select count(*) from action_symbol where log_id = ?", [old]).fetchone()[0] > 0
    both = pylogmine_cli("ingest", *files(TINY), "--db", str(db), "--replace")
    assert both.returncode == 0, both.stderr
    replaced = pylogmine_cli("ingest", *files(TINY), "--db", str(db), "--replace")
    assert replaced.returncode == 0 and "replaced" in replaced.stdout and "built 1 match(es)" in replaced.stderr
    with duckdb.connect(str(db), read_only=True) as con:
        assert con.execute("select count(*) from log").fetchone()[0] == 2
        left = con.execute("select count(*) from built_log where log_id = ?", [old]).fetchone()[0]
        assert left == 0 and con.execute("select count(*) from action_symbol where log_id = ?", [old]).fetchone()[0] == 0
        stale = con.execute("select count(*) from built_log b join log l using (log_id) "
                            "where b.ingested_at <> l.ingested_at").fetchone()[0]
        assert stale == 0
    found = assert_equal_to_scratch(db, tmp_path)
    assert found["kick_outcome"][0] == 177 + 13 and found["belief"][0] == (1149 * 22 + 343 * 11)


def test_a_changed_domain_file_changes_the_views_after_build(short_match_db: Path, tmp_path: Path) -> None:
    db = tmp_path / "domain.duckdb"
    shutil.copy(short_match_db, db)
    edited = tmp_path / "robocup.toml"
    edited.write_text(domain_path().read_text() + '\n[[beliefs]]\nname = "ball_ahead"\ntype = "bool"\n'
                      'description = "the ball is 20 m or more into the opponent half"\nexpr = "ball_x >= 20"\n')
    stale = pylogmine_cli("info", "--db", str(db), "--domain", str(edited))
    assert "belief (stale)" in stale.stdout and "kick_dataset (stale)" in stale.stdout
    run = pylogmine_cli("build", "--db", str(db), "--domain", str(edited))
    assert run.returncode == 0, run.stderr
    domain = load_domain(edited)
    with duckdb.connect(str(db), read_only=True) as con:
        ahead, kicks = con.execute("select count(*) filter (where b_ball_ahead), count(*) from kick_dataset").fetchone()
        assert kicks == 13 and ahead == 2  # hand-checked: 2 of the 13 kicks with the ball at x >= 20
        assert con.execute("select count(*) filter (where b_ball_ahead <> (ball_x >= 20)) from belief_context "
                           "join belief using (log_id, cycle, stopped, side, unum)").fetchone()[0] == 0
    assert_equal_to_scratch(db, tmp_path, domain)


def test_the_database_remembers_the_domain_file_it_was_built_from(short_match_db: Path, tmp_path: Path) -> None:
    db = tmp_path / "domain.duckdb"
    shutil.copy(short_match_db, db)
    edited = tmp_path / "mine.toml"
    edited.write_text(domain_path().read_text().replace('label = "dribble"', 'label = "keep"'))
    assert pylogmine_cli("build", "--db", str(db), "--domain", str(edited)).returncode == 0
    edited.unlink()  # its content is kept in the database: commands without --domain use it
    info = pylogmine_cli("info", "--db", str(db))
    assert info.returncode == 0, info.stderr
    assert "views built and current" in info.stdout and f"domain file: {edited}" in info.stdout
    labels = "select label, count(*) from kick_outcome group by all order by all"
    run = pylogmine_cli("sql", "--db", str(db), "--json", labels)
    assert run.returncode == 0, run.stderr
    kept = {row["label"]: row["count_star()"] for row in json.loads(run.stdout)}
    assert kept.get("keep", 0) > 0 and "dribble" not in kept
    with pylogmine.open(db) as ws:
        assert ws.domain.path == edited and build.status(ws.con, ws.domain)[0].state == "fresh"
    back = pylogmine_cli("build", "--db", str(db), "--domain", "robocup")
    assert back.returncode == 0, back.stderr
    info = pylogmine_cli("info", "--db", str(db), "--json")
    assert json.loads(info.stdout)["domain"] == str(domain_path())
    run = pylogmine_cli("sql", "--db", str(db), "--json", labels)
    shipped = {row["label"]: row["count_star()"] for row in json.loads(run.stdout)}
    assert shipped["dribble"] == kept["keep"] and "keep" not in shipped


def test_summary_views_read_the_built_action_symbols(cli_db: Path, tmp_path: Path) -> None:
    """The recursive summary views once failed over the action_symbol view (an AsOf join inside a recursive CTE);
    over the stored table each of them answers, and summary_measure agrees with what the command printed."""
    db = tmp_path / "summary.duckdb"
    shutil.copy(cli_db, db)
    run = pylogmine_cli("summarize", "--db", str(db), "--team", "HELIOS_base", "--length", "3", "--k", "5",
                       "--json")
    assert run.returncode == 0, run.stderr
    printed = json.loads(run.stdout)
    names = [f"internal.{n}" for n in ("summary_candidate_weight", "summary_generalisation", "summary_ground",
                                        "summary_gts", "summary_leaves", "summary_minimal", "summary_pattern_count")]
    with duckdb.connect(str(db), read_only=True) as con:
        counts = {n: con.execute(f"select count(*) from {n}").fetchone()[0] for n in names}
        accuracy = con.execute("select accuracy from summary_measure").fetchone()[0]
        kept = dict(con.execute("select view_name, schema_name from duckdb_views() "
                                "where view_name like 'summary%'").fetchall())
    assert all(n > 0 for n in counts.values()), counts
    assert accuracy == pytest.approx(printed["accuracy"])
    # the user's view in main, its helpers out of the way: the same split `info --views` shows
    assert kept["summary_measure"] == "main" and len(kept) == 18
    assert {n for n, schema in kept.items() if schema == "internal"} == set(kept) - {"summary_measure"}
    listed = pylogmine_cli("info", "--db", str(db), "--views", "--json")
    assert listed.returncode == 0, listed.stderr
    shown = {v["name"]: v["schema"] for v in json.loads(listed.stdout)["views"] if v["name"].startswith("summary")}
    assert shown == kept


def test_the_words_that_may_name_a_view_are_read_from_the_file_names() -> None:
    """`pylogmine sql` checks only the views a query may name, found without a domain or a renderer: the view
    files' names, and for a blueprint any action's name (the domain's catalog then says which exist)."""
    from pylogmine.view_files import words_naming_views

    assert words_naming_views("select 1") == set() and words_naming_views("select * from log, env_state") == set()
    assert words_naming_views('SELECT * FROM "Kick_Dataset" join internal.summary_minimal using (x)') == {
        "kick_dataset", "summary_minimal"}
    assert words_naming_views("from catch_dataset") == {"catch_dataset"}  # a domain may learn `catch`
    assert words_naming_views("select 'kick_outcome_x', summary_measures") == set()


def test_the_documented_views_stay_in_main_and_the_summary_helpers_leave_it() -> None:
    """A name the README or docs/ show as code is the user's: it stays in main. Of the summary views only
    summary_measure is shown; every other is a helper kept in the schema internal."""
    import re

    from pylogmine import views

    root = Path(__file__).resolve().parents[1]
    text = " ".join(p.read_text() for p in (root / "README.md", *sorted((root / "docs").glob("*.md"))))
    files = views.catalog()
    documented = set(re.findall(r"`([a-z_0-9]+)`", text)) & set(files)
    assert {"summary_measure", "team_summary", "kick_dataset"} <= documented
    assert {n: files[n].build.schema for n in documented} == {n: "main" for n in documented}
    summary = {n: f.build.schema for n, f in files.items() if f.stage == "summary"}
    assert len(summary) == 19 and {n for n, schema in summary.items() if schema == "main"} == {"summary_measure"}
    assert views.qualified("summary_ground_count") == "internal.summary_ground_count"
