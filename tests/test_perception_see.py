"""see_event: the visual messages the server sent each player, against schedules computed by hand from the logs.

The server's rule (rcssserver Player::change_view / synch_see, VisualSenderPlayerV1::sendVisual): a per-player
counter starts at 0 at the player's connection, goes up by one per call and sends a visual (restarting at 0) when it
reaches the interval. synch_see: one call per step, interval 1 / 2 / 3 for narrow / normal / wide. The asynchronous
sensor: one call per 37.5 ms tick (3, 2, 3 ticks in server steps 1, 2, 0 mod 3), interval 2 / 4 / 8, halved in low
quality. Counting starts at the step after the init; a change_view counts from the next step. The HELIOS agents in
these logs confirm the schedule: they send (turn 180) or change_view in exactly the steps a visual arrived.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import duckdb
import pytest

import pylogmine
from pylogmine.build import build
from pylogmine.domain import load_domain

SYNCH = {"narrow": 1, "normal": 2, "wide": 3}


def sends(con: duckdb.DuckDBPyConnection, side: str, unum: int, lo: tuple[int, int], hi: tuple[int, int]):
    return con.execute(
        "select cycle, stopped, visuals from see_event where side = ? and unum = ? "
        "and (cycle, stopped) between (?, ?) and (?, ?) order by step_no",
        [side, unum, *lo, *hi],
    ).fetchall()


def test_goalie_before_kick_off(features_con: duckdb.DuckDBPyConnection) -> None:
    """(l 1): init at (0, 20), so the counter runs from step 21: normal (2) sends at (0, 22); its change_view wide
    at (0, 22) makes it 3 from step 23: (0, 25), (0, 28) ... (0, 121), the last step before kick-off (the rcl's last
    cycle-0 line); show (1, 0) is step 122 (count 1), (2, 0) count 2, (3, 0) sends (the rcg's width stays 180).
    The agent's (turn 180) lines at (0, 28), (0, 31), ... are its answers to those visuals."""
    expected = [(0, 22, 1)] + [(0, s, 1) for s in range(25, 122, 3)] + [(3, 0, 1), (6, 0, 1)]
    assert sends(features_con, "l", 1, (0, 0), (6, 0)) == expected


def test_a_player_that_narrows_its_view(features_con: duckdb.DuckDBPyConnection) -> None:
    """(l 2): init at (0, 40): normal sends at (0, 42); change_view wide at (0, 42): every 3rd step from 43, so
    (0, 45) ... (0, 120); step 121 count 1, (1, 0) count 2, (2, 0) sends. change_view normal at (2, 0) (rcg width 120
    from show 3): (3, 0) count 1, (4, 0) sends, then every 2nd cycle to (16, 0); change_view narrow at (16, 0)
    (rcg 60 from show 17): a visual at every show from (17, 0)."""
    expected = ([(0, 42, 1)] + [(0, s, 1) for s in range(45, 121, 3)] + [(2, 0, 1)]
                + [(c, 0, 1) for c in range(4, 17, 2)] + [(c, 0, 1) for c in range(17, 21)])
    assert sends(features_con, "l", 2, (0, 0), (20, 0)) == expected


def test_a_player_switching_view_every_few_cycles(features_con: duckdb.DuckDBPyConnection) -> None:
    """(r 10), cycles 5690-5725, the most view changes of the match: rcg widths 60 at 5690-5691, 120 at 5692-5693,
    60 at 5694-5697, 120 at 5698-5699, 60 5700-5701, 120 5702-5703, 60 5704-5706, 120 5707-5708, 60 5709-5712,
    120 5713-5714, 60 5715-5717, 120 5718-5719, 60 5720-5722, 120 5723-5724, 60 5725. Narrow (1) sends at every show
    and leaves the counter at 0; each two-show normal stretch counts 1 then sends at its second show."""
    narrow = [5690, 5691, *range(5694, 5698), 5700, 5701, *range(5704, 5707), *range(5709, 5713), *range(5715, 5718),
              *range(5720, 5723), 5725]
    normal_second = [5693, 5699, 5703, 5708, 5714, 5719, 5724]
    expected = [(c, 0, 1) for c in sorted(narrow + normal_second)]
    assert sends(features_con, "r", 10, (5690, 0), (5725, 0)) == expected


def simulate(con: duckdb.DuckDBPyConnection) -> set[tuple]:
    """A brute-force reference: walk every step of every player, counting as the server does (synch_see mode,
    one call per step). Steps: the shows, the steps the rcl logs commands at and the before-kick-off stoppage
    steps; widths from the rcg, or from the last change_view before the step where there is no show."""
    last_pre = con.execute("select max(stopped) from agent_action where cycle = 0").fetchone()[0]
    witnessed = con.execute("select cycle, stopped from env_state union select cycle, stopped from agent_action"
                            ).fetchall()
    # the rcg writes no show for the half-time break (3000, 0..49) but the rcl logs its steps
    steps = sorted({(0, s) for s in range(1, last_pre + 1)} | {s for s in witnessed if s > (0, 0)})
    index = {s: i for i, s in enumerate(steps)}
    width = {(side, unum, c, s): w for side, unum, c, s, w in con.execute(
        "select side, unum, cycle, stopped, view_width from agent_state").fetchall()}
    name = {60.0: "narrow", 120.0: "normal", 180.0: "wide"}
    out = set()
    for side, unum in con.execute("select distinct side, unum from agent_state order by all").fetchall():
        commands = con.execute(
            "select cycle, stopped, action, arg from agent_action where side = ? and unum = ? "
            "and action in ('init', 'change_view') order by line_no, cmd_index", [side, unum]).fetchall()
        init = next((c, s) for c, s, a, _ in commands if a == "init")
        asked = {}
        for c, s, a, arg in commands:
            if a == "change_view":
                asked[index[(c, s)] + 1] = arg.split()[0]
        mode, counter = "normal", 0
        for i in range(index[init] + 1, len(steps)):
            mode = asked.get(i, mode)
            shown = width.get((side, unum, *steps[i]))
            current = name[shown] if shown is not None else mode
            counter += 1
            if counter >= SYNCH[current]:
                counter = 0
                out.add((side, unum, *steps[i]))
    return out


def test_every_visual_of_the_match_matches_the_reference(features_con: duckdb.DuckDBPyConnection) -> None:
    got = set(features_con.execute("select side, unum, cycle, stopped from see_event").fetchall())
    expected = simulate(features_con)
    assert got == expected
    assert len(got) > 80_000  # 22 players, ~1 visual per 1.6 steps
    assert features_con.execute("select count(*) from see_event where visuals <> 1 or sensor <> 'synch'").fetchone() \
        == (0,)


@pytest.fixture(scope="module")
def async_con(full_match_db: Path, tmp_path_factory: pytest.TempPathFactory):
    """A copy of the match whose right team is made a protocol-15 team that never asked for synch_see: the
    asynchronous 37.5 ms sensor then applies to it."""
    path = tmp_path_factory.mktemp("async") / "async.duckdb"
    shutil.copy(full_match_db, path)
    con = duckdb.connect(str(path))
    con.execute("update log set protocol_r = 15")
    # see_event as a plain view over the edited log (the stored table keeps the rows built before the edit)
    build(con, load_domain(), ["see_event"], plain=True)
    yield con
    con.close()


def test_the_asynchronous_sensor_on_a_real_view_trace(async_con: duckdb.DuckDBPyConnection) -> None:
    """(r 10): init at (0, 71), counting from step 72; ticks per step by (step - 1) % 3 -> 3, 2, 3: step 72 has 3,
    73 has 3, 74 has 2, 75 3, 76 3, 77 2, ... Normal (4): step 72 counts 1, 2, 3; step 73: 4 sends, then 1, 2.
    change_view wide at (0, 73): 8 from step 74: 74 -> 3, 4; 75 -> 5, 6, 7; 76 -> 8 sends, 1, 2; so every third
    step from 76 to 121 (121: sends, then 1, 2). change_view normal at (0, 121) (the rcg's 120 at show 1): step 122
    = show (1, 0), 2 ticks: 3, 4 sends; (2, 0) 3 ticks: 1, 2, 3; (3, 0) 3 ticks: 4 sends, 1, 2; (4, 0) 2 ticks:
    3, 4 sends; (5, 0) 3 ticks: 1, 2, 3; (6, 0): 4 sends, 1, 2."""
    expected = ([(0, 73, 1)] + [(0, s, 1) for s in range(76, 122, 3)]
                + [(1, 0, 1), (3, 0, 1), (4, 0, 1), (6, 0, 1)])
    assert sends(async_con, "r", 10, (0, 0), (6, 0)) == expected
    modes = async_con.execute(
        "select sensor, count(*) from see_event where cycle > 0 group by sensor order by sensor").fetchall()
    assert [m for m, _ in modes] == ["async", "synch"]


def test_narrow_asynchronous_view_can_send_twice_in_a_step(async_con: duckdb.DuckDBPyConnection) -> None:
    """(r 10) at 5694-5697 is narrow (interval 2): 8 ticks per 3 steps give 4 visuals, two in each 3-tick step."""
    rows = async_con.execute(
        "select step_no, visuals from see_event where side = 'r' and unum = 10 and cycle between 5694 and 5697 "
        "order by step_no").fetchall()
    ticks = {0: 3, 1: 2, 2: 3}
    for step, visuals in rows:
        assert visuals in (1, 2)
        if ticks[(step - 1) % 3] == 2:
            assert visuals == 1
    assert len(rows) == 4 and any(v == 2 for _, v in rows)  # narrow: a visual every step, two in some


def test_a_command_log_alone_gives_the_view_width(shared_data: Path, tmp_path: Path) -> None:
    """The HIT-SZ rcl without its rcg (protocol 14): (HELIOS_base 2) logs init and (synch_see) at (0, 471), so it is
    in synch_see mode from step 472: normal sends at 473; its change_view wide at (0, 473): 476, 479 ... 635 (the
    agent's (move) at 476 and (turn 180) at 479 answer them); kick-off after (0, 637): 636 -> 1, 637 -> 2, (1, 0)
    sends; change_view normal at (1, 0): (3, 0), (5, 0) ... (17, 0); narrow at (17, 0): every step from (18, 0);
    normal at (31, 0): (32, 0) counts 1, (33, 0) sends; narrow at (33, 0): (34, 0) on."""
    stem = shared_data / "robocup" / "real" / "20200428141309-HELIOS_base_2-vs-null"
    with pylogmine.open(tmp_path / "rcl.duckdb") as ws:
        ws.ingest([stem.with_suffix(".rcl.gz")])
        ws.build_views(["see_event"])
        expected = ([(0, 473, 1)] + [(0, s, 1) for s in range(476, 636, 3)] + [(1, 0, 1)]
                    + [(c, 0, 1) for c in range(3, 18, 2)] + [(c, 0, 1) for c in range(18, 32)] + [(33, 0, 1)]
                    + [(c, 0, 1) for c in range(34, 40)])
        assert sends(ws.con, "l", 2, (0, 0), (39, 0)) == expected


def test_low_quality_asked_right_after_the_init_is_refused_in_synch_mode(full_match_db: Path, tmp_path: Path) -> None:
    """(l 2) asks for (change_view narrow low) on its init's line, right after the (init ...): in synch_see mode
    (protocol 18, from the init) the server refuses it, so nothing changes; a protocol-15 client (the asynchronous
    sensor) gets it: interval 2 // 2 = 1 tick from step 41, so 2 visuals at (0, 41) (2 ticks) and 3 at (0, 42)
    (3 ticks) where normal high would send 1, at (0, 42). Its change_view wide at (0, 42) then applies from 43."""
    path = tmp_path / "low.duckdb"
    shutil.copy(full_match_db, path)
    con = duckdb.connect(str(path))
    build(con, load_domain(), ["see_event"], plain=True)
    synch_before = sends(con, "l", 2, (0, 0), (10, 0))
    con.execute("update log set protocol_l = 15")
    async_before = sends(con, "l", 2, (0, 0), (0, 42))
    con.execute("""insert into agent_action by name
        select * replace (1 as cmd_index, 'change_view' as action, 'narrow low' as arg,
                          '(change_view narrow low)' as raw)
        from agent_action where side = 'l' and unum = 2 and action = 'init'""")
    assert async_before == [(0, 42, 1)]
    assert sends(con, "l", 2, (0, 0), (0, 42)) == [(0, 41, 2), (0, 42, 3)]
    con.execute("update log set protocol_l = 18")
    assert sends(con, "l", 2, (0, 0), (10, 0)) == synch_before
    con.close()
