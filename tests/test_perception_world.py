"""world_model, agent_view and belief read only what the server sent each agent.

- Unseen invariance: moving an object the observer does not see (in a copy of a real match) leaves the observer's
  world_model, agent_view and belief rows unchanged until it sees the object again; moving a seen one changes them.
- Identity: no uniform number where the reported distance reached the too-far length, no team beyond the team
  too-far length, and the share of known identities in the fade band is the server's probability.
- Three random (observer, show) rows recomputed from the raw agent_state / env_state rows.
"""

from __future__ import annotations

import math
import random
import shutil
from pathlib import Path

import duckdb
import pytest

import pylogmine
from pylogmine.build import build, drop_materialised, materialize
from pylogmine.domain import load_domain

CHAIN = ("see_event", "perception", "world_model", "agent_view", "belief_context", "belief")
LAST_CYCLE = 400  # the copies keep the first 700 cycles: the chain is computed twice per copy


def _wrap(angle: float) -> float:
    return angle - 360.0 * math.floor((angle + 180.0) / 360.0)


@pytest.fixture
def short_match(full_match_db: Path, tmp_path: Path):
    """A copy of the match's first cycles with the chain saved as it was (schema `before`), for one change; the
    chain's relations are views, so each recomputation reads the edited raw rows."""
    shutil.copy(full_match_db, tmp_path / "short.duckdb")
    con = duckdb.connect(str(tmp_path / "short.duckdb"))
    for table in ("env_state", "agent_state", "agent_action"):
        con.execute(f"delete from {table} where cycle > {LAST_CYCLE}")
    # the chain as plain views over the raw rows (stored tables would keep the rows built before the edits), so
    # `before` and every recomputation read what the copy's raw tables hold now
    build(con, load_domain(), CHAIN, plain=True)
    con.execute("create schema before")
    materialize(con, CHAIN, into_schema="before")
    yield con
    con.close()


def _rematerialise(con: duckdb.DuckDBPyConnection) -> None:
    drop_materialised(con, CHAIN)
    materialize(con, CHAIN)


def _unseen_gap(con: duckdb.DuckDBPyConnection, kind: str, min_gap: int) -> tuple[str, int, str, int, int]:
    """The first (observer, object) of that kind and cycles t0 < t1 such that the observer sees the object at t0
    and at t1 and at no show in between, t1 - t0 >= min_gap."""
    row = con.execute(
        f"""
        with seen as (
            select observer_side, observer_unum, object_id, cycle,
                   lead(cycle) over (partition by observer_side, observer_unum, object_id order by cycle) as next
            from (select distinct observer_side, observer_unum, object_id, cycle from before.perception
                  where seen and object_kind = '{kind}' and cycle between 100 and {LAST_CYCLE - 50})
        )
        select observer_side, observer_unum, object_id, cycle, next from seen
        where next - cycle >= {min_gap}
        order by observer_side, observer_unum, object_id, cycle limit 1
        """
    ).fetchone()
    assert row is not None
    return row


def _changed_rows(con: duckdb.DuckDBPyConnection, side: str, unum: int, t0: int, t1: int) -> dict[str, int]:
    """How many of the observer's rows at cycles t0 < c < t1 differ from the saved ones, per view."""
    out = {}
    for view, who in (("world_model", "observer_side = '{s}' and observer_unum = {u}"),
                      ("agent_view", "side = '{s}' and unum = {u}"), ("belief", "side = '{s}' and unum = {u}")):
        where = who.format(s=side, u=unum) + f" and cycle > {t0} and cycle < {t1}"
        out[view] = con.execute(
            f"select count(*) from ((select * from temp.{view} where {where}) "
            f"except all (select * from before.{view} where {where}))"
        ).fetchone()[0]
    return out


def _behind(con: duckdb.DuckDBPyConnection, side: str, unum: int) -> str:
    """SQL for a global point 10 m behind the observer's face at each show: never in its cone nor within 3 m."""
    return (f"(select o.cycle, o.stopped, o.x - 10 * cos(radians(o.body + o.neck)) as bx, "
            f"o.y - 10 * sin(radians(o.body + o.neck)) as by from agent_state as o "
            f"where o.side = '{side}' and o.unum = {unum})")


def test_moving_an_unseen_opponent_changes_nothing_the_observer_has(short_match) -> None:
    con = short_match
    side, unum, object_id, t0, t1 = _unseen_gap(con, "opponent", 10)
    other_side, other_unum = object_id[0], int(object_id[1:])
    con.execute(
        f"""
        update agent_state as a set x = b.bx, y = b.by from {_behind(con, side, unum)} as b
        where a.side = '{other_side}' and a.unum = {other_unum} and a.cycle = b.cycle and a.stopped = b.stopped
            and a.cycle > {t0} and a.cycle < {t1}
        """
    )
    _rematerialise(con)
    moved = con.execute(
        f"select count(*) from temp.perception where observer_side <> '{side}' and object_id = '{object_id}' "
        f"and cycle > {t0} and cycle < {t1} and seen"
    ).fetchone()[0]
    changed = _changed_rows(con, side, unum, t0, t1)
    # the move is real: others saw the opponent elsewhere
    others = con.execute(
        f"select count(*) from ((select * from temp.world_model where object_id = '{object_id}' and cycle > {t0} "
        f"and cycle < {t1}) except all (select * from before.world_model where object_id = '{object_id}' "
        f"and cycle > {t0} and cycle < {t1}))"
    ).fetchone()[0]
    assert moved > 0 and others > 0
    assert changed == {"world_model": 0, "agent_view": 0, "belief": 0}, (side, unum, object_id, t0, t1)


def test_moving_the_unseen_ball_changes_nothing_the_observer_has(short_match) -> None:
    con = short_match
    side, unum, _, t0, t1 = _unseen_gap(con, "ball", 4)
    con.execute(
        f"""
        update env_state as e set ball_x = b.bx, ball_y = b.by from {_behind(con, side, unum)} as b
        where e.cycle = b.cycle and e.stopped = b.stopped and e.cycle > {t0} and e.cycle < {t1}
        """
    )
    _rematerialise(con)
    changed = _changed_rows(con, side, unum, t0, t1)
    others = con.execute(
        f"select count(*) from ((select * from temp.world_model where object_id = 'ball' and cycle > {t0} "
        f"and cycle < {t1}) except all (select * from before.world_model where object_id = 'ball' "
        f"and cycle > {t0} and cycle < {t1}))"
    ).fetchone()[0]
    assert others > 0
    assert changed == {"world_model": 0, "agent_view": 0, "belief": 0}, (side, unum, t0, t1)


def test_moving_a_seen_opponent_changes_the_observer_rows(short_match) -> None:
    """The converse: an opponent seen well inside the cone at show c, moved 2 m sideways at that show only."""
    con = short_match
    side, unum, object_id, cycle = con.execute(
        """
        select observer_side, observer_unum, object_id, cycle from before.perception
        where seen and object_kind = 'opponent' and stopped = 0 and cycle between 200 and 350
            and abs(direction) < view_width / 2 - 20 and distance between 5 and 15
        order by cycle, observer_side, observer_unum, object_id limit 1
        """
    ).fetchone()
    con.execute(
        f"update agent_state set y = y + 2 where side = '{object_id[0]}' and unum = {int(object_id[1:])} "
        f"and cycle = {cycle} and stopped = 0"
    )
    _rematerialise(con)
    changed = _changed_rows(con, side, unum, cycle - 1, cycle + 1)
    assert changed["world_model"] >= 1 and changed["agent_view"] >= 1


def test_no_number_beyond_the_too_far_length(features_con: duckdb.DuckDBPyConnection) -> None:
    """unum_too_far_length is 40 for every player type of this match: no world_model row keeps a number given at a
    reported distance of 40 m or more, and every filled unum_ slot is a player whose number the agent knew."""
    assert features_con.execute(
        "select count(*) from player_type where try_cast(params ->> 'unum_too_far_length' as double) <> 40"
    ).fetchone()[0] == 0
    bad, known, far = features_con.execute(
        "select count(*) filter (where unum_known and seen_distance >= 40), count(*) filter (where unum_known), "
        "count(*) filter (where seen_distance >= 40 and object_kind <> 'ball') from world_model"
    ).fetchone()
    assert bad == 0 and known > 100_000 and far > 10_000
    slots = []
    for tag, kind in (("tm", "teammate"), ("op", "opponent")):
        for n in range(1, 12):
            slots.append(
                f"select count(*) from agent_view as a where a.unum_{tag}{n}_dist is not null and not exists ("
                f"select 1 from world_model as w where w.log_id = a.log_id and w.cycle = a.cycle "
                f"and w.stopped = a.stopped and w.observer_side = a.side and w.observer_unum = a.unum "
                f"and w.object_kind = '{kind}' and w.object_unum = {n} and w.unum_known and w.seen_distance < 40)"
            )
    assert features_con.execute("select " + " + ".join(f"({s})" for s in slots)).fetchone()[0] == 0
    # and the distance-ordered slots show a number only where it was known
    assert features_con.execute(
        "select count(*) from agent_view where ord_op1_unum is not null and ord_op1_age is null"
    ).fetchone()[0] == 0


def test_the_identity_draw_has_the_servers_probability(features_con: duckdb.DuckDBPyConnection) -> None:
    """Between 20 and 40 m the unum is unknown with P = (d' - 20) / 20 on the reported distance: the share of
    numbers known in the band is the mean of 1 - P (the draw is a seeded hash; 100k+ trials, 1 % tolerance)."""
    share, expected, trials = features_con.execute(
        """
        select avg(cast(unum_known as double)), avg(1 - (reported_distance - 20) / 20), count(*)
        from perception
        where seen and in_cone and object_kind in ('teammate', 'opponent') and reported_distance between 20 and 40
        """
    ).fetchone()
    assert trials > 100_000
    assert share == pytest.approx(expected, abs=0.01)
    near = features_con.execute(
        "select bool_and(unum_known) from perception where seen and in_cone and object_kind = 'opponent' "
        "and reported_distance < 20"
    ).fetchone()[0]
    assert near is True


def test_no_team_beyond_the_team_too_far_length_in_an_old_protocol(shared_data: Path, tmp_path: Path) -> None:
    """Protocol 14 (HIT-SZ log): the team fades between 40 and 60 m on the reported distance, the number
    between 20 and 40; nothing is identified beyond the too-far lengths, and the band shares follow P."""
    stem = shared_data / "robocup" / "real" / "20200428141309-HELIOS_base_2-vs-null"
    with pylogmine.open(tmp_path / "null.duckdb") as ws:
        ws.ingest([stem.with_suffix(".rcg.gz"), stem.with_suffix(".rcl.gz")])
        ws.build_views(["perception", "world_model", "agent_view"])
        row = ws.con.execute(
            """
            select count(*) filter (where team_known and reported_distance >= 60),
                   count(*) filter (where unum_known and reported_distance >= 40),
                   avg(cast(team_known as double)) filter (where reported_distance between 40 and 60),
                   avg(1 - (reported_distance - 40) / 20) filter (where reported_distance between 40 and 60),
                   count(*) filter (where reported_distance between 40 and 60)
            from perception where seen and in_cone and object_kind = 'teammate'
            """
        ).fetchone()
        assert row[0] == row[1] == 0
        assert row[4] > 500 and row[2] == pytest.approx(row[3], abs=0.05)
        assert ws.con.execute(
            "select count(*) from world_model where team_known and object_kind = 'teammate' and seen_distance >= 60"
        ).fetchone()[0] == 0


def _raw(con, side, unum, cycle, stopped):
    return con.execute(
        "select x, y, vx, vy, body, neck, view_width from agent_state where side = ? and unum = ? "
        "and cycle = ? and stopped = ?", [side, unum, cycle, stopped]).fetchone()


def _reported(d: float) -> float:
    """Q(exp(Q(ln(d + eps), 0.1)), 0.1) with Q rounding half to even, as rint does."""
    return round(math.exp(round(math.log(d + 1e-10) / 0.1) * 0.1) / 0.1) * 0.1


def test_three_random_rows_against_the_raw_rows(features_con: duckdb.DuckDBPyConnection) -> None:
    """For three seeded-random (observer, show) pairs with a visual: every object in the cone is in world_model
    with age 0 at the position the reported distance and rounded direction give from the raw show line; and one
    object not seen at that show keeps the position of its last sighting, with its age."""
    candidates = features_con.execute(
        "select side, unum, cycle from see_event where stopped = 0 and cycle between 500 and 5500 order by all"
    ).fetchall()
    rng = random.Random(16)
    for side, unum, cycle in rng.sample(candidates, 3):
        ox, oy, _, _, body, neck, width = _raw(features_con, side, unum, cycle, 0)
        flip = 1.0 if side == "l" else -1.0
        face = body + neck
        others = features_con.execute(
            "select side, unum, x, y from agent_state where cycle = ? and stopped = 0 and is_alive "
            "and not (side = ? and unum = ?)", [cycle, side, unum]).fetchall()
        ball = features_con.execute("select ball_x, ball_y from env_state where cycle = ? and stopped = 0",
                                    [cycle]).fetchone()
        objects = [(f"{s}{u}", x, y) for s, u, x, y in others] + [("ball", *ball)]
        checked = 0
        for object_id, gx, gy in objects:
            d = math.hypot(gx - ox, gy - oy)
            direction = _wrap(math.degrees(math.atan2(gy - oy, gx - ox)) - face)
            if abs(direction) > width / 2 or d < 3.0:
                continue
            dq, dirq = _reported(d), float(round(direction))
            bx = flip * (ox + dq * math.cos(math.radians(face + dirq)))
            by = flip * (oy + dq * math.sin(math.radians(face + dirq)))
            row = features_con.execute(
                "select age, seen_distance, x, y, seen from world_model where observer_side = ? and "
                "observer_unum = ? and cycle = ? and stopped = 0 and object_id = ?",
                [side, unum, cycle, object_id]).fetchone()
            assert row is not None, (side, unum, cycle, object_id)
            assert row[0] == 0 and row[4] is True
            assert row[1] == pytest.approx(dq, abs=1e-9)
            assert (row[2], row[3]) == pytest.approx((bx, by), abs=1e-9)
            checked += 1
        assert checked >= 1
        # an object not seen now: the row carries its last sighting
        stale = features_con.execute(
            "select object_id, seen_cycle, age, x, y from world_model where observer_side = ? and observer_unum = ? "
            "and cycle = ? and stopped = 0 and not seen and seen_stopped = 0 order by object_id limit 1",
            [side, unum, cycle]).fetchone()
        if stale is None:
            continue
        object_id, seen_cycle, age, x, y = stale
        assert age == cycle - seen_cycle > 0
        sx, sy, _, _, sbody, sneck, _ = _raw(features_con, side, unum, seen_cycle, 0)
        if object_id == "ball":
            gx, gy = features_con.execute("select ball_x, ball_y from env_state where cycle = ? and stopped = 0",
                                          [seen_cycle]).fetchone()
        else:
            gx, gy = _raw(features_con, object_id[0], int(object_id[1:]), seen_cycle, 0)[:2]
        d = math.hypot(gx - sx, gy - sy)
        direction = _wrap(math.degrees(math.atan2(gy - sy, gx - sx)) - (sbody + sneck))
        dq, dirq = _reported(d), float(round(direction))
        assert (x, y) == pytest.approx((flip * (sx + dq * math.cos(math.radians(sbody + sneck + dirq))),
                                        flip * (sy + dq * math.sin(math.radians(sbody + sneck + dirq)))), abs=1e-9)


def _focused(d: float, f: float) -> float:
    """rcssserver QuantizeObservation::calcDistImpl (protocol 18+): the distance quantised around the focus point,
    Q(d - ((f - Q'(f)) + (d - Q'(d))) / 2, 0.1), Q' the log quantisation, f the object's distance to the point."""
    def log_q(x: float) -> float:
        return math.exp(round(math.log(x + 1e-10) / 0.1) * 0.1)
    return round(max(0.0, d - ((f - log_q(f)) + (d - log_q(d))) / 2) / 0.1) * 0.1


def test_a_focus_point_quantises_around_it(full_match_db: Path, tmp_path: Path) -> None:
    """The real logs carry (fp 0 0) only, so one observer's show is given a focus point 15 m ahead, 20 degrees left
    of its face (rcg (fp DIST DIR), relative to the face): every player it sees then has the server's focused
    distance, which differs from the plain quantisation for some; the other observers keep the plain one (players
    and the ball; goals are landmarks, quantised on the finer step)."""
    shutil.copy(full_match_db, tmp_path / "focus.duckdb")
    con = duckdb.connect(str(tmp_path / "focus.duckdb"))
    for table in ("env_state", "agent_state", "agent_action"):
        con.execute(f"delete from {table} where cycle > 60")
    build(con, load_domain(), ("see_event", "perception"), plain=True)
    side, unum, cycle = con.execute(
        "select side, unum, cycle from see_event where cycle between 30 and 60 and stopped = 0 "
        "order by side, unum, cycle limit 1").fetchone()
    con.execute("update agent_state set focus_dist = 15.0, focus_dir = 20.0 where side = ? and unum = ? "
                "and cycle = ? and stopped = 0", [side, unum, cycle])
    ox, oy, _, _, body, neck, width = _raw(con, side, unum, cycle, 0)
    fx = ox + 15.0 * math.cos(math.radians(body + neck + 20.0))
    fy = oy + 15.0 * math.sin(math.radians(body + neck + 20.0))
    rows = con.execute(
        "select p.object_id, p.reported_distance, a.x, a.y from perception as p inner join agent_state as a "
        "on a.cycle = p.cycle and a.stopped = p.stopped and a.side = p.object_side and a.unum = p.object_unum "
        "where p.observer_side = ? and p.observer_unum = ? and p.cycle = ? and p.stopped = 0 and p.seen "
        "and p.object_kind in ('teammate', 'opponent')", [side, unum, cycle]).fetchall()
    assert len(rows) >= 5
    moved = 0
    for object_id, reported, x, y in rows:
        d, f = math.hypot(x - ox, y - oy), math.hypot(x - fx, y - fy)
        assert reported == pytest.approx(_focused(d, f), abs=1e-9), object_id
        moved += abs(_focused(d, f) - _reported(d)) > 1e-9
    assert moved >= 1
    plain = con.execute(
        "select count(*), count(*) filter (where abs(p.reported_distance - round_even(exp(round_even(ln(p.distance "
        "+ 1e-10) / 0.1, 0) * 0.1) / 0.1, 0) * 0.1) > 1e-9) from perception as p where p.seen and p.cycle = ? "
        "and p.stopped = 0 and not (p.observer_side = ? and p.observer_unum = ?) and p.reported_distance is not null "
        "and p.object_kind <> 'goal'",
        [cycle, side, unum]).fetchone()
    assert plain[0] > 100 and plain[1] == 0
    con.close()


def test_ball_dead_reckoning_moves_the_remembered_ball_on(full_match_db: Path, tmp_path: Path) -> None:
    """With perception.world_model.ball_dead_reckoning on, the ball the agent does not see at a show is where its
    last sighting puts it after `age` cycles of the reported velocity decayed by ball_decay:
    x0 + vx0 (1 - decay^n) / (1 - decay), velocity vx0 decay^n; off (the default) it stays at x0 with vx0."""
    text = load_domain().path.read_text()
    assert text.count("ball_dead_reckoning = false") == 1
    edited = tmp_path / "robocup.toml"
    edited.write_text(text.replace("ball_dead_reckoning = false", "ball_dead_reckoning = true"))
    shutil.copy(full_match_db, tmp_path / "reckoning.duckdb")
    con = duckdb.connect(str(tmp_path / "reckoning.duckdb"))
    for table in ("env_state", "agent_state", "agent_action"):
        con.execute(f"delete from {table} where cycle > 300")
    compare = """
        select count(*),
               max(abs(w.x - (s.seen_x + s.seen_vx * (1 - power(m.ball_decay, w.age)) / (1 - m.ball_decay)))),
               max(abs(w.vx - s.seen_vx * power(m.ball_decay, w.age))),
               max(abs(w.y - (s.seen_y + s.seen_vy * (1 - power(m.ball_decay, w.age)) / (1 - m.ball_decay)))),
               max(abs(w.x - s.seen_x)), max(abs(w.vy - s.seen_vy))
        from world_model as w
        inner join sighting as s
            on s.observer_side = w.observer_side and s.observer_unum = w.observer_unum and s.object_id = 'ball'
            and s.cycle = w.seen_cycle and s.stopped = w.seen_stopped
        inner join match_param as m on m.log_id = w.log_id
        where w.object_kind = 'ball' and not w.seen and w.age >= 3 and s.seen_vx is not null
            and abs(s.seen_vx) > 0.1
    """
    build(con, load_domain(edited), ("see_event", "sighting", "world_model"), plain=True)
    n, dx, dvx, dy, moved, _ = con.execute(compare).fetchone()
    assert n > 100 and dx < 1e-9 and dvx < 1e-9 and dy < 1e-9 and moved > 0.3
    build(con, load_domain(), ("see_event", "sighting", "world_model"), plain=True)
    n_off, _, _, _, stays, velocity = con.execute(compare).fetchone()
    assert n_off == n and stays == 0 and velocity == 0
    con.close()
