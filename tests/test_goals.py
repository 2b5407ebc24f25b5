"""Fast-forward goal labels (sql/goals): checked on every full match, and one league match with an own goal,
a goal scored by a tackle and a failed (punched) goalie catch, against the log itself.

The expected values come from the raw tables or from the raw lines (cycle numbers looked up with zcat/grep and
quoted next to each case), never from the goal views, so a wrong look-ahead fails here.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import pytest

import pylogmine
from pylogmine.domain import KICK_GOAL_COLUMNS, TACKLE_GOAL_COLUMNS, DomainError, load_domain

from conftest import FULL_MATCH, ROBOCUP

GOAL_VIEWS = ["touch_attempt", "ball_touch", "touch_lookahead", "kick_outcome", "tackle_outcome", "team_summary"]
FULL_DIR = ROBOCUP / "full"
FIRST_STEM = FULL_MATCH.name
# 21 goal_r playmode lines: 19 kicks, the left goalie's own goal (kick at 1276) and a tackle (right 8 at 3446); the left
# goalie's catch at 5211 fails its random draw (state 0x39, catch counter up: a punch); its kick-off kick is logged at
# 0,123 and shows in the first show of the rcg, (1, 0).
LEAGUE_STEM = "20261213185556-WrightEagle_0-vs-HELIOS_base_21"
LEAGUE_DIR = ROBOCUP / "league"


def _stems(folder: Path) -> list[str]:
    return sorted({p.name.split(".rc")[0] for p in folder.glob("*.rc[gl]*")})


#: every match the module checks: the full matches and the league match above
MATCHES = {**{stem: FULL_DIR for stem in _stems(FULL_DIR)}, LEAGUE_STEM: LEAGUE_DIR}
STEMS = sorted(MATCHES)


@pytest.fixture(scope="module")
def goals_db(full_match_db: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """full_match_db copied, with every other full match and the league match ingested and the goal views (re)built."""
    path = tmp_path_factory.mktemp("goals") / "full_matches.duckdb"
    shutil.copy(full_match_db, path)
    with pylogmine.open(path) as ws:
        loaded = set(ws.sql("select stem from log")["stem"])
        for stem, folder in MATCHES.items():
            if stem not in loaded:
                ws.ingest(sorted(folder.glob(stem + ".rc*")))
        ws.build_views(GOAL_VIEWS)
    return path


@pytest.fixture(scope="module")
def con(goals_db: Path) -> duckdb.DuckDBPyConnection:
    connection = duckdb.connect(str(goals_db), read_only=True)
    yield connection
    connection.close()


def _log_id(con: duckdb.DuckDBPyConnection, stem: str) -> str:
    return con.execute("select log_id from log where stem = ?", [stem]).fetchone()[0]


# -- independent reading of the raw tables (pandas) -------------------------------------------------------------------

class RawMatch:
    """One match read straight from agent_state / env_state with pandas: the touches, stoppages and shots, recomputed
    with a Python walk so the checks do not share the views' SQL."""

    def __init__(self, con: duckdb.DuckDBPyConnection, log_id: str) -> None:
        self.log_id = log_id
        domain = load_domain()["goals"]
        self.offence = tuple(domain["offence_modes"])
        self.min_pass = domain["failed_pass_min_distance"]
        self.wide = domain["shot_wide_margin"]
        self.decay, self.goal_width = con.execute(
            "select (server_param->>'ball_decay')::double, (server_param->>'goal_width')::double "
            "from log where log_id = ?", [log_id]).fetchone()
        shows = con.execute("select * from env_state where log_id = ? order by show_no", [log_id]).df()
        shows["stop"] = (shows["playmode"] != shows["playmode"].shift()) & (shows["playmode"] != "play_on")
        self.shows = shows.set_index("show_no", drop=False)
        a = con.execute(
            """select a.side, a.unum, a.state, a.count_kick, a.count_tackle, a.count_catch, e.show_no
               from agent_state a join env_state e using (log_id, cycle, stopped) where a.log_id = ?""",
            [log_id],
        ).df().sort_values(["side", "unum", "show_no"])
        grouped = a.groupby(["side", "unum"])
        # the rcg's first show (cycle 1) carries the commands of the stopped cycle 0: its counters rise from 0
        first = grouped.cumcount() == 0
        rise = {c: grouped[c].diff().where(~first, a[c]) > 0 for c in ("count_kick", "count_tackle", "count_catch")}
        state = a["state"].astype("int64")
        tackle_hit = ((state & 0x1000) != 0) & ((state & 0x2000) == 0)
        catch_fault = (state & 0x20) != 0  # a failed random draw: the goalie punches the ball, a touch but no catch
        a["kind"] = np.select(
            [rise["count_kick"], rise["count_tackle"] & tackle_hit, rise["count_catch"] & catch_fault,
             rise["count_catch"]],
            ["kick", "tackle", "punch", "catch"], default="")
        self.tackle_attempts = int(rise["count_tackle"].sum())
        self.touches = a[a["kind"] != ""].sort_values(["show_no", "side", "unum"]).reset_index(drop=True)
        self.stop_shows = shows.loc[shows["stop"], "show_no"].to_numpy()

    def on_target(self, show_no: int, side: str, margin: float = 0.0) -> bool:
        """The ball's path from the show after the kick meets the opponent goal line between the posts (+- margin)."""
        s = self.shows.loc[show_no]
        sign = 1.0 if side == "l" else -1.0
        vx, dx = sign * s["ball_vx"], 52.5 - sign * s["ball_x"]
        if not (vx > 0 and dx >= 0 and vx / (1 - self.decay) >= dx):
            return False
        return abs(sign * s["ball_y"] + sign * s["ball_vy"] * dx / vx) <= self.goal_width / 2 + margin

    def restart_side(self, mode: str) -> str | None:
        if mode[-2:] not in ("_l", "_r"):
            return None
        if mode[:-2] in self.offence:
            return "r" if mode[-1] == "l" else "l"
        return mode[-1]

    def walk(self) -> list[dict]:
        """Each kick and hit tackle with its next event: ('touch', side, unum, show) or ('stoppage', mode, show)."""
        show_nos = self.touches["show_no"].to_numpy()
        events = []
        for t in self.touches.itertuples():
            if t.kind in ("catch", "punch"):
                continue
            j = np.searchsorted(show_nos, t.show_no, side="right")
            k = np.searchsorted(self.stop_shows, t.show_no, side="left")
            nxt = self.touches.iloc[j] if j < len(self.touches) else None
            stop = int(self.stop_shows[k]) if k < len(self.stop_shows) else None
            if nxt is not None and (stop is None or nxt["show_no"] <= stop):
                event = ("touch", nxt["side"], nxt["unum"], int(nxt["show_no"]))
            elif stop is not None:
                event = ("stoppage", self.shows.loc[stop, "playmode"], stop)
            else:
                event = ("end",)
            events.append({"touch": t, "event": event})
        return events

    def summary(self) -> pd.DataFrame:
        names = ["shots", "on_target_shots", "passes_completed", "passes_failed", "kicks_lost", "outs", "tackles_won"]
        counts = {s: dict.fromkeys(names, 0) for s in "lr"}
        ball = self.shows[["ball_x", "ball_y"]]
        for item in self.walk():
            t, event = item["touch"], item["event"]
            mine = counts[t.side]
            if t.kind == "tackle":
                exec_mode = self.shows.loc[t.show_no, "playmode"]
                fouled = (exec_mode in (f"foul_charge_{t.side}", f"foul_push_{t.side}")
                          and exec_mode != self.shows.loc[max(t.show_no - 1, 0), "playmode"])
                if not fouled and (
                        (event[0] == "touch" and event[1] == t.side)
                        or (event[0] == "stoppage" and self.restart_side(event[1]) == t.side)):
                    mine["tackles_won"] += 1
                continue
            own_next = event[0] == "touch" and event[1] == t.side
            if (event[0] == "stoppage" and event[1] == f"goal_{t.side}") or (
                    self.on_target(t.show_no, t.side) and not own_next):
                mine["on_target_shots"] += 1  # a goal or a shot: ranks above pass, lost and out
                mine["shots"] += 1
                continue
            mine["shots"] += int(not own_next and self.on_target(t.show_no, t.side, self.wide))
            if event[0] == "touch" and own_next and event[2] != t.unum:
                mine["passes_completed"] += 1
            elif event[0] == "touch" and not own_next:
                mine["kicks_lost"] += 1
                moved = np.hypot(*(ball.loc[event[3] - 1] - ball.loc[max(t.show_no - 1, 0)]))
                mine["passes_failed"] += int(moved >= self.min_pass)
            elif event[0] == "stoppage":
                mode = event[1]
                if mode[:-2] in ("kick_in", "corner_kick", "goal_kick") and mode[-1] != t.side:
                    mine["outs"] += 1
        per_show = self.touches.groupby("show_no")["side"].agg(lambda s: s.iloc[0] if s.nunique() == 1 else None)
        owner = self.shows["show_no"].map(per_show).ffill()
        owned = owner[self.shows["playmode"] == "play_on"].dropna()
        goals = self.shows.loc[self.shows["stop"] & self.shows["playmode"].isin(["goal_l", "goal_r"]), "playmode"]
        rows = []
        for side in "lr":
            c = counts[side]
            rows.append({
                "side": side,
                "goals": int((goals.str[-1] == side).sum()),
                "touches": int((self.touches["side"] == side).sum()),
                "possession_touch_share": float((self.touches["side"] == side).mean()),
                "possession_time_share": float((owned == side).mean()),
                "shots": c["shots"],
                "on_target_shots": c["on_target_shots"],
                "passes_completed": c["passes_completed"],
                "passes_tried": c["passes_completed"] + c["passes_failed"],
                "kicks_lost": c["kicks_lost"],
                "outs": c["outs"],
                "tackles_won": c["tackles_won"],
            })
        return pd.DataFrame(rows).set_index("side")


@pytest.fixture(scope="module")
def raw(con: duckdb.DuckDBPyConnection) -> dict[str, RawMatch]:
    return {stem: RawMatch(con, _log_id(con, stem)) for stem in STEMS}


# -- the checks -------------------------------------------------------------------------------------------------------

def test_every_full_match_is_loaded(con: duckdb.DuckDBPyConnection) -> None:
    assert sorted(con.execute("select stem from log").df()["stem"]) == STEMS


def test_goal_labels_equal_the_goals_of_the_log(con: duckdb.DuckDBPyConnection) -> None:
    """Per match and side: kicks and tackles labelled goal by that side plus own_goal by the other side == goal_<side>
    playmode lines of the rcg == the final score; and each goal line is explained by exactly one touch label (the
    stoppage the labelled touch looked ahead to is that line's cycle)."""
    for stem in STEMS:
        log_id = _log_id(con, stem)
        labels = con.execute(
            """select label, side, exec_cycle + stop_cycles as goal_cycle from kick_outcome
               where log_id = ? and label in ('goal', 'own_goal')
               union all
               select label, side, exec_cycle + stop_cycles from tackle_outcome
               where log_id = ? and label in ('goal', 'own_goal')""", [log_id, log_id]).df()
        labels["scorer"] = np.where(labels["label"] == "goal", labels["side"],
                                    np.where(labels["side"] == "l", "r", "l"))
        lines = con.execute(
            "select right(playmode, 1) as scorer, cycle from team_event where log_id = ? and kind = 'playmode' "
            "and playmode in ('goal_l', 'goal_r') order by all", [log_id]).df()
        score_l, score_r = con.execute("select score_l, score_r from log where log_id = ?", [log_id]).fetchone()
        name_score = stem.split("-", 1)[1]  # TEAML_SCOREL-vs-TEAMR_SCORER
        left, right = name_score.split("-vs-")
        assert (score_l, score_r) == (int(left.rsplit("_", 1)[1]), int(right.rsplit("_", 1)[1]))
        for side, score in (("l", score_l), ("r", score_r)):
            assert (labels["scorer"] == side).sum() == (lines["scorer"] == side).sum() == score, (stem, side)
        explained = sorted(zip(labels["scorer"], labels["goal_cycle"].astype(int)))
        assert explained == sorted(zip(lines["scorer"], lines["cycle"].astype(int))), stem


def test_own_goal_and_tackle_goal_of_the_league_match(con: duckdb.DuckDBPyConnection) -> None:
    """Hand-checked in the raw lines of the league match (zcat ... | grep -P '^(1276|1287|3446|3449),'):
      own goal: 1276,0 Recv WrightEagle_1: (kick 36.2683 -134.728); no kick, tackle or catch until 1287,0 (referee
                goal_r_3) and the rcg line (playmode 1287 goal_r).
      tackle:   3446,0 Recv HELIOS_base_8: (tackle 27), then 3449,0 (referee goal_r_11), (playmode 3449 goal_r)."""
    log_id = _log_id(con, LEAGUE_STEM)
    kick = con.execute(
        "select label, is_goalie, exec_cycle, stop_playmode, stop_cycles from kick_outcome "
        "where log_id = ? and cycle = 1276 and stopped = 0 and side = 'l' and unum = 1", [log_id]).fetchall()
    assert kick == [("own_goal", True, 1277, "goal_r", 10)]
    tackle = con.execute(
        "select label, missed, exec_cycle, stop_playmode, stop_cycles from tackle_outcome "
        "where log_id = ? and cycle = 3446 and stopped = 0 and side = 'r' and unum = 8", [log_id]).fetchall()
    assert tackle == [("goal", False, 3447, "goal_r", 2)]
    summary = con.execute("select side, goals from team_summary where log_id = ? order by side", [log_id]).fetchall()
    assert summary == [("l", 0), ("r", 21)]


def test_every_executed_kick_has_one_kick_outcome(con: duckdb.DuckDBPyConnection) -> None:
    """executed_action's executed kicks (the rcl commands whose counter rose) and kick_outcome are the same set, keyed
    alike (command cycle, stopped; execution show), on every match: also the kick-off kick of the league match, logged
    at 0,123 (0,123 Recv WrightEagle_11: (kick 31.6863 -31.1569)) and shown in the rcg's first show (1, 0)."""
    key = "log_id, cycle, stopped, side, unum, exec_cycle, exec_stopped"
    for stem in STEMS:
        log_id = _log_id(con, stem)
        executed = con.execute(
            f"select {key} from executed_action where log_id = ? and action = 'kick' and executed order by all",
            [log_id]).fetchall()
        outcomes = con.execute(f"select {key} from kick_outcome where log_id = ? order by all", [log_id]).fetchall()
        assert len(executed) > 1000
        assert outcomes == executed, stem
    row = con.execute(
        "select exec_cycle, exec_stopped, label from kick_outcome where log_id = ? and cycle = 0 and stopped = 123 "
        "and side = 'l' and unum = 11", [_log_id(con, LEAGUE_STEM)]).fetchall()
    assert row == [(1, 0, "dribble")]  # 1,0 Recv WrightEagle_11: (kick 88.4371 -36.5473): its own next kick


def test_a_failed_goalie_catch_is_a_punch_not_a_catch(con: duckdb.DuckDBPyConnection) -> None:
    """rcssserver Player::goalieCatch raises the catch counter also when the random draw fails, and then sets
    CATCH_FAULT and punches the ball. 5211,0 Recv WrightEagle_1: (catch -39.5); show 5212 has (l 1) in state 0x39 with
    the catch counter up: a punch (a touch, not a catch). 4569,0 Recv WrightEagle_1: (catch 13.5) with the ball out of
    reach: CATCH_FAULT (0x39 in show 4570) and the counter unchanged: a missed catch. 4574,0 (catch 6.5) is held
    (referee goalie_catch_ball_l)."""
    log_id = _log_id(con, LEAGUE_STEM)
    attempts = con.execute(
        """select exec_cycle, kind, missed from touch_attempt
           where log_id = ? and side = 'l' and unum = 1 and kind in ('catch', 'punch') and exec_cycle between 4500 and 5300
           order by all""", [log_id]).fetchall()
    assert attempts == [(4570, "catch", True), (4575, "catch", False), (5212, "punch", False)]
    touched = con.execute(
        "select kind from ball_touch where log_id = ? and exec_cycle = 5212 and side = 'l' and unum = 1",
        [log_id]).fetchall()
    assert touched == [("punch",)]
    # every catch-counter rise is a catch or a punch, split by CATCH_FAULT
    for stem in STEMS:
        rises = con.execute(
            """select count(*) filter (where is_catch_fault), count(*) filter (where not is_catch_fault)
               from (select *, count_catch - coalesce(lag(count_catch) over w, 0) as rise from agent_state
                     where log_id = ? window w as (partition by side, unum order by cycle, stopped))
               where rise > 0""", [_log_id(con, stem)]).fetchone()
        kinds = con.execute(
            "select count(*) filter (where kind = 'punch'), count(*) filter (where kind = 'catch') from ball_touch "
            "where log_id = ?", [_log_id(con, stem)]).fetchone()
        assert kinds == rises, stem


def test_labels_partition_the_executed_kicks(con: duckdb.DuckDBPyConnection, raw: dict[str, RawMatch]) -> None:
    """One row per kick-counter rise, exactly one non-NULL label each, from the domain file's list."""
    domain = load_domain()
    allowed = {r["label"] for r in domain["goals"]["kick"]} | {domain["goals"]["kick_fallback"]}
    for stem in STEMS:
        log_id = _log_id(con, stem)
        kicks = raw[stem].touches.query("kind == 'kick'")
        out = con.execute("select * from kick_outcome where log_id = ?", [log_id]).df()
        assert len(out) == len(kicks) > 1000
        assert out["label"].notna().all()
        assert set(out["label"]) <= allowed
        assert not out.duplicated(["cycle", "stopped", "side", "unum"]).any()
        assert out["label"].value_counts().sum() == len(kicks)
        # every label of the default domain occurs in a full match except possibly shot/out
        assert {"goal", "pass", "dribble", "lost"} <= set(out["label"])


def test_kick_faults_are_kept_apart(con: duckdb.DuckDBPyConnection) -> None:
    """A show with KICK_FAULT (the kick counter unchanged) is a missed attempt in touch_attempt, never a touch.
    Hand-checked: 465,0 Recv HeliosB_2: (kick ...) in goal_kick_r, and show 466 has ((r 2) ... 0x7 ...) with the same
    kick count as show 465."""
    log_id = _log_id(con, FIRST_STEM)
    faults = con.execute(
        """select cycle, stopped, side, unum from agent_state where log_id = ? and is_kick_fault
           order by all""", [log_id]).fetchall()
    assert len(faults) >= 1
    missed = con.execute(
        """select exec_cycle, exec_stopped, side, unum from touch_attempt
           where log_id = ? and kind = 'kick' and missed order by all""", [log_id]).fetchall()
    assert missed == faults
    assert (466, 0, "r", 2) in missed
    touched = con.execute(
        """select count(*) from ball_touch t join agent_state a
             on a.log_id = t.log_id and a.cycle = t.exec_cycle and a.stopped = t.exec_stopped
            and a.side = t.side and a.unum = t.unum
           where t.log_id = ? and a.is_kick_fault""", [log_id]).fetchone()[0]
    assert touched == 0
    assert con.execute(
        "select count(*) from kick_outcome where log_id = ? and cycle = 465 and side = 'r' and unum = 2",
        [log_id]).fetchone()[0] == 0


def test_kick_outcome_is_keyed_by_the_rcl_kick_command(con: duckdb.DuckDBPyConnection) -> None:
    """(cycle, stopped) is the show the kicker decided on: the rcl logs the kick command at exactly that key, and the
    kick took effect in the next show."""
    missing = con.execute(
        """select count(*) from kick_outcome k
           anti join (select * from agent_action where action = 'kick') a
             on a.log_id = k.log_id and a.cycle = k.cycle and a.stopped = k.stopped
            and a.side = k.side and a.unum = k.unum"""
    ).fetchone()[0]
    assert missing == 0
    step = con.execute(
        """select count(*) from kick_outcome k
           join env_state d on d.log_id = k.log_id and d.cycle = k.cycle and d.stopped = k.stopped
           join env_state e on e.log_id = k.log_id and e.cycle = k.exec_cycle and e.stopped = k.exec_stopped
           where e.show_no <> d.show_no + 1"""
    ).fetchone()[0]
    assert step == 0


# Hand-checked in the raw lines of 20261212192240-HELIOS_base_2-vs-HeliosB_1 (zcat ... | grep -P '^(328|...),'):
#   pass:    328,0 Recv HELIOS_base_2: (kick 94.668 -57.7097)  (goal kick); the next kick, tackle or catch command
#            is 338,0 Recv HELIOS_base_4: (kick 98.271 17.0062); both counters rise in shows 329 and 339.
#   dribble: 365,0 Recv HELIOS_base_11: (kick 61.733 -101.677), then 366,0 Recv HELIOS_base_11: (kick 8.45 -167.061).
#   lost:    585,0 Recv HeliosB_11: (kick 73.535 -39.5947), then 591,0 Recv HELIOS_base_5: (kick 55.577 -148.832).
#   out:     290,0 Recv HeliosB_9: (kick 100 24.6828); no kick/tackle/catch until 305,0 (referee goal_kick_l) and the
#            rcg line (playmode 305 goal_kick_l).
#   foul:    1133,0 Recv HELIOS_base_9: (tackle -54 on) and 1133,0 (referee foul_charge_l); show (1133, 1) carries
#            the tackle counter and TACKLE (0x1441).
HAND_CHECKED_KICKS = [
    (328, "l", 2, "pass", {"next_side": "l", "next_unum": 4, "next_cycles": 10}),
    (365, "l", 11, "dribble", {"next_side": "l", "next_unum": 11, "next_cycles": 1}),
    (585, "r", 11, "lost", {"next_side": "l", "next_unum": 5, "next_cycles": 6}),
    (290, "r", 9, "out", {"stop_playmode": "goal_kick_l", "stop_cycles": 14}),  # shows 291 -> 305
]


@pytest.mark.parametrize("cycle, side, unum, label, facts", HAND_CHECKED_KICKS)
def test_hand_checked_kicks(con: duckdb.DuckDBPyConnection, cycle: int, side: str, unum: int, label: str,
                            facts: dict) -> None:
    row = con.execute(
        "select * from kick_outcome where log_id = ? and cycle = ? and stopped = 0 and side = ? and unum = ?",
        [_log_id(con, FIRST_STEM), cycle, side, unum],
    ).df()
    assert len(row) == 1
    assert row.loc[0, "label"] == label
    assert row.loc[0, "exec_cycle"] == cycle + 1
    for column, value in facts.items():
        assert row.loc[0, column] == value, column


def test_hand_checked_foul_tackle(con: duckdb.DuckDBPyConnection) -> None:
    row = con.execute(
        "select * from tackle_outcome where log_id = ? and cycle = 1133 and stopped = 0 and side = 'l' and unum = 9",
        [_log_id(con, FIRST_STEM)],
    ).df()
    assert len(row) == 1
    assert (row.loc[0, "label"], row.loc[0, "exec_cycle"], row.loc[0, "exec_stopped"]) == ("foul", 1133, 1)


def test_tackle_outcome_has_every_tackle_once(con: duckdb.DuckDBPyConnection, raw: dict[str, RawMatch]) -> None:
    domain = load_domain()
    allowed = {r["label"] for r in domain["goals"]["tackle"]} | {domain["goals"]["tackle_fallback"]}
    for stem in STEMS:
        log_id = _log_id(con, stem)
        out = con.execute("select * from tackle_outcome where log_id = ?", [log_id]).df()
        assert len(out) == raw[stem].tackle_attempts > 0
        assert out["label"].notna().all() and set(out["label"]) <= allowed
        missed = out["missed"]
        assert (out.loc[missed, "label"].isin(["no_effect", "foul"])).all()
        assert int((~missed).sum()) == int((raw[stem].touches["kind"] == "tackle").sum())


def test_team_summary_matches_an_independent_count(con: duckdb.DuckDBPyConnection,
                                                   raw: dict[str, RawMatch]) -> None:
    """team_summary against a pandas walk over agent_state / env_state (not the views' SQL)."""
    for stem in STEMS:
        log_id = _log_id(con, stem)
        expected = raw[stem].summary()
        got = con.execute("select * from team_summary where log_id = ?", [log_id]).df().set_index("side")
        assert sorted(got.index) == ["l", "r"]
        for column in expected.columns:
            for side in "lr":
                assert got.loc[side, column] == pytest.approx(expected.loc[side, column]), (stem, side, column)
        assert got["possession_touch_share"].sum() == pytest.approx(1.0)
        assert got["possession_time_share"].sum() == pytest.approx(1.0)
        assert (got["on_target_shots"] <= got["shots"]).all()
        assert (got["passes_completed"] <= got["passes_tried"]).all()


def test_an_expert_adds_a_through_pass_goal(goals_db: Path, tmp_path: Path) -> None:
    """A [[goals.kick]] entry added to a copy of the domain file, ranked before `pass`, shows up as a label, and the
    passes it takes are exactly those whose receiver was behind the opponent's last outfield defender."""
    domain_file = tmp_path / "robocup_through.toml"
    text = load_domain_text()
    marker = '[[goals.kick]]\nlabel = "pass"'
    assert marker in text
    rule = (
        '[[goals.kick]]\nlabel = "through_pass"\n'
        "when = \"next_event = 'touch' and next_is_teammate and next_ax > next_defence_ax\"\n\n"
    )
    domain_file.write_text(text.replace(marker, rule + marker, 1))
    db = tmp_path / "through.duckdb"
    shutil.copy(goals_db, db)
    with pylogmine.open(db, domain=domain_file) as ws:
        ws.build_views(["kick_outcome"])
        log_id = ws.sql("select log_id from log where stem = ?", [FIRST_STEM]).iloc[0, 0]
        new = ws.sql("select * from kick_outcome where log_id = ?", [log_id])
    with duckdb.connect(str(goals_db), read_only=True) as old_con:
        old = old_con.execute("select * from kick_outcome where log_id = ?", [log_id]).df()
        positions = old_con.execute(
            "select cycle, stopped, side, unum, x, is_goalie from agent_state where log_id = ? and is_alive", [log_id]
        ).df()
    through = new[new["label"] == "through_pass"]
    assert len(through) > 0
    assert len(new) == len(old)
    assert (new["label"] == "pass").sum() + len(through) == (old["label"] == "pass").sum()
    # independently: receiver x at the show it decided on vs the opponents' outfield players on that show
    merged = old[old["label"] == "pass"]
    expected = set()
    for _, k in merged.iterrows():
        sign = 1.0 if k["side"] == "l" else -1.0
        show = positions[(positions["cycle"] == k["next_cycle"]) & (positions["stopped"] == k["next_stopped"])]
        receiver = show[(show["side"] == k["side"]) & (show["unum"] == k["next_unum"])]["x"].iloc[0] * sign
        defenders = show[(show["side"] != k["side"]) & ~show["is_goalie"]]["x"] * sign
        if receiver > defenders.max():
            expected.add((k["cycle"], k["stopped"], k["side"], k["unum"]))
    assert set(zip(through["cycle"], through["stopped"], through["side"], through["unum"])) == expected


def test_goal_rules_read_only_the_views_fact_columns(con: duckdb.DuckDBPyConnection) -> None:
    """The columns pylogmine.domain lets a rule read are columns of the view the rule is pasted into."""
    for view, allowed in (("kick_outcome", KICK_GOAL_COLUMNS), ("tackle_outcome", TACKLE_GOAL_COLUMNS)):
        columns = set(con.execute(f"select * from {view} limit 0").df().columns)
        assert set(allowed) <= columns, (view, set(allowed) - columns)


@pytest.mark.parametrize("label, when, message", [
    ("sneaky", "(select count(*) from agent_state) > 0", "subqueries"),
    ("sneaky", "read_csv('/etc/passwd') is not null", "not allowed"),
    ("sneaky", "next_event = 'touch'; drop table log", "statements"),
    ("sneaky", "cycle > 100", "unknown column"),
    ("bad'label", "next_is_teammate", "label"),
    ("pass", "next_is_self", "used twice"),
])
def test_domain_refuses_unsafe_goal_rules(tmp_path: Path, label: str, when: str, message: str) -> None:
    """A rule the expert adds is checked before any view is rendered: no statements, tables, file readers, columns
    outside the view's facts, or labels that are not plain names."""
    domain_file = tmp_path / "robocup_bad.toml"
    when_toml = when.replace("\\", "\\\\").replace('"', '\\"')
    domain_file.write_text(load_domain_text() + f'\n[[goals.kick]]\nlabel = "{label}"\nwhen = "{when_toml}"\n')
    with pytest.raises(DomainError, match=message):
        load_domain(domain_file)


def load_domain_text() -> str:
    return load_domain().path.read_text()


def test_match_with_only_a_game_record_has_kick_outcomes(tmp_path: Path) -> None:
    """Touches come from the rcg alone; a match with only an rcl has no shows, so no touches and no kick_outcome."""
    rcg_only = ROBOCUP / "real" / "20190314135110-CYRUS_0-vs-HELIOS2018_1.rcg.gz"
    rcl_only = ROBOCUP / "real" / "20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz"
    with pylogmine.open(tmp_path / "partial.duckdb") as ws:
        ws.ingest([rcg_only])
        ws.ingest([rcl_only])
        ws.build_views(GOAL_VIEWS)
        per_log = ws.sql(
            """select l.stem, count(k.log_id) as kicks
               from log l left join kick_outcome k using (log_id) group by l.stem"""
        ).set_index("stem")["kicks"]
        summary = ws.sql("select * from team_summary")
        goals = ws.sql(
            """select l.score_l, l.score_r, count(*) filter (where k.side = 'l') as goal_l,
                      count(*) filter (where k.side = 'r') as goal_r
               from log l join kick_outcome k using (log_id) where k.label = 'goal' group by all"""
        )
    assert per_log[rcg_only.name.split(".rc")[0]] > 50
    # the excerpt's one goal (team line 296: CYRUS 0 HELIOS2018 1) is a kick labelled goal for the right side
    assert goals.to_dict("records") == [{"score_l": 0, "score_r": 1, "goal_l": 0, "goal_r": 1}]
    assert per_log[rcl_only.name.split(".rc")[0]] == 0
    assert set(summary["log_id"]) == set(ws_log_ids_with_shows(tmp_path / "partial.duckdb"))


def ws_log_ids_with_shows(path: Path) -> set[str]:
    with duckdb.connect(str(path), read_only=True) as c:
        return {r[0] for r in c.execute("select distinct log_id from env_state").fetchall()}
