"""What a user sees when a command cannot do what was asked: one line on stderr, exit 1 (a usage error: exit 2,
with the choices), no traceback, and the database exactly as it was. And the output a user relies on: plain text
(never Rich markup), `--json`, `--version`, `-h`, `sql --limit` pushed into the query.

Commands run in this process through typer's runner (the console script's code path, without its start-up cost)
except where a signal or the process's exit is the point.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import duckdb
import pytest
from test_learn_cli import synthetic_db  # noqa: F401 (a fixture: two teams' kick_dataset and labels)
from typer.testing import CliRunner, Result

import pylogmine
from pylogmine import db as database
from pylogmine.cli import _register_commands, app
from pylogmine.errors import DatabaseError, OptionError


def run(*args: str) -> Result:
    _register_commands()
    return CliRunner().invoke(app, list(args))


def one_error(result: Result, code: int = 1) -> str:
    """The command failed with `code` and said why on one line, without a traceback."""
    assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr, result.exception)
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert "Traceback" not in result.stderr
    if code == 1:
        assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    return result.stderr


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# -- plain text ---------------------------------------------------------------------------------------------------

def test_markup_in_paths_and_results_prints_as_it_is(tmp_path: Path) -> None:
    missing = tmp_path / "a[/]b" / "m.duckdb"
    assert f"{missing}: no such database" in one_error(run("info", "--db", str(missing)))
    db = tmp_path / "q.duckdb"
    pylogmine.open(db).close()
    out = run("sql", "select '[/]' as a, '[red]x[/red]' as b, '[bold]' as \"[/]\"", "--db", str(db))
    assert out.exit_code == 0, out.stderr
    assert "[/]" in out.stdout and "[red]x[/red]" in out.stdout and "[bold]" in out.stdout


def test_ingest_report_and_lenient_skips_print_user_text(synthetic_league, tmp_path: Path) -> None:
    match = synthetic_league[0]
    rcg = tmp_path / "[bold]m[red].rcg"
    rcl = tmp_path / "[bold]m[red].rcl"
    shutil.copy(match.rcg, rcg)
    rcl.write_text(match.rcl.read_text() + "0,0\tRecv [/]: (dash [/])\n")
    db = tmp_path / "l.duckdb"
    out = run("ingest", str(rcg), str(rcl), "--db", str(db), "--lenient")
    assert out.exit_code == 0, (out.stderr, out.exception)
    assert out.stdout.startswith("[bold]m[red] loaded")
    assert "skipped 1 bad lines" in out.stderr and f"{rcl}:" in out.stderr
    with duckdb.connect(str(db), read_only=True) as con:
        assert con.execute("select stem from log").fetchall() == [("[bold]m[red]",)]


def test_a_jsonl_line_that_is_not_json_is_one_line_or_skipped(tmp_path: Path) -> None:
    log = {"TimeStamp": 0, "RecordType": "Log", "StepMs": 100, "team_l": "A", "team_r": "B"}
    env = {"TimeStamp": 100, "RecordType": "EnvState", "stopped": 0, "show_no": 1, "line_no": 1, "playmode": "play_on",
           "ball_x": 0, "ball_y": 0, "ball_vx": 0, "ball_vy": 0, "score_l": 0, "score_r": 0}
    path = tmp_path / "m.jsonl"
    path.write_text(f"{json.dumps(log)}\n[bold]not json\n{json.dumps(env)}\n")
    db = tmp_path / "m.duckdb"
    pylogmine.open(db).close()
    before = digest(db)
    assert f"{path}:2: not a JSON object" in one_error(run("ingest", str(path), "--db", str(db)))
    assert digest(db) == before
    out = run("ingest", str(path), "--db", str(db), "--lenient", "--no-build")
    assert out.exit_code == 0, (out.stderr, out.exception)
    assert "skipped 1 bad lines" in out.stderr and f"{path}:2: not a JSON object" in out.stderr
    with pylogmine.open(db) as ws:
        assert ws.con.execute("select count(*), min(cycle) from env_state").fetchone() == (1, 1)


# -- refused requests ---------------------------------------------------------------------------------------------

def test_learn_with_an_unknown_team_names_the_teams(synthetic_db: Path, tmp_path: Path) -> None:  # noqa: F811
    before = digest(synthetic_db)
    err = one_error(run("learn", "--db", str(synthetic_db), "--team", "Nope", "--out", str(tmp_path / "o"),
                        "--models", "DummyRegressor", "--feature-sets", "S", "--workers", "0"))
    assert "no kick_dataset rows for team Nope; teams: Alpha, Beta" in err
    assert not (tmp_path / "o").exists() and digest(synthetic_db) == before


def test_learn_refuses_missing_inputs_before_any_fit(synthetic_db: Path, tmp_path: Path) -> None:  # noqa: F811
    """A feature set whose input is not in the database is an error, not a skipped record."""
    no_labels = tmp_path / "no_labels.duckdb"
    shutil.copy(synthetic_db, no_labels)
    with duckdb.connect(str(no_labels)) as con:
        con.execute("drop table kick_outcome")
    err = one_error(run("learn", "--db", str(no_labels), "--feature-sets", "S,S+B+FF-Perfect", "--out",
                        str(tmp_path / "o"), "--models", "DummyRegressor", "--workers", "0"))
    assert "feature set S+B+FF-Perfect needs the fast-forward labels of view kick_outcome" in err
    empty = tmp_path / "empty.duckdb"
    pylogmine.open(empty).close()
    err = one_error(run("learn", "--db", str(empty), "--out", str(tmp_path / "o"), "--workers", "0"))
    assert "the database has no view kick_dataset" in err
    assert not (tmp_path / "o").exists()


def test_learn_refuses_a_bad_seed_and_an_out_that_is_a_file(synthetic_db: Path, tmp_path: Path) -> None:  # noqa: F811
    err = one_error(run("learn", "--db", str(synthetic_db), "--out", str(tmp_path / "o"),
                        "--seed", "99999999999999999999"), code=2)
    assert "--seed" in err and "4294967295" in err
    file = tmp_path / "results"
    file.write_text("keep me\n")
    assert "is a file; --out names a folder" in one_error(run("learn", "--db", str(synthetic_db), "--out", str(file)))
    assert file.read_text() == "keep me\n"


def test_mine_threads_must_be_positive(tmp_path: Path) -> None:
    err = one_error(run("mine", "--db", str(tmp_path / "x.duckdb"), "--min-support", "1", "--threads", "0"), code=2)
    assert "--threads" in err and "x>=1" in err


@pytest.mark.parametrize("command", [
    ["mine", "--min-support", "2"],
    ["export-sequences", "--prefix", "{tmp}/out"],
    ["summarize", "--team", "l", "--length", "2", "--k", "3"],
    ["info"],
    ["ingest", "{tmp}/none.rcg"],
])
def test_a_file_that_is_not_a_database_is_one_line_and_untouched(command: list[str], tmp_path: Path) -> None:
    junk = tmp_path / "junk.duckdb"
    junk.write_bytes(b"this is not a database, it is a note\n" * 10)
    args = [a.replace("{tmp}", str(tmp_path)) for a in command]
    assert f"{junk}: not a DuckDB database" in one_error(run(*args, "--db", str(junk)))
    assert junk.read_bytes() == b"this is not a database, it is a note\n" * 10
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.duckdb"]


@pytest.mark.parametrize("location, message", [
    ("md:mine", "not a URL or a remote location"),
    ("s3://bucket/league.duckdb", "not a URL or a remote location"),
    ("https://example.org/league.duckdb", "not a URL or a remote location"),
    ("{tmp}/league.sqlite", "not .sqlite"),
])
def test_remote_and_foreign_databases_are_refused_before_duckdb_sees_them(location: str, message: str,
                                                                          tmp_path: Path) -> None:
    where = location.replace("{tmp}", str(tmp_path))
    assert message in one_error(run("sql", "select 1", "--db", where))
    assert message in one_error(run("ingest", str(tmp_path / "m.rcg"), "--db", where))
    with pytest.raises(DatabaseError, match=message):
        pylogmine.open(where)
    assert list(tmp_path.iterdir()) == []


def test_a_failed_match_says_which_matches_were_loaded_before_it(synthetic_league, tmp_path: Path) -> None:
    good = synthetic_league[0]
    bad = tmp_path / "broken.rcl"
    bad.write_text("this is no rcl line\n")
    db = tmp_path / "two.duckdb"
    out = run("ingest", str(good.rcg), str(good.rcl), str(bad), "--db", str(db))
    err = one_error(out)
    assert f"{bad}:1:" in err and err.rstrip().endswith(f"(loaded before it: {good.stem})")
    assert out.stdout.startswith(f"{good.stem} loaded")
    with duckdb.connect(str(db), read_only=True) as con:
        assert con.execute("select stem from log").fetchall() == [(good.stem,)]


def test_memory_database_is_refused_not_reported_as_loaded(synthetic_league) -> None:
    match = synthetic_league[0]
    err = one_error(run("ingest", str(match.rcg), str(match.rcl), "--db", ":memory:"))
    assert "--db :memory: would vanish" in err


def test_a_read_only_database_serves_reads_and_refuses_writes(league_db: Path, synthetic_league,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, *a, **k: False if (mode & os.W_OK and Path(p) == league_db)
                        else real_access(p, mode, *a, **k))
    before = digest(league_db)
    info = run("info", "--db", str(league_db), "--json")
    assert info.exit_code == 0, info.stderr
    assert len(json.loads(info.stdout)["matches"]) == 2
    count = run("sql", "select count(*) as n from log", "--db", str(league_db), "--csv")
    assert count.exit_code == 0 and count.stdout.split() == ["n", "2"]
    match = synthetic_league[0]
    err = one_error(run("ingest", str(match.rcg), str(match.rcl), "--db", str(league_db), "--replace"))
    assert "the database is read-only" in err
    assert digest(league_db) == before


def test_identifiers_from_users_are_refused_and_the_database_is_unchanged(league_db: Path) -> None:
    with duckdb.connect(str(league_db), read_only=True) as con:
        before = con.execute("select (select count(*) from agent_action), (select count(*) from referee_event)"
                             ).fetchone()
    assert before[0] > 0 and before[1] > 0
    err = one_error(run("features", "--db", str(league_db), "--schema", 'f"; delete from agent_action; --'))
    assert "schema 'f\"; delete from agent_action; --': use letters, digits and underscores" in err
    with pylogmine.open(league_db) as ws:
        with pytest.raises(OptionError, match="use letters, digits and underscores"):
            ws.table('log"; delete from referee_event; --')
        with pytest.raises(OptionError):
            ws.table("log; delete from referee_event")
        assert len(ws.table("main.log")) == 2  # a schema-qualified name is a name
    with duckdb.connect(str(league_db), read_only=True) as con:
        after = con.execute("select (select count(*) from agent_action), (select count(*) from referee_event)"
                            ).fetchone()
    assert after == before


def test_a_refused_read_leaves_the_database_byte_for_byte(short_match_db: Path, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """A read of views that are fresh writes nothing, and a refused summary keeps no trace: the file's bytes, not
    only its rows (a build that re-recorded its domain, or a run inserted then deleted, changed them every time)."""
    from pylogmine.summary import store

    path = tmp_path / "s.duckdb"
    shutil.copy(short_match_db, path)
    one_error(run("mine", "--db", str(path), "--min-support", "2", "--team", "Nope"))  # the first may migrate
    before = digest(path)
    hostile = "x'; delete from agent_action; --"
    for args in (["mine", "--db", str(path), "--min-support", "2", "--team", hostile],
                 ["export-sequences", "--db", str(path), "--prefix", str(tmp_path / "o"), "--team", hostile],
                 ["summarize", "--db", str(path), "--k", "3", "--length", "3", "--team", hostile]):
        assert f"team {hostile!r}" in one_error(run(*args)), args
        assert digest(path) == before, args
    assert run("info", "--db", str(path)).exit_code == 0 and digest(path) == before
    err = one_error(run("summarize", "--db", str(path), "--k", "3", "--length", "3", "--team", "l", "--log", hostile))
    assert f"no match with log id {hostile!r}; log ids: " in err and digest(path) == before
    monkeypatch.setattr(store, "MAX_POSTING_ROWS", 10)  # refused after its run and D were inserted
    assert "rows to be measured" in one_error(run("summarize", "--db", str(path), "--k", "3", "--length", "3",
                                                  "--team", "l"))
    assert digest(path) == before
    assert not list(tmp_path.glob("o*"))


def test_summarize_prints_one_error_not_two(tmp_path: Path) -> None:
    one_error(run("summarize", "--db", str(tmp_path / "x.duckdb"), "--k", "3"))
    one_error(run("summarize", "--sequences", str(tmp_path / "none.seq"), "--k", "3"))


@pytest.mark.parametrize("args, option, choices", [
    (["render", "perception", "--dialect", "postgres"], "--dialect", "'duckdb', 'spark', 'trino'"),
    (["summarize", "--sequences", "a", "--taxonomy", "b", "--k", "1", "--method", "best"], "--method",
     "'greedy', 'knapsack', 'exact'"),
    (["summarize", "--sequences", "a", "--taxonomy", "b", "--k", "1", "--cost", "free"], "--cost",
     "'unit', 'length', 'specific'"),
])
def test_enumerated_options_list_their_choices(args: list[str], option: str, choices: str) -> None:
    err = one_error(run(*args), code=2)
    assert option in err and choices in err


def test_out_names_a_folder_in_every_command() -> None:
    # one meaning per option name: a single output file or a prefix has its own option, never --out
    import typer

    _register_commands()

    def commands(group, path=()):
        for name, command in group.commands.items():
            if hasattr(command, "commands"):
                yield from commands(command, (*path, name))
            else:
                yield " ".join((*path, name)), command

    outs = {name: p.help for name, command in commands(typer.main.get_command(app)) for p in command.params
            if "--out" in p.opts}
    assert {"learn", "demo", "export-jsonl", "export-parquet"} <= set(outs)
    assert all("folder" in help for help in outs.values()), outs
    for args, own in ((["mine", "--sequences", "a", "--taxonomy", "b", "--min-support", "1"], "--patterns"),
                      (["summarize", "--sequences", "a", "--taxonomy", "b", "--k", "1"], "--summary"),
                      (["export-sequences", "--db", "x.duckdb"], "--prefix")):
        assert own in run(args[0], "-h").stdout
        assert "No such option: --out" in one_error(run(*args, "--out", "o"), code=2)


# -- output a user relies on --------------------------------------------------------------------------------------

def test_version_and_short_help() -> None:
    version = run("--version")
    assert version.exit_code == 0 and version.stdout.strip() == f"pylogmine {pylogmine.__version__}"
    for args in (["-h"], ["ingest", "-h"], ["sql", "-h"]):
        shown = run(*args)
        assert shown.exit_code == 0 and "Usage: pylogmine" in shown.stdout


def test_sql_limit_is_pushed_into_the_query(tmp_path: Path) -> None:
    db = tmp_path / "q.duckdb"
    pylogmine.open(db).close()
    started = time.perf_counter()
    out = run("sql", "select i, i * 2 as j from range(1000000000000) t(i)", "--db", str(db), "--limit", "3",
              "--json")
    assert out.exit_code == 0, out.stderr
    assert json.loads(out.stdout) == [{"i": 0, "j": 0}, {"i": 1, "j": 2}, {"i": 2, "j": 4}]
    assert time.perf_counter() - started < 10  # a trillion rows cannot be fetched: the limit stopped the scan


def test_info_json_lists_every_match_with_its_rows(synthetic_league_db: Path, synthetic_league) -> None:
    out = run("info", "--db", str(synthetic_league_db), "--json")
    assert out.exit_code == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["database"] == str(synthetic_league_db)
    by_stem = {m["stem"]: m for m in doc["matches"]}
    assert set(by_stem) == {m.stem for m in synthetic_league}
    with duckdb.connect(str(synthetic_league_db), read_only=True) as con:
        for m in synthetic_league:
            entry = by_stem[m.stem]
            assert (entry["team_l"], entry["team_r"]) == (m.team_l, m.team_r)
            assert (entry["score_l"], entry["score_r"]) == (m.score_l, m.score_r)
            shows = con.execute("select count(*) from env_state where log_id = ?", [entry["id"]]).fetchone()[0]
            assert entry["rows"]["env_state"] == shows > 0
            assert entry["files"] == "rcg" + str(entry["files"][3]) + " rcl"


# -- the connection every command runs on -------------------------------------------------------------------------

def test_connections_cap_memory_spill_to_the_temp_dir_and_never_autoload(tmp_path: Path,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(database.MEMORY_LIMIT_ENV, "300MB")
    con = database.connect(tmp_path / "s.duckdb")
    limit, spill, install, load = con.execute(
        "select current_setting('memory_limit'), current_setting('temp_directory'), "
        "current_setting('autoinstall_known_extensions'), current_setting('autoload_known_extensions')").fetchone()
    con.close()
    assert limit == "286.1 MiB" and (install, load) == (False, False)
    assert Path(spill).parent == Path(tempfile.gettempdir()) and Path(spill).name.startswith("pylogmine-spill-")
    monkeypatch.setenv(database.MEMORY_LIMIT_ENV, "a lot")
    with pytest.raises(OptionError, match="give a size such as 2GB"):
        database.connect(None)
    bad = run("--memory-limit", "lots", "info", "--db", str(tmp_path / "s.duckdb"))
    assert bad.exit_code == 2 and "--memory-limit" in bad.stderr


def test_commands_that_read_only_their_database_cannot_touch_other_files(tmp_path: Path,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """No SQL a reading command runs (a domain expression past the checks included) may read or write a file;
    commands that read logs (ingest) or run the user's SQL keep the access, and a caller's connections after a
    command are as before."""
    path = tmp_path / "s.duckdb"
    secret = tmp_path / "secret.txt"
    secret.write_text("x\n")
    database.connect(path).close()
    seen: dict[str, bool] = {}
    opened = database.duckdb_connection

    def observed(*args, **kwargs):
        con = opened(*args, **kwargs)
        seen.setdefault("external", database._external_access)
        return con

    monkeypatch.setattr(database, "duckdb_connection", observed)
    for command, external in (["info", False], ["export-sequences", False], ["sql", True]):
        seen.clear()
        args = {"info": ["info", "--db", str(path)], "sql": ["sql", "select 1", "--db", str(path)],
                "export-sequences": ["export-sequences", "--db", str(path), "--prefix", str(tmp_path / "o")]}[command]
        run(*args)
        assert seen == {"external": external}, command
        assert database._external_access is True
    database.set_external_access(False)
    try:
        con = database.connect(path)
        with pytest.raises(duckdb.PermissionException):
            con.execute(f"select content from read_text('{secret}')").fetchall()
        with pytest.raises(duckdb.PermissionException):
            con.execute(f"copy (select 1) to '{tmp_path / 'out.csv'}'")
        assert con.execute("select count(*) from range(10)").fetchone() == (10,)
        con.close()
    finally:
        database.set_external_access(True)
    assert not (tmp_path / "out.csv").exists()


def test_the_spill_folder_is_removed_when_the_process_ends(tmp_path: Path) -> None:
    code = "from pylogmine import db; con = db.connect(None); print(db.spill_folder()); con.close()"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path)
    folder = Path(out.stdout.strip())
    assert folder.name.startswith("pylogmine-spill-") and not folder.exists()
    assert list(tmp_path.iterdir()) == []  # no .tmp in the working directory


def test_settings_are_restored_after_the_block_and_after_a_failure() -> None:
    con = database.connect(None)
    threads, order = con.execute("select current_setting('threads'), current_setting('preserve_insertion_order')"
                                 ).fetchone()
    with database.settings(con, threads=1, preserve_insertion_order=not order, memory_limit=None):
        assert con.execute("select current_setting('threads'), current_setting('preserve_insertion_order')"
                           ).fetchone() == (1, not order)
    with pytest.raises(duckdb.Error), database.settings(con, threads=1):
        con.execute("select * from no_such_table")
    assert con.execute("select current_setting('threads'), current_setting('preserve_insertion_order')"
                       ).fetchone() == (threads, order)
    with pytest.raises(ValueError, match="not a DuckDB setting name"), database.settings(con, **{"threads; x": 1}):
        pass
    con.close()


def test_learn_workers_are_capped_at_the_cores() -> None:
    from pylogmine.learn.pool import WorkerPool, default_workers

    assert WorkerPool(workers=500).workers == default_workers()
    assert WorkerPool(workers=0).workers == 0


def test_ctrl_c_is_one_line_exit_130_and_the_database_is_unchanged(tmp_path: Path) -> None:
    db = tmp_path / "c.duckdb"
    pylogmine.open(db).close()
    before = digest(db)
    process = subprocess.Popen(
        [sys.executable, "-m", "pylogmine", "sql", "create table big as select i, sqrt(i) as s from "
         "range(1000000000000) t(i) order by s desc", "--db", str(db)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # a background runner ignores SIGINT
    time.sleep(6)  # past start-up (seconds on a busy machine), inside the query
    process.send_signal(signal.SIGINT)
    _out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert err.strip() == "interrupted"
    with duckdb.connect(str(db), read_only=True) as con:
        assert con.execute("select count(*) from duckdb_tables() where table_name = 'big'").fetchone()[0] == 0
    assert digest(db) == before
