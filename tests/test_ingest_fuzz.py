"""Mutated real logs: every mutation is either refused in one line naming the file (and the line where there is
one) with the database byte-unchanged, or loaded with rows that pass the invariants of a match."""

from __future__ import annotations

import gzip
import hashlib
import math
import re
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pylogmine
from pylogmine.ingest import LogFormatError
from conftest import ROBOCUP

SMALL = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"  # 343 shows, 5,646 command lines
HUGE = ["1e999", "-1e300", "1e300", "99999999999", "99999999999999999999999", "nan", "inf", "-5", "0", "12", "99",
        "0xFFFFFFFFFFFF", "()", "", "-0", "1.5"]
NUMBER = re.compile(r"(?<=[ (,])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?=[ ),\t])")


def _lines(suffix: str) -> list[str]:
    return gzip.decompress(SMALL.with_suffix(suffix).read_bytes()).decode().splitlines()


RCG, RCL = _lines(".rcg.gz"), _lines(".rcl.gz")
FIRST_SHOW = next(i for i, line in enumerate(RCG) if line.startswith("(show "))


OPS = ["drop", "duplicate", "swap", "truncate", "token", "number"]


@st.composite
def edits(draw: st.DrawFn, lines: list[str], first: int) -> list[tuple[str, int, int, int, str]]:
    """One to three edits of the lines from `first` on: (operation, line, cut or token choice, -, new token)."""
    return [(draw(st.sampled_from(OPS)), draw(st.integers(first, len(lines) - 3)), draw(st.integers(0, 10_000)),
             0, draw(st.sampled_from(HUGE))) for _ in range(draw(st.integers(1, 3)))]


def mutate(lines: list[str], changes: list[tuple[str, int, int, int, str]]) -> list[str]:
    """Apply the edits: drop, duplicate, swap with the next line, truncate, replace a token, or put a huge number in
    place of a number."""
    out = list(lines)
    for op, at, choice, _, token in changes:
        if op == "drop":
            del out[at]
        elif op == "duplicate":
            out.insert(at + 1, out[at])
        elif op == "swap":
            out[at], out[at + 1] = out[at + 1], out[at]
        elif op == "truncate":
            out[at] = out[at][: choice % max(1, len(out[at]))]
        else:
            pattern = NUMBER if op == "number" else re.compile(r"[^ ()\t]+")
            spans = [m.span() for m in pattern.finditer(out[at])]
            if spans:
                start, end = spans[choice % len(spans)]
                out[at] = out[at][:start] + token + out[at][end:]
    return out


def _check_invariants(con) -> None:
    """The rows of a loaded match: a clock that only goes forward, at most 11 players a side numbered 1-11, and
    finite numbers everywhere."""
    backwards = con.execute(
        "select count(*) from (select cycle, lag(cycle) over (order by line_no) as prev from env_state) where cycle < prev"
    ).fetchone()[0]
    repeats = con.execute("select count(*) from env_state where stopped > 0 and playmode = 'play_on' and "
                          "exists (select 1 from env_state e where e.cycle = env_state.cycle and e.stopped = 0)").fetchone()[0]
    players = con.execute(
        "select coalesce(max(n), 0), coalesce(min(lo), 1), coalesce(max(hi), 11) from (select count(*) as n, "
        "min(unum) as lo, max(unum) as hi from agent_state group by cycle, stopped, side)"
    ).fetchone()
    commands = con.execute(
        "select count(*) from (select cycle * 1048576 + stopped as k, lag(cycle * 1048576 + stopped) over "
        "(order by line_no, cmd_index) as prev from agent_action) where k < prev"
    ).fetchone()[0]
    unums = con.execute("select count(*) from agent_action where unum not between 1 and 11").fetchone()[0]
    assert (backwards, repeats, commands, unums) == (0, 0, 0, 0)
    assert players[0] <= 11 and players[1] >= 1 and players[2] <= 11
    for table in ("env_state", "agent_state", "agent_action", "player_type"):
        doubles = [n for n, t in con.execute(f"select column_name, data_type from duckdb_columns() "
                                             f"where table_name = '{table}' and database_name = current_database()").fetchall()
                   if t == "DOUBLE"]
        if doubles:
            bad = con.execute(f"select count(*) from {table} where not ({' and '.join(f'coalesce(isfinite({c}), true)' for c in doubles)})").fetchone()[0]
            assert bad == 0, table


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def base_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fuzz") / "base.duckdb"
    with pylogmine.open(path) as ws:
        ws.ingest([ROBOCUP / "real" / "20190314135110-CYRUS_0-vs-HELIOS2018_1.rcg.gz"])
    return path


def _refused_or_sound(base_db: Path, name: str, lines: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        db, path = Path(tmp) / "db.duckdb", Path(tmp) / name
        shutil.copy(base_db, db)
        path.write_text("\n".join(lines) + "\n")
        before = _digest(db)
        try:
            with pylogmine.open(db) as ws:
                (result,) = ws.ingest([path])
                for table in ("env_state", "agent_state", "agent_action", "player_type"):
                    ws.con.execute(f"create temp table {table} as select * from main.{table} where log_id = ?",
                                   [result.log_id])
                _check_invariants(ws.con)
        except LogFormatError as error:
            message = str(error)
            assert "\n" not in message and message.startswith(f"{path}:" if error.line is not None else f"{path}")
            assert math.isfinite(error.line or 0)
            assert _digest(db) == before


FUZZ = settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                          HealthCheck.too_slow])


@FUZZ
@given(changes=edits(RCG, FIRST_SHOW))
def test_mutated_show_lines(base_db: Path, changes: list[tuple[str, int, int, int, str]]) -> None:
    _refused_or_sound(base_db, "m.rcg", mutate(RCG, changes))


@FUZZ
@given(changes=edits(RCL, 0))
def test_mutated_command_lines(base_db: Path, changes: list[tuple[str, int, int, int, str]]) -> None:
    _refused_or_sound(base_db, "m.rcl", mutate(RCL, changes))
