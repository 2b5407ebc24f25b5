"""Spill folders go to the system temp directory and are removed on any exit: SIGTERM and SIGHUP end a command
like Ctrl-C (rolled back, one line, exit 128 + the signal), and after a SIGKILL the next pylogmine process removes
the dead one's folder, never a live process's or anything pylogmine did not make (pylogmine.spill).

Real processes, each given its own TMPDIR so that only their folders are in it.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import duckdb
import pytest

import pylogmine
from pylogmine import spill

#: a statement that runs for hours: a sort of 10^12 rows
ENDLESS = "create table big as select i, sqrt(i) as s from range(1000000000000) t(i) order by s desc"
#: a process that opens a pylogmine connection, says its spill folder and waits for its stdin to close
HOLDER = ("from pylogmine import db; db.connect(None); print(db.spill_folder(), flush=True); "
          "import sys; sys.stdin.read()")


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def folders(temp: Path) -> list[Path]:
    return sorted(temp.glob(f"{spill.PREFIX}*"))


def start(args: list[str], temp: Path, **kwargs: object) -> subprocess.Popen:
    """A process with TMPDIR=temp and the signals at their defaults (a runner under nohup ignores SIGHUP)."""
    def defaults() -> None:
        for signum in (signal.SIGHUP, signal.SIGTERM, signal.SIGINT):
            signal.signal(signum, signal.SIG_DFL if signum != signal.SIGINT else signal.default_int_handler)

    return subprocess.Popen([sys.executable, *args], env={**os.environ, "TMPDIR": str(temp)}, text=True,
                            preexec_fn=defaults, **kwargs)


def folder_of(process: subprocess.Popen, temp: Path, timeout: float = 60) -> Path:
    """The spill folder the process made (its name carries its pid), once it exists."""
    deadline = time.time() + timeout
    while time.time() < deadline and process.poll() is None:
        mine = [f for f in folders(temp) if f"-{process.pid}-" in f.name]
        if mine:
            return mine[0]
        time.sleep(0.05)
    raise AssertionError(f"process {process.pid} made no spill folder (exit code {process.poll()})")


@pytest.fixture()
def temp(tmp_path: Path) -> Path:
    path = tmp_path / "temp"
    path.mkdir()
    return path


@pytest.mark.skipif(spill.machine() is None, reason="needs /proc to tell a process's start time")
def test_the_sweep_removes_only_folders_whose_maker_ended(tmp_path: Path) -> None:
    ended = subprocess.Popen(["sleep", "30"])
    started = spill.start_time(ended.pid)
    ended.kill()
    ended.wait()
    here, me, my_start = spill.machine(), os.getpid(), spill.start_time(os.getpid())
    assert started is not None and spill.start_time(ended.pid) is None

    def folder(name: str, *files: str) -> Path:
        path = tmp_path / name
        path.mkdir()
        for file in files:
            (path / file).write_text("x")
        return path

    dead = folder(f"{spill.PREFIX}{here}-{ended.pid}-{started}-a1", "duckdb_temp_1_0_owner",
                  "duckdb_temp_1_0_storage_S32K-0.tmp")
    reused = folder(f"{spill.PREFIX}{here}-{me}-{my_start + 1}-b2")  # this pid, but a process that began later
    live = folder(f"{spill.PREFIX}{here}-{me}-{my_start}-c3", "duckdb_temp_2_0_owner")
    elsewhere = folder(f"{spill.PREFIX}000000000000-{ended.pid}-{started}-d4")  # another boot or pid namespace
    foreign = folder(f"{spill.PREFIX}{here}-{ended.pid}-{started}-e5", "duckdb_temp_3_0_owner", "notes.txt")
    unnamed = folder(f"{spill.PREFIX}f6")  # made where /proc could not say who made it
    target = folder("elsewhere", "duckdb_temp_4_0_owner")
    link = tmp_path / f"{spill.PREFIX}{here}-{ended.pid}-{started}-g7"
    link.symlink_to(target)
    plain_file = tmp_path / f"{spill.PREFIX}{here}-{ended.pid}-{started}-h8"
    plain_file.write_text("x")

    assert sorted(spill.sweep(tmp_path)) == sorted([dead, reused])
    assert not dead.exists() and not reused.exists()
    for kept in (live, elsewhere, foreign, unnamed, target, link, plain_file):
        assert kept.exists(), kept
    assert sorted(p.name for p in foreign.iterdir()) == ["duckdb_temp_3_0_owner", "notes.txt"]
    assert [p.name for p in target.iterdir()] == ["duckdb_temp_4_0_owner"]


@pytest.mark.parametrize("signum, code, word", [
    (signal.SIGTERM, 143, "terminated"),
    (signal.SIGHUP, 129, "hung up"),
])
def test_a_stopping_signal_rolls_back_and_removes_the_spill_folder(signum: int, code: int, word: str,
                                                                   temp: Path, tmp_path: Path) -> None:
    db = tmp_path / "c.duckdb"
    pylogmine.open(db).close()
    before = digest(db)
    process = start(["-m", "pylogmine", "sql", ENDLESS, "--db", str(db)], temp,
                    stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    folder = folder_of(process, temp)
    time.sleep(1.5)  # past opening the database, inside the sort
    assert process.poll() is None, process.communicate()
    process.send_signal(signum)
    _out, err = process.communicate(timeout=60)
    assert process.returncode == code, err
    assert err.strip() == word
    assert not folder.exists() and folders(temp) == []
    with duckdb.connect(str(db), read_only=True) as con:
        assert con.execute("select count(*) from duckdb_tables() where table_name = 'big'").fetchone()[0] == 0
    assert digest(db) == before


@pytest.mark.skipif(spill.machine() is None, reason="needs /proc to tell a process's start time")
def test_after_a_kill_the_next_process_removes_the_dead_ones_folder(temp: Path, tmp_path: Path) -> None:
    db = tmp_path / "k.duckdb"
    pylogmine.open(db).close()
    killed = start(["-m", "pylogmine", "sql", ENDLESS, "--db", str(db)], temp,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    live = start(["-c", HOLDER], temp, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        dead_folder = folder_of(killed, temp)
        live_folder = Path(live.stdout.readline().strip())
        time.sleep(1.0)  # inside the sort: spill files may be there too
        killed.kill()
        killed.wait(timeout=30)
        assert killed.returncode == -signal.SIGKILL and dead_folder.is_dir()  # nothing ran to remove it

        next_one = start(["-m", "pylogmine", "sql", "select 42 as n", "--db", str(db), "--csv"], temp,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        out, err = next_one.communicate(timeout=120)
        assert next_one.returncode == 0 and out.split() == ["n", "42"], err
        assert not dead_folder.exists()
        assert live_folder.is_dir() and folders(temp) == [live_folder]  # the next one's own folder went at its exit
    finally:
        for process in (killed, live):
            if process.poll() is None:
                process.kill()
        live.communicate(timeout=30)
