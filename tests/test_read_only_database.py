"""Every command that only reads works on a database this process may not write (the file 0444, or its folder
read-only): export-sequences, mine --db and summarize --db (counted and chosen as on a writable copy, not stored),
sql and info. When the views it reads are not fresh, it says in one line which command builds them, exit 1. The
file stays byte for byte as it was, and DuckDB leaves no .wal beside it.

The database is a copy of conftest's short_match_db. Root may write any file whatever its mode, so as root the
operating system's answer is what pylogmine asks (os.access) reporting the file or folder not writable; pylogmine
then attaches the file read-only and DuckDB refuses every write itself.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
from pathlib import Path
from typing import Iterator

import duckdb
import pytest
from typer.testing import CliRunner, Result

from pylogmine.cli import _register_commands, app

KINDS = ("file", "folder")


def run(*args: str | Path) -> Result:
    _register_commands()
    return CliRunner().invoke(app, [str(a) for a in args])


def ok(result: Result) -> Result:
    assert result.exit_code == 0, (result.exit_code, result.stderr, result.exception)
    return result


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _protect(path: Path, kind: str, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Make the database (`file`) or its folder (`folder`) read-only; return what was protected."""
    target = path if kind == "file" else path.parent
    target.chmod(0o444 if kind == "file" else 0o555)
    if os.geteuid() == 0:  # the mode does not bind root: the same answer from the check pylogmine makes
        real_access = os.access
        monkeypatch.setattr(os, "access", lambda p, mode, *a, **k: False if (
            mode & os.W_OK and Path(p).resolve() == target.resolve()) else real_access(p, mode, *a, **k))
    return target


@pytest.fixture(scope="module")
def writable_copy(short_match_db: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """What the read-only runs must give: the same commands on a copy this process may write."""
    path = tmp_path_factory.mktemp("writable") / "short.duckdb"
    shutil.copy(short_match_db, path)
    return path


@pytest.fixture(params=KINDS)
def read_only_db(request: pytest.FixtureRequest, short_match_db: Path, tmp_path: Path,
                 monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    path = tmp_path / "ro" / "short.duckdb"
    path.parent.mkdir()
    shutil.copy(short_match_db, path)
    target = _protect(path, request.param, monkeypatch)
    before = digest(path)
    yield path
    assert digest(path) == before and not path.with_name(path.name + ".wal").exists()
    target.chmod(stat.S_IRWXU)  # so the temporary folder can be removed


@pytest.fixture()
def stale_read_only_db(short_match_db: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A read-only copy whose action_symbol was built from other SQL than this pylogmine's."""
    path = tmp_path / "stale.duckdb"
    shutil.copy(short_match_db, path)
    with duckdb.connect(str(path)) as con:
        con.execute("update rendered_view set fingerprint = 'other' where name = 'action_symbol'")
    _protect(path, "file", monkeypatch)
    before = digest(path)
    yield path
    assert digest(path) == before
    path.chmod(stat.S_IRWXU)


def test_export_sequences(read_only_db: Path, writable_copy: Path, tmp_path: Path) -> None:
    ok(run("export-sequences", "--db", writable_copy, "--prefix", tmp_path / "rw"))
    out = ok(run("export-sequences", "--db", read_only_db, "--prefix", tmp_path / "ro"))
    assert out.stdout.startswith(f"{tmp_path / 'ro'}.seq: 77 sequences, 11,186 items; ")
    for suffix in (".seq", ".tax"):
        assert (tmp_path / f"ro{suffix}").read_text() == (tmp_path / f"rw{suffix}").read_text()


def test_mine_counts_and_does_not_store(read_only_db: Path, writable_copy: Path, tmp_path: Path) -> None:
    options = ("--min-support", "30", "--max-len", "2", "--json")
    stored = json.loads(ok(run("mine", "--db", writable_copy, *options, "--patterns", tmp_path / "rw.tsv")).stdout)
    out = ok(run("mine", "--db", read_only_db, *options, "--patterns", tmp_path / "ro.tsv"))
    counted = json.loads(out.stdout)
    assert counted["run_id"] is None and isinstance(stored["run_id"], int)
    assert counted["output"] == f"{read_only_db} is read-only: not stored, and {tmp_path / 'ro.tsv'}"
    assert counted["patterns"] == stored["patterns"] > 0
    assert (tmp_path / "ro.tsv").read_text() == (tmp_path / "rw.tsv").read_text()


def test_summarize_chooses_and_does_not_store(read_only_db: Path, writable_copy: Path) -> None:
    options = ("--team", "l", "--length", "2", "--k", "3", "--json")
    stored = json.loads(ok(run("summarize", "--db", writable_copy, *options)).stdout)
    out = ok(run("summarize", "--db", read_only_db, *options))
    chosen = json.loads(out.stdout)
    assert out.stderr.strip() == f"{read_only_db} is read-only: the summary is not stored in it"
    assert chosen["run_id"] is None and isinstance(stored["run_id"], int)
    different = {key for key in stored if key not in ("run_id", "seconds") and chosen[key] != stored[key]}
    assert not different and stored["k"] == 3 and 0 < chosen["accuracy"] <= 1


def test_sql_reads_and_refuses_writes(read_only_db: Path, short_match_db: Path) -> None:
    with duckdb.connect(str(short_match_db), read_only=True) as con:
        symbols = con.execute("select count(*) from action_symbol").fetchone()[0]
    out = ok(run("sql", "select count(*) as n from action_symbol", "--db", read_only_db, "--csv"))
    assert out.stdout.split() == ["n", str(symbols)] and symbols > 0
    refused = run("sql", "create table mine as select 1", "--db", read_only_db)
    assert refused.exit_code == 1 and "read-only" in refused.stderr and len(refused.stderr.splitlines()) == 1


def test_info_lists_every_view_fresh(read_only_db: Path) -> None:
    doc = json.loads(ok(run("info", "--db", read_only_db, "--json")).stdout)
    assert [m["stem"] for m in doc["matches"]] == ["20200428141309-HELIOS_base_2-vs-null"]
    assert doc["views"] and {v["state"] for v in doc["views"]} == {"fresh"}


@pytest.mark.parametrize("command", [
    ["export-sequences", "--prefix", "{out}"],
    ["mine", "--min-support", "30"],
    ["summarize", "--team", "l", "--length", "2", "--k", "3"],
])
def test_a_view_that_needs_a_build_names_the_command(command: list[str], stale_read_only_db: Path,
                                                     tmp_path: Path) -> None:
    args = [a.replace("{out}", str(tmp_path / "x")) for a in command]
    out = run(args[0], "--db", stale_read_only_db, *args[1:])
    assert out.exit_code == 1, (out.stdout, out.stderr, out.exception)
    assert out.stderr.startswith(f"error: {stale_read_only_db} is read-only, so it cannot build what this needs: ")
    assert out.stderr.rstrip().endswith(f"action_symbol (stale): run `pylogmine build --db {stale_read_only_db}` "
                                        "first")
    assert len(out.stderr.splitlines()) == 1 and not list(tmp_path.glob("x*"))


def test_sql_and_info_on_a_stale_view_name_the_build(stale_read_only_db: Path) -> None:
    out = run("sql", "select count(*) from action_symbol", "--db", stale_read_only_db)
    assert out.exit_code == 1
    assert out.stderr.strip() == f"error: action_symbol (stale): run `pylogmine build --db {stale_read_only_db}` first"
    info = ok(run("info", "--db", stale_read_only_db))
    assert info.stdout.strip().endswith(f"action_symbol (stale); run `pylogmine build --db {stale_read_only_db}`")


def test_rows_of_a_match_no_longer_loaded_are_not_fresh(short_match_db: Path, tmp_path: Path) -> None:
    """A build deletes a table's rows of matches that left `log`; until it has, reading them is refused."""
    import pylogmine
    from pylogmine.build import status

    path = tmp_path / "removed.duckdb"
    shutil.copy(short_match_db, path)
    with duckdb.connect(str(path)) as con:
        con.execute("delete from log")
        tables = {n for (n,) in con.execute("select distinct name from built_log").fetchall()}
    with pylogmine.open(path, read_only=True) as ws:
        states = {s.name: (s.state, s.detail) for s in status(ws.con, ws.domain) if s.kind == "table"}
    assert tables and set(states) == tables
    assert set(states.values()) == {("partial", "rows of 1 match(es) no longer loaded")}
