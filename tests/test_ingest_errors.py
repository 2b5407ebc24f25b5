"""Bad input: each class gets an error naming the file and line, exit code 1, and an unchanged database."""

from __future__ import annotations

import gzip
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest

import pylogmine
from pylogmine.ingest import source as source_module
from pylogmine.ingest.source import LogFormatError, pieces, read_source, stage_lines
from conftest import ROBOCUP

SMALL = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"


@pytest.fixture(scope="module")
def rcg_lines() -> list[str]:
    return gzip.decompress(SMALL.with_suffix(".rcg.gz").read_bytes()).decode().split("\n")


@pytest.fixture(scope="module")
def rcl_lines() -> list[str]:
    return gzip.decompress(SMALL.with_suffix(".rcl.gz").read_bytes()).decode().split("\n")


def _write(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines))
    return path


def _first_show(lines: list[str]) -> int:
    return next(i for i, line in enumerate(lines) if line.startswith("(show "))


def _assert_refused(tmp_path: Path, files: list[Path], line: int | None, message: str) -> None:
    db = tmp_path / "db.duckdb"
    with pylogmine.open(db) as ws:
        ws.ingest([ROBOCUP / "real" / "20190314135110-CYRUS_0-vs-HELIOS2018_1.rcg.gz"])
        before = ws.con.execute("select (select count(*) from log), (select count(*) from agent_state), "
                                "(select count(*) from agent_action), (select count(*) from env_state)").fetchone()
        with pytest.raises(LogFormatError) as info:
            ws.ingest(files)
        after = ws.con.execute("select (select count(*) from log), (select count(*) from agent_state), "
                               "(select count(*) from agent_action), (select count(*) from env_state)").fetchone()
    assert after == before
    error = info.value
    assert error.path.name in {f.name for f in files}
    assert error.line == line
    assert message in error.reason
    # the command line says the same and exits with 1
    out = subprocess.run([sys.executable, "-m", "pylogmine", "ingest", *map(str, files), "--db", str(db)],
                         capture_output=True, text=True)
    assert out.returncode == 1
    assert f"{error.path.name}" in out.stderr and message in out.stderr


def test_truncated_gzip(tmp_path: Path) -> None:
    data = SMALL.with_suffix(".rcg.gz").read_bytes()
    path = tmp_path / "cut.rcg.gz"
    path.write_bytes(data[: len(data) // 2])
    partial = gzip.decompress(data)
    _assert_refused(tmp_path, [path], None if False else _complete_lines_before_cut(data), "truncated gzip")
    assert partial  # the original is fine


def _complete_lines_before_cut(data: bytes) -> int:
    import zlib

    out = zlib.decompressobj(wbits=47).decompress(data[: len(data) // 2])
    return out.count(b"\n") + 1


def test_truncated_last_line(tmp_path: Path, rcg_lines: list[str]) -> None:
    lines = [line for line in rcg_lines if line]
    lines[-1] = lines[-1][: len(lines[-1]) // 2]
    _assert_refused(tmp_path, [_write(tmp_path / "m.rcg", lines)], len(lines), "truncated last line")


def test_truncated_rcl_line(tmp_path: Path, rcl_lines: list[str]) -> None:
    lines = [line for line in rcl_lines if line]
    lines[-1] = lines[-1][:-12]
    _assert_refused(tmp_path, [_write(tmp_path / "m.rcl", lines)], len(lines), "truncated")


@pytest.mark.parametrize("header,message", [("ULG3", "unsupported version"), ("ULG1", "unsupported version"),
                                            ('{"type": "header", "version": "18"}', "unsupported version"),
                                            ("JSON", "unsupported version"), ("hello", "not an rcg")])
def test_unknown_version(tmp_path: Path, rcg_lines: list[str], header: str, message: str) -> None:
    _assert_refused(tmp_path, [_write(tmp_path / "m.rcg", [header] + rcg_lines[1:])], 1, message)


def test_binary_header(tmp_path: Path) -> None:
    path = tmp_path / "m.rcg"
    path.write_bytes(b"ULG\x03\x00\x01\x02\x03" * 10)
    _assert_refused(tmp_path, [path], 1, "NUL byte")


@pytest.mark.parametrize("garbage,message", [("hello world", "unrecognised line"),
                                             ("(show 12 ((b) 1 2 3 4) ((l 1) oops))", "malformed show line"),
                                             ("", "empty line"), ("(playmode 12 Play On!)", "malformed playmode")])
def test_garbage_rcg_line(tmp_path: Path, rcg_lines: list[str], garbage: str, message: str) -> None:
    lines = list(rcg_lines)
    at = _first_show(lines) + 5
    lines.insert(at, garbage)
    _assert_refused(tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, message)


@pytest.mark.parametrize("value,message", [("nan", "malformed show line"), ("1e300", "absurd ball_x (allowed -1000 to 1000): 1e+300")])
def test_nan_or_absurd_number_in_show(tmp_path: Path, rcg_lines: list[str], value: str, message: str) -> None:
    lines = list(rcg_lines)
    at = _first_show(lines) + 3
    head, rest = lines[at].split("((b) ", 1)
    lines[at] = head + "((b) " + value + " " + rest.split(" ", 1)[1]
    _assert_refused(tmp_path, [_write(tmp_path / "m.rcg", lines)], at + 1, message)


@pytest.mark.parametrize("command,message", [("(dash nan)", "p1 is not a finite number: nan: (dash nan)"),
                                             ("(kick 1e99 0)", "absurd p1 (allowed -1000000 to 1000000): 1e+99"),
                                             ("(kick 50)", "kick needs 2 numeric parameters"),
                                             ("(turn left)", "turn needs 1 numeric parameter")])
@pytest.mark.parametrize("where", ["early", "late"])
def test_bad_command_parameters(tmp_path: Path, rcl_lines: list[str], command: str, message: str, where: str) -> None:
    lines = list(rcl_lines)
    at = 200 if where == "early" else len(lines) - 200
    cycle = lines[at].split("\t")[0]
    lines.insert(at, f"{cycle}\tRecv HELIOS_base_7: {command}(done)")
    _assert_refused(tmp_path, [_write(tmp_path / "m.rcl", lines)], at + 1, message)


def test_garbage_rcl_line(tmp_path: Path, rcl_lines: list[str]) -> None:
    lines = list(rcl_lines)
    lines.insert(100, "this is not a command log line")
    _assert_refused(tmp_path, [_write(tmp_path / "m.rcl", lines)], 101, "not an rcl line")


@pytest.mark.parametrize("gzipped", [False, True])  # DuckDB reads a plain file, and decodes a gzip file's bytes
def test_non_utf8_bytes(tmp_path: Path, rcg_lines: list[str], gzipped: bool) -> None:
    path = tmp_path / ("m.rcg.gz" if gzipped else "m.rcg")
    data = "\n".join(rcg_lines).encode()
    cut = data.index(b"\n(show 10 ") + 1
    bad = data[:cut] + b"(show 10 \xff\xfe" + data[cut + 9:]
    path.write_bytes(gzip.compress(bad) if gzipped else bad)
    line = data[:cut].count(b"\n") + 1
    _assert_refused(tmp_path, [path], line, "not UTF-8")


def test_nul_byte_deep_in_the_file(tmp_path: Path, rcl_lines: list[str]) -> None:
    path = tmp_path / "m.rcl"
    lines = list(rcl_lines)
    lines[500] = lines[500][:10] + "\x00" + lines[500][10:]
    _write(path, lines)
    _assert_refused(tmp_path, [path], 501, "NUL byte")


@pytest.mark.parametrize("text", ["", " \n\n\t\n"])
def test_empty_file(tmp_path: Path, text: str) -> None:
    path = tmp_path / "m.rcl"
    path.write_text(text)
    _assert_refused(tmp_path, [path], None, "empty file")


def test_neither_rcg_nor_rcl(tmp_path: Path) -> None:
    path = tmp_path / "notes.txt"
    path.write_text("hello\n")
    _assert_refused(tmp_path, [path], None, "neither an .rcg, .rcl nor .jsonl")


def test_a_bad_rcl_keeps_its_good_rcg_out_too(tmp_path: Path, rcg_lines: list[str], rcl_lines: list[str]) -> None:
    rcg = _write(tmp_path / "pair.rcg", rcg_lines)
    bad = list(rcl_lines)
    bad.insert(50, "garbage")
    rcl = _write(tmp_path / "pair.rcl", bad)
    _assert_refused(tmp_path, [rcg, rcl], 51, "not an rcl line")


def test_lenient_skips_and_reports(tmp_path: Path, rcg_lines: list[str]) -> None:
    lines = list(rcg_lines)
    at = _first_show(lines) + 5
    lines.insert(at, "garbage one")
    lines.insert(at + 10, "(show 77 ((b) nan 0 0 0))")
    path = _write(tmp_path / "m.rcg", lines)
    with pylogmine.open() as ws:
        (result,) = ws.ingest([path], lenient=True)
        shows = ws.con.execute("select count(*) from env_state").fetchone()[0]
    assert [(line, reason.split(":")[0]) for _, line, reason in result.skipped_lines] == [
        (at + 1, "unrecognised line"), (at + 11, "malformed show line")]
    assert shows == 343
    out = subprocess.run([sys.executable, "-m", "pylogmine", "ingest", str(path), "--db", str(tmp_path / "l.duckdb"),
                          "--lenient"], capture_output=True, text=True)
    assert out.returncode == 0 and "skipped 2 bad lines" in out.stderr


def test_lenient_skips_bad_commands_and_keeps_the_rest(tmp_path: Path, rcl_lines: list[str]) -> None:
    lines = list(rcl_lines)
    late, early = len(lines) - 300, 300
    for at in (late, early):  # the later one first, so the earlier insert shifts it by one
        lines.insert(at, f"{lines[at].split(chr(9))[0]}\tRecv HELIOS_base_7: (kick 1e99 0)(done)")
    with pylogmine.open() as ws:
        (result,) = ws.ingest([_write(tmp_path / "m.rcl", lines)], lenient=True)
        kept = ws.con.execute("select count(*) from agent_action where line_no in (?, ?)", [early + 1, late + 2]).fetchone()
        total = ws.con.execute("select count(*) from agent_action").fetchone()[0]
    with pylogmine.open() as ws:
        ws.ingest([SMALL.with_suffix(".rcl.gz")])
        clean = ws.con.execute("select count(*) from agent_action").fetchone()[0]
    assert [(line, reason.split(":")[0]) for _, line, reason in result.skipped_lines] == [
        (early + 1, "absurd p1 (allowed -1000000 to 1000000)"), (late + 2, "absurd p1 (allowed -1000000 to 1000000)")]
    assert kept == (0,) and total == clean


def test_lenient_keeps_the_stoppage_numbering(tmp_path: Path, rcg_lines: list[str]) -> None:
    # cycle 101 of this match is a stoppage shown 51 times; spoil its second show
    lines = list(rcg_lines)
    second = [i for i, line in enumerate(lines) if line.startswith("(show 101 ")][1]
    lines[second] = "(show 101 ((b) broken"
    with pylogmine.open() as ws:
        ws.ingest([SMALL.with_suffix(".rcg.gz")])
        clean = dict(ws.con.execute("select stopped, x from agent_state where cycle = 101 and side = 'l' and unum = 2").fetchall())
    with pylogmine.open() as ws:
        (result,) = ws.ingest([_write(tmp_path / "m.rcg", lines)], lenient=True)
        spoilt = dict(ws.con.execute("select stopped, x from agent_state where cycle = 101 and side = 'l' and unum = 2").fetchall())
    assert [line for _, line, _ in result.skipped_lines] == [second + 1]
    assert len(clean) == 51 and set(spoilt) == set(clean) - {1}
    assert all(spoilt[k] == clean[k] for k in spoilt)


def test_lenient_loads_a_truncated_gzip_up_to_the_cut(tmp_path: Path) -> None:
    data = SMALL.with_suffix(".rcg.gz").read_bytes()
    path = tmp_path / "cut.rcg.gz"
    path.write_bytes(data[: len(data) // 2])
    complete = _complete_lines_before_cut(data) - 1
    with pylogmine.open() as ws:
        (result,) = ws.ingest([path], lenient=True)
        shows = ws.con.execute("select count(*) from env_state").fetchone()[0]
    assert [(line, reason.split(":")[0]) for _, line, reason in result.skipped_lines] == [
        (complete + 1, "truncated gzip file")]
    assert 0 < shows < 343


def test_one_match_from_other_files_is_not_loaded_twice(tmp_path: Path) -> None:
    from pylogmine.ingest import IngestError

    rcg, rcl = SMALL.with_suffix(".rcg.gz"), SMALL.with_suffix(".rcl.gz")
    with pylogmine.open(tmp_path / "m.duckdb") as ws:
        ws.ingest([rcl])
        with pytest.raises(IngestError, match="already loaded as log"):
            ws.ingest([rcg, rcl])
        (result,) = ws.ingest([rcg, rcl], replace=True)
        rows = ws.con.execute("select count(*), bool_and(rcg_file is not null), (select count(*) from agent_action) "
                              "from log").fetchone()
    assert result.status == "replaced"
    assert rows == (1, True, 14455)


def test_cli_refuses_a_newer_or_foreign_database_cleanly(tmp_path: Path) -> None:
    newer = tmp_path / "newer.duckdb"
    with pylogmine.open(newer) as ws:
        ws.con.execute("insert into schema_version (version, name, sqlglot_version) values (99, 'future', 'x')")
    foreign = tmp_path / "foreign.duckdb"
    foreign.write_text("not a database\n")
    for db, message in ((newer, "newer than this pylogmine"), (foreign, str(foreign.name))):
        out = subprocess.run([sys.executable, "-m", "pylogmine", "info", "--db", str(db)], capture_output=True, text=True)
        assert out.returncode == 1 and message in out.stderr and "Traceback" not in out.stderr


def test_unknown_view_name_is_an_error() -> None:
    with pylogmine.open() as ws, pytest.raises(KeyError, match="no view named kick_outcom"):
        ws.build_views(["kick_outcom"])


def test_a_file_that_grows_while_it_is_read(tmp_path: Path, rcl_lines: list[str]) -> None:
    # the log of a game still running: the text DuckDB reads must be the text that was hashed
    path = _write(tmp_path / "live.rcl", rcl_lines[:100])
    source = read_source(path)
    with path.open("a") as handle:
        handle.write("\n" + rcl_lines[100])
    with pytest.raises(LogFormatError, match="changed while it was read"):
        stage_lines(duckdb.connect(), source, "rcl_line")


@pytest.mark.parametrize("text", [b"a\nbb\n\nccc\n", b"a\nbb\n\nccc", b"\n\nx\n\n", b"one line", b"\n"])
@pytest.mark.parametrize("size", [1, 2, 3, 5, 1 << 22])
def test_pieces_cut_at_newlines_give_the_lines(text: bytes, size: int) -> None:
    starts, parts = pieces(text, size)
    assert [line for part in parts for line in part.split(b"\n")] == text.split(b"\n")
    # each piece's first line number is one more than the lines before it
    assert starts == [1 + sum(p.count(b"\n") + 1 for p in parts[:i]) for i in range(len(parts))]
    # cut at the first newline a piece's size on: every piece but the last is that long at least
    assert all(len(p) >= size for p in parts[:-1])
    assert (len(parts) > 1) == (b"\n" in text[size:])


@pytest.mark.parametrize("piece_bytes", [64, 4096, 1 << 22])
def test_a_gzip_text_in_pieces_is_staged_line_by_line(monkeypatch: pytest.MonkeyPatch, rcl_lines: list[str],
                                                      piece_bytes: int) -> None:
    monkeypatch.setattr(source_module, "PIECE_BYTES", piece_bytes)
    source = read_source(SMALL.with_suffix(".rcl.gz"))
    con = duckdb.connect()
    stage_lines(con, source, "rcl_line", derived="length(line) as n")
    rows = con.execute("select line_no, line, n from rcl_line order by line_no").fetchall()
    expected = rcl_lines[:-1] if rcl_lines[-1] == "" else rcl_lines
    assert rows == [(i, line, len(line)) for i, line in enumerate(expected, start=1)]
    assert len(pieces(source.data, piece_bytes)[1]) > (1 if piece_bytes < 1 << 20 else 0)


def test_not_utf8_in_a_later_piece_names_its_line(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                  rcl_lines: list[str]) -> None:
    monkeypatch.setattr(source_module, "PIECE_BYTES", 256)
    text = "\n".join(rcl_lines[:400]).encode()
    at = text.index(b"\n", len(text) // 2) + 1  # the start of a line past the middle
    path = tmp_path / "m.rcl.gz"
    path.write_bytes(gzip.compress(text[:at] + b"\xff" + text[at:]))
    with pytest.raises(LogFormatError) as info:
        stage_lines(duckdb.connect(), read_source(path), "rcl_line")
    assert (info.value.line, info.value.reason) == (text.count(b"\n", 0, at) + 1, "not UTF-8 text (byte 0xff)")


def test_ingest_gives_back_the_thread_setting(tmp_path: Path, rcl_lines: list[str]) -> None:
    # the two files are parsed on half the threads each; the setting the user chose comes back, also after a failure
    bad = list(rcl_lines)
    bad.insert(100, "this is not a command log line")
    with pylogmine.open() as ws:
        ws.con.execute("set threads = 3")
        ws.ingest([SMALL.with_suffix(".rcg.gz"), SMALL.with_suffix(".rcl.gz")])
        assert ws.con.execute("select current_setting('threads')").fetchone()[0] == 3
        with pytest.raises(LogFormatError):
            ws.ingest([_write(tmp_path / "m.rcl", bad)])
        assert ws.con.execute("select current_setting('threads')").fetchone()[0] == 3
