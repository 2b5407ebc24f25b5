"""Every value of every show equals an independent reading of the raw lines (a plain Python tokenizer).

The adapter reads token positions in DuckDB after a full-line pattern check; this test reads the same file token by token, the
way librcsc's rcg2txt walks the s-expressions, and compares every player and ball value of every show.
"""

from __future__ import annotations

import gzip
from pathlib import Path

import duckdb
import pytest

import pylogmine
from conftest import FULL_MATCH, ROBOCUP

COUNTERS = ["kick", "dash", "turn", "catch", "move", "turn_neck", "change_view", "say", "tackle", "pointto",
            "attentionto", "change_focus"]


def _read_shows(path: Path) -> tuple[list[tuple], list[tuple]]:
    balls, players = [], []
    seen: dict[int, int] = {}
    for line in gzip.decompress(path.read_bytes()).decode().splitlines():
        if not line.startswith("(show "):
            continue
        tokens = line.replace("(", " ( ").replace(")", " ) ").split()
        cycle = int(tokens[2])
        stopped = seen.get(cycle, 0)
        seen[cycle] = stopped + 1
        # ( show CYCLE ( ( b ) x y vx vy ) ( ( l 1 ) ...
        balls.append((cycle, stopped, *map(float, tokens[7:11])))
        i = 12
        while tokens[i] == "(":
            side, unum = tokens[i + 2], int(tokens[i + 3])
            j = i + 5
            ptype, state = int(tokens[j]), int(tokens[j + 1], 16) if tokens[j + 1] != "0" else 0
            x, y, vx, vy, body, neck = map(float, tokens[j + 2 : j + 8])
            j += 8
            point = (None, None)
            if tokens[j] != "(":
                point = (float(tokens[j]), float(tokens[j + 1]))
                j += 2
            groups: dict[str, list[str]] = {}
            while tokens[j] == "(":
                end = tokens.index(")", j)
                groups[tokens[j + 1]] = tokens[j + 2 : end]
                j = end + 1
            view = groups["v"]
            focus = groups.get("fp", [None, None])
            stamina = groups["s"] + [None] * (4 - len(groups["s"]))
            attention = groups.get("f", [None, None])
            counts = [int(c) for c in groups["c"]] + [None] * (12 - len(groups["c"]))
            players.append((
                cycle, stopped, side, unum, ptype, state, x, y, vx, vy, body, neck, *point, view[0], float(view[1]),
                *[None if v is None else float(v) for v in focus], *[None if v is None else float(v) for v in stamina],
                attention[0], None if attention[1] is None else int(attention[1]), *counts,
            ))
            i = j + 1  # past the player's closing parenthesis
    return balls, players


# every rcg version: ULG6 and ULG5 full matches, the short ULG4 league game, and a real ULG5 excerpt whose
# players point (two more numbers after the neck, which shift every later token)
CASES = {
    "ULG6": FULL_MATCH.with_suffix(".rcg.gz"),
    "ULG5": ROBOCUP / "full" / "20261212192335-HELIOS_base_4-vs-Agent2D_4.rcg.gz",
    "ULG4": ROBOCUP / "league" / "20261213192826-Cyrus2DBase_0-vs-HELIOS_base_0.rcg.gz",
    "ULG5-pointing": ROBOCUP / "real" / "20190314135110-CYRUS_0-vs-HELIOS2018_1.rcg.gz",
}


@pytest.mark.parametrize("case", list(CASES))
def test_every_show_value_equals_an_independent_reader(full_match_db: Path, tmp_path: Path, case: str) -> None:
    rcg, version = CASES[case], case[:4]
    assert gzip.decompress(rcg.read_bytes())[:4].decode() == version
    balls, players = _read_shows(rcg)
    db = full_match_db
    if case != "ULG6":
        db = tmp_path / "one.duckdb"
        with pylogmine.open(db) as ws:
            ws.ingest([rcg])
    con = duckdb.connect(str(db), read_only=True)
    db_balls = con.execute("select cycle, stopped, ball_x, ball_y, ball_vx, ball_vy from env_state order by show_no").fetchall()
    assert db_balls == balls
    counters = ", ".join(f"count_{c}" for c in COUNTERS)
    db_players = con.execute(
        f"""
        select a.cycle, a.stopped, side, unum, player_type, state, x, y, vx, vy, body, neck, point_x, point_y,
               view_quality, view_width, focus_dist, focus_dir, stamina, effort, recovery, capacity,
               attention_side, attention_unum, {counters}
        from agent_state as a join env_state as e using (log_id, cycle, stopped)
        order by e.show_no, side, unum
        """
    ).fetchall()
    assert len(db_players) == len(players) >= len(balls) * 11
    assert db_players == players  # the server writes l 1..11 then r 1..11 in every show
    # the optional parts occur, so their token shifts are exercised
    assert any(p[22] is not None for p in players)                       # attention (f side unum)
    assert any(p[12] is not None for p in players) == (case == "ULG5-pointing")
    con.close()
