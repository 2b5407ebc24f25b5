"""Input that is wrong without looking wrong: each case is refused with file:line, the database byte-unchanged,
or loaded by a rule docs/INGEST.md states. Built from a short real match by changing one thing at a time."""

from __future__ import annotations

import gzip
import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import pylogmine
from pylogmine.errors import PylogmineError
from pylogmine.ingest import IngestError, LogFormatError
from conftest import ROBOCUP

SMALL = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"
EXCERPT = ROBOCUP / "real" / "20190314135110-CYRUS_0-vs-HELIOS2018_1.rcg.gz"
SHORT_GAME = ROBOCUP / "league" / "20261213192826-Cyrus2DBase_0-vs-HELIOS_base_0"


@pytest.fixture(scope="module")
def rcg() -> list[str]:
    return gzip.decompress(SMALL.with_suffix(".rcg.gz").read_bytes()).decode().splitlines()


@pytest.fixture(scope="module")
def rcl() -> list[str]:
    return gzip.decompress(SMALL.with_suffix(".rcl.gz").read_bytes()).decode().splitlines()


@pytest.fixture(scope="module")
def jsonl(tmp_path_factory: pytest.TempPathFactory) -> list[dict]:
    """The short match exported as JSONL records."""
    from pylogmine.ingest.jsonl import export_jsonl

    out = tmp_path_factory.mktemp("jsonl") / "m.jsonl"
    with pylogmine.open() as ws:
        (result,) = ws.ingest([SMALL.with_suffix(".rcg.gz"), SMALL.with_suffix(".rcl.gz")])
        export_jsonl(ws.con, result.log_id, out)
    return [json.loads(line) for line in out.read_text().splitlines()]


@pytest.fixture(scope="module")
def base_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A database with one match in it already, which every refusal must leave byte for byte as it was."""
    path = tmp_path_factory.mktemp("base") / "base.duckdb"
    with pylogmine.open(path) as ws:
        ws.ingest([EXCERPT])
    return path


def _write(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines) + "\n")
    return path


def _write_jsonl(path: Path, records: list[dict]) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def refused(base_db: Path, tmp_path: Path, files: list[Path], line: int | None, message: str) -> LogFormatError:
    """Ingest must raise one one-line LogFormatError naming the file and line, and leave the database as it was."""
    db = tmp_path / "db.duckdb"
    db.write_bytes(base_db.read_bytes())
    before, present = _digest(db), set(tmp_path.rglob("*"))
    with pylogmine.open(db) as ws, pytest.raises(LogFormatError) as info:
        ws.ingest(files)
    assert _digest(db) == before
    assert set(tmp_path.rglob("*")) == present  # no file written beside the inputs (a .wal, a spill, a copy)
    error = info.value
    assert error.path.name in {f.name for f in files}
    assert (error.line, message in error.reason) == (line, True), str(error)
    assert "\n" not in str(error)
    return error


def _show_index(lines: list[str], cycle: int) -> int:
    return next(i for i, line in enumerate(lines) if line.startswith(f"(show {cycle} "))


def _cli(files: list[Path], db: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pylogmine", "ingest", *map(str, files), "--db", str(db)],
                          capture_output=True, text=True)


# -- rcg -------------------------------------------------------------------------------------------------------

def test_a_show_repeated_during_play_on_is_not_a_stoppage(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    lines = list(rcg)
    at = _show_index(lines, 60)  # play_on from cycle 25 to 100
    lines.insert(at + 1, lines[at])
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 2, "cycle 60 shown again during play_on")


def test_swapped_shows(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    lines = list(rcg)
    at = _show_index(lines, 60)
    lines[at], lines[at + 1] = lines[at + 1], lines[at]
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, "out of order: cycle 61 after cycle 59 and before cycle 60")


def test_a_show_going_back(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    lines = list(rcg)
    at = _show_index(lines, 60)
    lines[at] = lines[at].replace("(show 60 ", "(show 30 ", 1)
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, "goes backwards: cycle 30 after cycle 59")


def test_cycle_999999_mid_file(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    lines = list(rcg)
    at = _show_index(lines, 60)
    lines[at] = lines[at].replace("(show 60 ", "(show 999999 ", 1)
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, "out of order: cycle 999999 after cycle 59")


def test_cycle_999999_at_the_end_is_a_jump(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    lines = list(rcg)
    at = max(i for i, line in enumerate(lines) if line.startswith("(show "))
    lines[at] = re.sub(r"^\(show \d+ ", "(show 999999 ", lines[at])
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, "cycle jumps from 277 to 999999")


@pytest.mark.parametrize("unum,message", [("0", "absurd unum (allowed 1 to 11): 0"),
                                          ("99", "absurd unum (allowed 1 to 11): 99"),
                                          ("12", "absurd unum (allowed 1 to 11): 12"),
                                          ("99999999999", "absurd unum (allowed 1 to 11): 99999999999")])
def test_player_numbers(base_db: Path, tmp_path: Path, rcg: list[str], unum: str, message: str) -> None:
    lines = list(rcg)
    at = _show_index(lines, 60)
    # unum 12 is a twelfth player: the block of player 3 again, numbered 12
    block = re.search(r" \(\(l 3\).*?\(c [\d ]+\)\)", lines[at]).group(0)
    lines[at] = lines[at][:-1] + block.replace("((l 3)", f"((l {unum})") + ")"
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, message)


@pytest.mark.parametrize("old,new,message", [
    (r"\(s 8000 1 ", "(s 8000 1e999 ", "effort is not a finite number: inf"),
    (r"\(s 8000 ", "(s -1e300 ", "absurd stamina (allowed 0 to 10000000): -1e+300"),
    (r"\(v h 180\)", "(v h 1e300)", "absurd view_width"),
    (r"\(v h 180\)", "(v h -5)", "absurd view_width"),
    (r" 0x9 ", " 0xFFFFFFFFFFFF ", "state is missing or not a number"),
])
def test_absurd_player_values(base_db: Path, tmp_path: Path, rcg: list[str], old: str, new: str, message: str) -> None:
    lines = list(rcg)
    at = _show_index(lines, 60)
    assert re.search(old, lines[at])
    lines[at] = re.sub(old, new, lines[at], count=1)
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, message)


def test_a_score_overflowing_int32(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    lines = list(rcg)
    at = lines.index("(team 101 HELIOS_base null 1 0)")
    lines[at] = "(team 101 HELIOS_base null 99999999999 0)"
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, "absurd score_l")


def test_gzip_followed_by_junk(base_db: Path, tmp_path: Path) -> None:
    path = tmp_path / "m.rcg.gz"
    path.write_bytes(SMALL.with_suffix(".rcg.gz").read_bytes() + b"junk bytes")
    refused(base_db, tmp_path, [path], None, "10 bytes of junk after the gzip stream")


def test_header_only_rcg(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    lines = rcg[: _show_index(rcg, 1)]
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcg", lines)], None, "no show lines")


def test_crlf_line_endings(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    path = tmp_path / "m.rcg"
    path.write_bytes(("\r\n".join(rcg) + "\r\n").encode())
    refused(base_db, tmp_path, [path], 1, "CRLF line endings")
    out = _cli([path], tmp_path / "cli.duckdb")
    assert out.returncode == 1 and "CRLF line endings" in out.stderr and len(out.stderr.strip().splitlines()) == 1


# -- rcl -------------------------------------------------------------------------------------------------------

def test_rcl_cycles_going_back(base_db: Path, tmp_path: Path, rcl: list[str]) -> None:
    lines = list(rcl)
    at = 3000  # cycle 101,2
    lines[at] = "50,0\t" + lines[at].split("\t", 1)[1]
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcl", lines)], at + 1, "goes backwards: cycle 50,0 after cycle 101,2")


@pytest.mark.parametrize("unum", ["0", "12"])
def test_rcl_player_numbers(base_db: Path, tmp_path: Path, rcl: list[str], unum: str) -> None:
    lines = list(rcl)
    lines.insert(3000, f"101,2\tRecv HELIOS_base_{unum}: (dash 50)")
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcl", lines)], 3001, f"absurd unum (allowed 1 to 11): {unum}: (dash 50)")


@pytest.mark.parametrize("command,message", [("(turn 10 20 30 40)", "turn takes at most 1 number: (turn 10 20 30 40)"),
                                             ("(kick 10 20 30)", "kick takes at most 2 numbers"),
                                             ("(tackle 10 maybe)", "tackle takes at most 1 number and on/off/true/false")])
def test_rcl_too_many_arguments(base_db: Path, tmp_path: Path, rcl: list[str], command: str, message: str) -> None:
    lines = list(rcl)
    lines.insert(3000, f"101,2\tRecv HELIOS_base_9: {command}")
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcl", lines)], 3001, message)


def test_rcl_cycle_overflowing_int32(base_db: Path, tmp_path: Path, rcl: list[str]) -> None:
    lines = list(rcl) + ["99999999999,0\tRecv HELIOS_base_9: (turn 0)"]
    refused(base_db, tmp_path, [_write(tmp_path / "m.rcl", lines)], len(lines), "absurd cycle (allowed 0 to 1000000): 99999999999")


def test_rcg_and_rcl_of_other_teams(base_db: Path, tmp_path: Path, rcg: list[str]) -> None:
    rcg_path = _write(tmp_path / "m.rcg", rcg)
    other = tmp_path / "m.rcl.gz"
    other.write_bytes(SHORT_GAME.with_suffix(".rcl.gz").read_bytes())
    refused(base_db, tmp_path, [rcg_path, other], None, "the two files are of different matches")


def test_rcg_and_rcl_of_other_cycles(base_db: Path, tmp_path: Path, rcg: list[str], rcl: list[str]) -> None:
    files = [_write(tmp_path / "m.rcg", rcg), _write(tmp_path / "m.rcl", rcl[:2000])]
    last = int(rcl[1999].split(",")[0])
    refused(base_db, tmp_path, files, None, f"it ends at cycle {last}, but the game record m.rcg ends at 277")


def test_rcg_and_rcl_of_other_scores(base_db: Path, tmp_path: Path, rcg: list[str], rcl: list[str]) -> None:
    lines = [line for line in rcl if "(referee goal_l_2)" not in line]
    files = [_write(tmp_path / "m.rcg", rcg), _write(tmp_path / "m.rcl", lines)]
    refused(base_db, tmp_path, files, None, "its referee counts 1-0 goals, but the game record m.rcg ends 2-0")


# -- JSONL -----------------------------------------------------------------------------------------------------

def _first(records: list[dict], kind: str) -> int:
    return next(i for i, r in enumerate(records) if r["RecordType"] == kind)


@pytest.mark.parametrize("key,value,message", [
    ("x", "NaN", "x is not a finite number: nan"),
    ("x", "Infinity", "x is not a finite number: inf"),
    ("x", 1e12, "absurd x (allowed -1000 to 1000): 1000000000000"),
    ("x", "left", "x is not a number: left"),
    ("unum", 99999999999, "absurd unum (allowed 1 to 11): 99999999999"),
    ("TimeStamp", -100, "negative TimeStamp -100"),
    ("TimeStamp", 150, "TimeStamp 150 is not a multiple of StepMs"),
    ("colour", "red", "unknown key colour for RecordType AgentState"),
])
def test_jsonl_values(base_db: Path, tmp_path: Path, jsonl: list[dict], key: str, value: object, message: str) -> None:
    records = [dict(r) for r in jsonl]
    at = _first(records, "AgentState") + 5
    records[at][key] = value
    refused(base_db, tmp_path, [_write_jsonl(tmp_path / "m.jsonl", records)], at + 1, message)


@pytest.mark.parametrize("value", [True, {"a": 1}])
def test_jsonl_no_number_where_one_belongs(base_db: Path, tmp_path: Path, jsonl: list[dict], value: object) -> None:
    records = [dict(r) for r in jsonl]
    at = _first(records, "AgentState") + 7
    records[at]["stamina"] = value
    refused(base_db, tmp_path, [_write_jsonl(tmp_path / "m.jsonl", records)], at + 1, "stamina is not a number")


def test_jsonl_no_number_in_a_gzip_file(base_db: Path, tmp_path: Path, jsonl: list[dict]) -> None:
    # the text of a gzip file reaches DuckDB another way than a plain file's
    records = [dict(r) for r in jsonl]
    at = _first(records, "AgentState") + 9
    records[at]["stamina"] = False
    path = tmp_path / "m.jsonl.gz"
    path.write_bytes(gzip.compress("".join(json.dumps(r) + "\n" for r in records).encode()))
    refused(base_db, tmp_path, [path], at + 1, "stamina is not a number: false")


@pytest.mark.parametrize("line,message", [
    ("garbage", "not a JSON object"),
    ("[1, 2]", "not a JSON object"),
    ("", "not a JSON object"),
    ('{"TimeStamp": 100', "not a JSON object"),
    ('{"TimeStamp": 100}', "not a JSON object with a RecordType"),
    ('{"TimeStamp": 100, "RecordType": "Weather"}', "unknown RecordType Weather"),
])
def test_jsonl_line_that_is_no_record(base_db: Path, tmp_path: Path, jsonl: list[dict], line: str,
                                      message: str) -> None:
    lines = [json.dumps(r) for r in jsonl]
    at = _first(jsonl, "AgentAction") + 11
    lines.insert(at, line)
    error = refused(base_db, tmp_path, [_write(tmp_path / "m.jsonl", lines)], at + 1, message)
    assert error.reason.startswith(message)


def test_jsonl_lenient_skips_a_line_that_is_not_json(tmp_path: Path, jsonl: list[dict]) -> None:
    lines = [json.dumps(r) for r in jsonl]
    at = _first(jsonl, "AgentState") + 3
    lines.insert(at, "{not json")
    with pylogmine.open() as ws:
        (result,) = ws.ingest([_write(tmp_path / "m.jsonl", lines)], lenient=True)
        rows = ws.con.execute("select count(*) from agent_state").fetchone()[0]
    assert [(line, reason) for _, line, reason in result.skipped_lines] == [(at + 1, "not a JSON object")]
    assert rows == sum(r["RecordType"] == "AgentState" for r in jsonl) == 7546


@pytest.mark.parametrize("sparse", [False, True])
def test_jsonl_unknown_key_in_place_of_a_known_one(base_db: Path, tmp_path: Path, jsonl: list[dict],
                                                   sparse: bool) -> None:
    # as many keys as its record's columns, one of them unknown; in a file with every key or without the NULL ones
    records = [{k: v for k, v in r.items() if v is not None} if sparse else dict(r) for r in jsonl]
    at = _first(records, "AgentState") + 4
    records[at] = {("colour" if k == "vx" else k): v for k, v in records[at].items()}
    refused(base_db, tmp_path, [_write_jsonl(tmp_path / "m.jsonl", records)], at + 1,
            "unknown key colour for RecordType AgentState")


def test_jsonl_unknown_key_named_at_its_first_line(base_db: Path, tmp_path: Path, jsonl: list[dict]) -> None:
    records = [dict(r) for r in jsonl]
    first = _first(records, "AgentAction") + 20
    for at in (first + 30, first, first + 60):
        records[at]["colour"] = "red"
    error = refused(base_db, tmp_path, [_write_jsonl(tmp_path / "m.jsonl", records)], first + 1,
                    "unknown key colour for RecordType AgentAction")
    assert error.reason == "unknown key colour for RecordType AgentAction"  # one reason per key: at its first line


def test_jsonl_missing_nullable_keys_load_as_null(tmp_path: Path, jsonl: list[dict]) -> None:
    # export-jsonl writes every key; a file without the ones that are NULL anyway gives the same rows
    full = _write_jsonl(tmp_path / "full.jsonl", jsonl)
    sparse = _write_jsonl(tmp_path / "sparse.jsonl", [{k: v for k, v in r.items() if v is not None} for r in jsonl])
    rows = []
    for path in (full, sparse):
        with pylogmine.open() as ws:
            ws.ingest([path])
            rows.append([ws.con.execute(f"select * exclude (log_id) from {t} order by all").fetchall()
                         for t in ("env_state", "agent_state", "agent_action", "team_event")])
    assert rows[0] == rows[1] and len(rows[0][1]) == 7546


def test_jsonl_line_no_overflowing_int32(base_db: Path, tmp_path: Path, jsonl: list[dict]) -> None:
    records = [dict(r) for r in jsonl]
    at = _first(records, "AgentAction") + 3
    records[at]["line_no"] = 1e20
    error = refused(base_db, tmp_path, [_write_jsonl(tmp_path / "m.jsonl", records)], at + 1, "absurd line_no")
    assert error.reason.endswith("1e+20")


def test_jsonl_id_is_its_content_whatever_it_claims(tmp_path: Path, jsonl: list[dict]) -> None:
    from pylogmine.ingest.jsonl import export_jsonl

    db = tmp_path / "m.duckdb"
    with pylogmine.open(db) as ws:
        (small,) = ws.ingest([SMALL.with_suffix(".rcg.gz"), SMALL.with_suffix(".rcl.gz")])
        (excerpt,) = ws.ingest([EXCERPT])
        export_jsonl(ws.con, excerpt.log_id, tmp_path / "other.jsonl")
        ws.con.execute("delete from log where log_id = ?", [excerpt.log_id])  # keep only the small match
    records = [json.loads(line) for line in (tmp_path / "other.jsonl").read_text().splitlines()]
    records[0]["LogId"] = small.log_id  # claims to be the small match
    forged = _write_jsonl(tmp_path / "forged.jsonl", records)
    with pylogmine.open(db) as ws:
        (loaded,) = ws.ingest([forged])
        assert loaded.status == "loaded" and loaded.log_id != small.log_id
        (again,) = ws.ingest([forged], replace=True)
        assert again.status == "replaced" and again.log_id == loaded.log_id
        shows = dict(ws.con.execute("select log_id, count(*) from env_state group by all").fetchall())
    assert shows[small.log_id] == 343 and shows[loaded.log_id] == 540


def test_already_loaded_comes_from_the_file_hash(tmp_path: Path, jsonl: list[dict]) -> None:
    path = _write_jsonl(tmp_path / "m.jsonl", jsonl)
    with pylogmine.open(tmp_path / "m.duckdb") as ws:
        (first,) = ws.ingest([path])
        # a file whose text is not read cannot fail: spoil the staging reader and ask again
        from pylogmine.ingest import load

        original = load.read_source
        load.read_source = None  # type: ignore[assignment]
        try:
            (again,) = ws.ingest([path])
        finally:
            load.read_source = original
    assert (first.status, again.status, again.log_id) == ("loaded", "already loaded", first.log_id)


# -- the command ------------------------------------------------------------------------------------------------

def test_a_refusal_says_what_was_loaded_before_it(tmp_path: Path, rcl: list[str]) -> None:
    bad = list(rcl)
    bad.insert(100, "garbage")
    files = [SMALL.with_suffix(".rcg.gz"), SMALL.with_suffix(".rcl.gz"), _write(tmp_path / "zz-other.rcl", bad)]
    with pylogmine.open() as ws, pytest.raises(LogFormatError) as info:
        ws.ingest(files)
    assert info.value.line == 101
    assert info.value.reason.endswith(f"; loaded before it: {SMALL.name}")


def test_an_interrupt_rolls_back_and_is_one_line(base_db: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from pylogmine.ingest import load

    def interrupted(*args: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setitem(load.ADAPTERS, "rcl", interrupted)
    db = tmp_path / "db.duckdb"
    db.write_bytes(base_db.read_bytes())
    before = _digest(db)
    with pylogmine.open(db) as ws, pytest.raises(IngestError) as info:
        ws.ingest([SMALL.with_suffix(".rcg.gz"), SMALL.with_suffix(".rcl.gz")])
    assert isinstance(info.value, KeyboardInterrupt) and isinstance(info.value, PylogmineError)
    assert str(info.value) == f"interrupted: nothing of match {SMALL.name} was written"
    assert _digest(db) == before
