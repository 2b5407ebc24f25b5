"""Ingest of real logs: every value as the server wrote it, the counts of MANIFEST.md, one transaction."""

from __future__ import annotations

import gzip
import shutil
import subprocess
from pathlib import Path

import duckdb
import pytest

import pylogmine
from conftest import FULL_MATCH, ROBOCUP

# (stem, folder, rcg version, show lines, last cycle, score, rcl lines, protocol l, protocol r), from MANIFEST.md
MANIFEST = [
    ("20261212192240-HELIOS_base_2-vs-HeliosB_1", "full", 6, 6569, 6000, (2, 1), 160649, 18, 18),
    ("20261212192335-HELIOS_base_4-vs-Agent2D_4", "full", 5, 6909, 6000, (4, 4), 168827, 18, 18),
    ("20261213185556-WrightEagle_0-vs-HELIOS_base_21", "league", 6, 7349, 6000, (0, 21), 179580, 15.1, 18),
    ("20261213185730-HELIOS_base_0-vs-Cyrus2DBase_5", "league", 5, 7059, 6000, (0, 5), 172455, 18, 18),
    ("20261213190308-Pyrus2D_0-vs-HELIOS_base_17", "league", 6, 7239, 6000, (0, 17), 183821, 18, 18),
    ("20261213192826-Cyrus2DBase_0-vs-HELIOS_base_0", "league", 4, 1149, 1000, (0, 0), 30465, 18, 18),
]


@pytest.fixture(scope="module")
def full(full_match_db: Path) -> duckdb.DuckDBPyConnection:
    con = duckdb.connect(str(full_match_db), read_only=True)
    yield con
    con.close()


@pytest.mark.parametrize("stem,folder,version,shows,last,score,rcl_lines,prot_l,prot_r", MANIFEST)
def test_manifest_counts(stem, folder, version, shows, last, score, rcl_lines, prot_l, prot_r) -> None:
    base = ROBOCUP / folder / stem
    with pylogmine.open() as ws:
        (result,) = ws.ingest([base.with_suffix(".rcg.gz"), base.with_suffix(".rcl.gz")])
        row = ws.con.execute(
            "select rcg_version, show_count, last_cycle, score_l, score_r, rcl_line_count, protocol_l, protocol_r,"
            " (select count(*) from env_state), (select max(cycle) from env_state) from log"
        ).fetchone()
    assert result.status == "loaded" and result.missing == []
    assert row == (version, shows, last, *score, rcl_lines, prot_l, prot_r, shows, last)


def test_first_show_values_as_written(full: duckdb.DuckDBPyConnection) -> None:
    # (show 1 ((b) 0 0 0 0) ((l 1) 0 0x9 -49.2598 0.0215 -0.1039 0.0086 173.158 90 (v h 180) (fp 0 0)
    #  (s 8000 1 1 130555) (c 0 1 99 0 1 101 1 1 0 0 1 0)) ((l 2) 5 0x1 -25 -5 0 0 24.334 -1 (v h 180) (fp 0 0)
    #  (s 8000 0.906116 1 130600) (f l 1) (c 0 0 80 0 1 81 1 0 0 0 1 0)) ...
    rows = full.execute(
        """
        select unum, team, player_type, state, x, y, vx, vy, body, neck, view_quality, view_width, focus_dist,
               focus_dir, stamina, effort, recovery, capacity, attention_side, attention_unum,
               [count_kick, count_dash, count_turn, count_catch, count_move, count_turn_neck, count_change_view,
                count_say, count_tackle, count_pointto, count_attentionto, count_change_focus],
               is_alive, is_goalie, is_kick
        from agent_state where cycle = 1 and stopped = 0 and side = 'l' and unum in (1, 2) order by unum
        """
    ).fetchall()
    assert rows[0] == (1, "HELIOS_base", 0, 9, -49.2598, 0.0215, -0.1039, 0.0086, 173.158, 90.0, "h", 180.0, 0.0,
                       0.0, 8000.0, 1.0, 1.0, 130555.0, None, None, [0, 1, 99, 0, 1, 101, 1, 1, 0, 0, 1, 0],
                       True, True, False)
    assert rows[1] == (2, "HELIOS_base", 5, 1, -25.0, -5.0, 0.0, 0.0, 24.334, -1.0, "h", 180.0, 0.0, 0.0,
                       8000.0, 0.906116, 1.0, 130600.0, "l", 1, [0, 0, 80, 0, 1, 81, 1, 0, 0, 0, 1, 0],
                       True, False, False)
    ball = full.execute("select ball_x, ball_y, ball_vx, ball_vy, playmode from env_state where cycle = 34").fetchone()
    assert ball == (-1.8137, -0.8131, -1.7048, -0.7643, "play_on")


def test_stoppage_repeats_match_the_rcl(full: duckdb.DuckDBPyConnection) -> None:
    # 31 shows at cycle 1133 (foul_charge_l), stopped 0..30; the rcl logs commands at 1133,0 .. 1133,30
    shows = full.execute("select list(stopped order by stopped) from env_state where cycle = 1133").fetchone()[0]
    assert shows == list(range(31))
    rcl = full.execute(
        "select min(stopped), max(stopped) from agent_action where cycle = 1133 and sender = 'player'"
    ).fetchone()
    assert rcl == (0, 30)
    referee = full.execute("select stopped, event from referee_event where cycle = 1133 order by line_no").fetchall()
    assert referee == [(0, "foul_charge_l"), (31, "free_kick_r")]
    assert full.execute("select playmode from env_state where cycle = 1133 and stopped = 1").fetchone() == ("foul_charge_l",)


def test_commands_of_a_line(full: duckdb.DuckDBPyConnection) -> None:
    # line 2796: 47,0	Recv HeliosB_11: (tackle 18 on)(turn_neck 23)(attentionto our 6)(done)(say "BH1N4KVGDK")
    rows = full.execute(
        "select cmd_index, cycle, stopped, sender, team, side, unum, action, p1, p2, arg, raw "
        "from agent_action where line_no = 2796 order by cmd_index"
    ).fetchall()
    assert rows == [
        (0, 47, 0, "player", "HeliosB", "r", 11, "tackle", 18.0, None, "on", "(tackle 18 on)"),
        (1, 47, 0, "player", "HeliosB", "r", 11, "turn_neck", 23.0, None, None, "(turn_neck 23)"),
        (2, 47, 0, "player", "HeliosB", "r", 11, "attentionto", None, None, "our 6", "(attentionto our 6)"),
        (3, 47, 0, "player", "HeliosB", "r", 11, "done", None, None, None, "(done)"),
        (4, 47, 0, "player", "HeliosB", "r", 11, "say", None, None, "BH1N4KVGDK", '(say "BH1N4KVGDK")'),
    ]
    # say text with a parenthesis inside the quotes (line 1993), coach freeform with nested parentheses (9001)
    assert full.execute("select arg from agent_action where line_no = 1993 and action = 'say'").fetchone() == ("RZWi.fvnv)",)
    coach = full.execute("select sender, team, side, unum, action, arg from agent_action where line_no = 9001").fetchone()
    assert coach == ("coach", "HELIOS_base", "l", None, "say", '(freeform "(pt ----R---J--)")')
    init = full.execute("select arg from agent_action where line_no = 1").fetchone()
    assert init == ("HELIOS_base (version 18) (goalie)",)


def test_how_commands_are_cut(tmp_path: Path) -> None:
    # each way a line can hold its commands takes its own path: a plain split, the pattern (spaces between
    # commands, a trailing space, quotes), the Python scanner (nesting deeper than the pattern's three levels)
    rcl = tmp_path / "20260101000000-my_team_1-vs-other_team_0.rcl"
    rcl.write_text(
        "0,0\tRecv my_team_1: (init my_team (version 18))\n"
        "1,0\tRecv my_team_1: (dash 100 30)(turn_neck 10)(done)\n"
        "1,0\tRecv my_team_2: (dash 50) (turn 30)\n"
        "1,0\tRecv other_team_3: (kick 80 -20)(done) \n"
        '1,0\tRecv my_team_Coach: (say (freeform "(a (b (c (d (e)))))")) (done)\n'
        "1,0\tRecv my_team_3: (turn  45)(change_view wide )(attentionto our 5)\n"
        '1,0\tRecv my_team_4: (say "a b" )\n'
        "2,0\t(referee kick_off_l)\n"
    )
    with pylogmine.open() as ws:
        ws.ingest([rcl])
        rows = ws.con.execute(
            "select line_no, cmd_index, sender, team, side, unum, action, p1, p2, arg, raw "
            "from agent_action order by line_no, cmd_index"
        ).fetchall()
        referee = ws.con.execute("select line_no, cycle, event, playmode from referee_event").fetchall()
    assert rows == [
        (1, 0, "player", "my_team", "l", 1, "init", None, None, "my_team (version 18)", "(init my_team (version 18))"),
        (2, 0, "player", "my_team", "l", 1, "dash", 100.0, 30.0, None, "(dash 100 30)"),
        (2, 1, "player", "my_team", "l", 1, "turn_neck", 10.0, None, None, "(turn_neck 10)"),
        (2, 2, "player", "my_team", "l", 1, "done", None, None, None, "(done)"),
        (3, 0, "player", "my_team", "l", 2, "dash", 50.0, None, None, "(dash 50)"),
        (3, 1, "player", "my_team", "l", 2, "turn", 30.0, None, None, "(turn 30)"),
        (4, 0, "player", "other_team", "r", 3, "kick", 80.0, -20.0, None, "(kick 80 -20)"),
        (4, 1, "player", "other_team", "r", 3, "done", None, None, None, "(done)"),
        (5, 0, "coach", "my_team", "l", None, "say", None, None, '(freeform "(a (b (c (d (e)))))")',
         '(say (freeform "(a (b (c (d (e)))))"))'),
        (5, 1, "coach", "my_team", "l", None, "done", None, None, None, "(done)"),
        # extra spaces inside a command: the words are trimmed (the plain split would leave empty words)
        (6, 0, "player", "my_team", "l", 3, "turn", 45.0, None, None, "(turn  45)"),
        (6, 1, "player", "my_team", "l", 3, "change_view", None, None, "wide", "(change_view wide )"),
        (6, 2, "player", "my_team", "l", 3, "attentionto", None, None, "our 5", "(attentionto our 5)"),
        (7, 0, "player", "my_team", "l", 4, "say", None, None, "a b", '(say "a b" )'),
    ]
    assert referee == [(8, 2, "kick_off_l", "kick_off_l")]


def test_every_rcl_command_is_loaded(full: duckdb.DuckDBPyConnection) -> None:
    text = gzip.decompress(FULL_MATCH.with_suffix(".rcl.gz").read_bytes()).decode()
    lines = text.splitlines()
    recv = [line for line in lines if "\tRecv " in line]
    # every '(' at depth 0 outside quotes starts a command: count them independently of the SQL
    expected = 0
    for line in recv:
        body = line.split(": ", 1)[1]
        depth, quoted = 0, False
        for ch in body:
            if quoted:
                quoted = ch != '"'
            elif ch == '"':
                quoted = True
            elif ch == "(":
                expected += depth == 0
                depth += 1
            elif ch == ")":
                depth -= 1
    assert full.execute("select count(*) from agent_action").fetchone()[0] == expected
    assert full.execute("select count(*) from referee_event").fetchone()[0] == sum("\t(referee " in x for x in lines)


def test_executed_kicks_join_their_show(full: duckdb.DuckDBPyConnection) -> None:
    rows = full.execute(
        """
        with kicks as (
            select e.*, s.is_kick or s.is_kick_fault as flagged,
                   (e.exec_cycle = e.cycle + 1 and e.exec_stopped = 0)
                   or (e.exec_cycle = e.cycle and e.exec_stopped = e.stopped + 1) as next_show
            from executed_action as e
            join agent_state as s on s.log_id = e.log_id and s.cycle = e.exec_cycle and s.stopped = e.exec_stopped
                and s.side = e.side and s.unum = e.unum
            where e.action = 'kick' and e.executed
        )
        select count(*), count(*) filter (where next_show), count(*) filter (where next_show and flagged),
               list(cycle) filter (where not next_show)
        from kicks
        """
    ).fetchone()
    total, next_show, flagged, late = rows
    assert total > 1000
    # KICK (or KICK_FAULT, a miss) is set on the next show, where the counter rose
    assert flagged == next_show
    # the server writes no show at cycle 3000 (half time): a kick at 2999 shows its counter only at 3001
    assert late == [2999]


def test_partial_and_unpaired_logs(shared_data: Path) -> None:
    real = shared_data / "robocup" / "real"
    with pylogmine.open() as ws:
        results = ws.ingest(sorted(real.iterdir()))
        by_stem = {r.stem: r for r in results}
        assert by_stem["20180504161434-MT2018_2-vs-YuShan2018_0"].missing == ["rcg"]
        assert by_stem["20190314135110-CYRUS_0-vs-HELIOS2018_1"].missing == ["rcl"]
        assert by_stem["20200428141309-HELIOS_base_2-vs-null"].missing == []
        logs = ws.sql("select stem, team_l, team_r, rcl_line_count, show_count, last_cycle, protocol_l, protocol_r from log order by stem")
        mt = logs.iloc[0]
        assert (mt.team_l, mt.team_r, mt.rcl_line_count, mt.last_cycle, mt.protocol_l) == ("MT2018", "YuShan2018", 152513, 6000, 14)
        cyrus = logs.iloc[1]
        assert (cyrus.show_count, cyrus.last_cycle, cyrus.team_l, cyrus.team_r) == (540, 485, "CYRUS", "HELIOS2018")
        null = logs.iloc[2]
        assert (null.show_count, null.rcl_line_count, null.last_cycle, null.protocol_l) == (343, 5646, 277, 14)
        # the right team never connected: parked at (3 * unum, -37) with STATE 0
        parked = ws.sql("select unum, x, y, state from agent_state where log_id = (select log_id from log where stem like '%null') "
                        "and side = 'r' and cycle = 100 order by unum")
        assert list(parked.x) == [3.0 * u for u in range(1, 12)] and set(parked.y) == {-37.0} and set(parked.state) == {0}
        # pointing target in the excerpt (show 100, l 1: ... -18.266 -50 15.9999 0.0843 (v h 120) ...)
        point = ws.sql("select point_x, point_y, view_width, capacity from agent_state where cycle = 100 and side = 'l' "
                       "and unum = 1 and log_id = (select log_id from log where stem like '%CYRUS%')")
        assert tuple(point.iloc[0]) == (15.9999, 0.0843, 120.0, 130600.0)


def test_ulg4_has_no_capacity_and_eleven_counters() -> None:
    base = ROBOCUP / "league" / "20261213192826-Cyrus2DBase_0-vs-HELIOS_base_0"
    with pylogmine.open() as ws:
        ws.ingest([base.with_suffix(".rcg.gz")])
        row = ws.con.execute(
            "select count(*) filter (where capacity is not null), count(*) filter (where count_change_focus is not null),"
            " count(*) filter (where focus_dist is not null) from agent_state"
        ).fetchone()
        # (show 100 ... ((l 1) 0 0x9 -49.4749 2.1391 -0 0 89.22 -90 (v h 180) (s 8000 1 1) (f l 11) (c 0 6 190 0 1 197 3 1 0 0 100))
        l1 = ws.con.execute(
            "select x, y, vx, body, neck, stamina, attention_unum, count_turn, count_attentionto from agent_state "
            "where cycle = 100 and side = 'l' and unum = 1"
        ).fetchone()
    assert row == (0, 0, 0)
    assert l1 == (-49.4749, 2.1391, 0.0, 89.22, -90.0, 8000.0, 11, 190, 100)


def test_same_match_twice_changes_nothing_and_replace_reloads(tmp_path: Path) -> None:
    base = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"
    files = [base.with_suffix(".rcg.gz"), base.with_suffix(".rcl.gz")]
    db = tmp_path / "twice.duckdb"
    with pylogmine.open(db) as ws:
        first = ws.ingest(files)[0]
        counts = ws.con.execute("select (select count(*) from agent_state), (select count(*) from agent_action)").fetchone()
        again = ws.ingest(files)[0]
        assert (first.status, again.status) == ("loaded", "already loaded")
        assert ws.con.execute("select (select count(*) from agent_state), (select count(*) from agent_action)").fetchone() == counts
        replaced = ws.ingest(files, replace=True)[0]
        assert replaced.status == "replaced" and replaced.log_id == first.log_id
        assert ws.con.execute("select (select count(*) from agent_state), (select count(*) from agent_action), "
                              "(select count(*) from log)").fetchone() == (*counts, 1)
    # plain files give the same match (the id hashes the decompressed text)
    for f in files:
        (tmp_path / f.name[:-3]).write_bytes(gzip.decompress(f.read_bytes()))
    with pylogmine.open(db) as ws:
        plain = ws.ingest([tmp_path / files[0].name[:-3], tmp_path / files[1].name[:-3]])[0]
        assert plain.log_id == first.log_id and plain.status == "already loaded"


def test_plain_gzip_and_glob_named_files_give_the_same_rows(tmp_path: Path) -> None:
    # DuckDB reads a plain file itself, a gzip file's text comes as bytes, and a name that read_text would take for
    # a glob pattern goes the bytes way too: the three must load the same rows
    base = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"
    gz = [base.with_suffix(".rcg.gz"), base.with_suffix(".rcl.gz")]
    plain = [tmp_path / f.name[:-3] for f in gz]
    globbed = [tmp_path / f.name[:-3].replace("-vs-", "-vs[1]-") for f in gz]
    for source, a, b in zip(gz, plain, globbed):
        a.write_bytes(gzip.decompress(source.read_bytes()))
        b.write_bytes(a.read_bytes())
        (tmp_path / b.name.replace("[1]", "1")).write_text("what the pattern would read\n")
    tables = ["env_state", "agent_state", "agent_action", "referee_event", "team_event", "player_type"]
    loaded = []
    for files in (gz, plain, globbed):
        with pylogmine.open() as ws:
            ws.ingest(files)
            loaded.append({t: ws.con.execute(f"select * exclude (log_id) from {t} order by all").fetchall() for t in tables})
    assert all(len(loaded[0][t]) > 0 for t in tables if t != "referee_event")
    assert loaded[0] == loaded[1] == loaded[2]


def test_jsonl_round_trip_gives_identical_rows(tmp_path: Path) -> None:
    from pylogmine.ingest.jsonl import export_jsonl
    from pylogmine.ingest.load import match_id
    from pylogmine.ingest.source import read_source

    base = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"
    original = tmp_path / "original.duckdb"
    with pylogmine.open(original) as ws:
        (result,) = ws.ingest([base.with_suffix(".rcg.gz"), base.with_suffix(".rcl.gz")])
        export_jsonl(ws.con, result.log_id, tmp_path / "match.jsonl.gz")
    with pylogmine.open(tmp_path / "copy.duckdb") as ws:
        (copy,) = ws.ingest([tmp_path / "match.jsonl.gz"])
        # the id is the hash of the JSONL text, not the LogId the file carries (that of the rcg+rcl it came from)
        assert copy.log_id == match_id({"jsonl": read_source(tmp_path / "match.jsonl.gz")}) != result.log_id
        ws.con.execute(f"attach '{original}' as o (read_only)")
        for table in ["player_type", "env_state", "agent_state", "agent_action", "referee_event", "team_event"]:
            n = ws.con.execute(f"select count(*) from o.{table}").fetchone()[0]
            assert n > 0 or table == "player_type"
            diff = ws.con.execute(
                f"select (select count(*) from (select * exclude (log_id) from o.{table} except all "
                f"select * exclude (log_id) from {table})),"
                f" (select count(*) from (select * exclude (log_id) from {table} except all "
                f"select * exclude (log_id) from o.{table}))"
            ).fetchone()
            assert diff == (0, 0), table
        same = ws.con.execute(
            "select count(*) from log as a, o.log as b where a.team_l = b.team_l and a.rcg_version = b.rcg_version and "
            "a.score_l = b.score_l and a.show_count = b.show_count and a.server_param = b.server_param and "
            "a.protocol_l = b.protocol_l and a.last_cycle = b.last_cycle and a.jsonl_file is not null"
        ).fetchone()[0]
        assert same == 1


def test_duckdb_cli_opens_the_file(full_match_db: Path, tmp_path: Path) -> None:
    cli = shutil.which("duckdb")
    assert cli, "the duckdb CLI (pip package duckdb-cli) is a test dependency"
    copy = tmp_path / "copy.duckdb"
    shutil.copy(full_match_db, copy)
    out = subprocess.run(
        [cli, str(copy), "-csv", "-c",
         "select count(*) from env_state; select count(*) from executed_action where executed and action = 'kick'"],
        capture_output=True, text=True, timeout=120,
    )
    assert out.returncode == 0, out.stderr
    numbers = [line for line in out.stdout.split() if line.isdigit()]
    assert numbers[0] == "6569" and int(numbers[1]) > 1000


def test_newer_schema_is_refused_and_old_is_migrated(tmp_path: Path) -> None:
    from pylogmine import db

    path = tmp_path / "old.duckdb"
    con = duckdb.connect(str(path))
    con.execute("create table schema_version (version integer primary key, name varchar not null, "
                "applied_at timestamp not null default current_timestamp, sqlglot_version varchar not null)")
    first = db.migrations()[0]
    con.execute(first.path.read_text())
    con.execute("insert into schema_version (version, name, sqlglot_version) values (1, 'schema', 'x')")
    con.close()
    with pylogmine.open(path) as ws:
        assert ws.con.execute("select max(version) from schema_version").fetchone()[0] == len(db.migrations())
        ws.con.execute("insert into schema_version (version, name, sqlglot_version) values (999, 'future', 'x')")
    with pytest.raises(db.SchemaError, match="newer than this pylogmine"):
        pylogmine.open(path)
