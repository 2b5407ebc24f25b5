"""Belief predicates (thesis Table 4.1 and additions): hand-checked at one show, and symmetric between the teams."""

from __future__ import annotations

import math

import duckdb
import pytest

from pylogmine.domain import load_domain


def test_hand_checked_beliefs_of_a_right_player(features_con: duckdb.DuckDBPyConnection) -> None:
    """The omniscient predicates (belief_oracle, on the true state). Show 300: ((b) -49.4433 -5.7882 ...), ((r 9) 9 0x1 -41.3455 11.9541 -0.2292 -0.1568 -145.817 89 ...).
    In the right team's frame: self (41.3455, -11.9541), body 34.183, ball (49.4433, 5.7882). By hand:
    opponent goal (52.5, 0) at hypot(11.1545, 11.9541) = 16.3500 m, atan2(11.9541, 11.1545) - 34.183 = 12.7987
    degrees; own goal bottom post (-52.5, 7.01) 95.7424 m away; the ball is 28.2118 m from the bottom line
    (y = 34), inside the opponent's box and goal area; the nearest left player, (l 4), is 2.906 m away; the
    second-last left player stands at own-frame x 43.9333, so the offside line is the ball's x 49.4433."""
    r = features_con.execute(
        "select columns('oracle_b_(.*)') as '\\1' from belief_oracle "
        "where cycle = 300 and stopped = 0 and side = 'r' and unum = 9"
    ).df().iloc[0]
    r = r.rename(lambda c: f"b_{c}")
    assert r.b_opp_goal_mid_dist == pytest.approx(16.350026821384727)
    assert r.b_opp_goal_mid_angle == pytest.approx(12.798748542513437)
    assert r.b_opp_goal_mid_angle_sin == pytest.approx(math.sin(math.radians(12.798748542513437)))
    assert r.b_own_goal_bottom_dist == pytest.approx(95.7424407410841)
    assert r.b_ball_dist_bottom_line == pytest.approx(28.2118)
    assert r.b_ball_dist_top_line == pytest.approx(39.7882)
    assert (r.b_ball_in_opp_box, r.b_ball_in_opp_goal_area, r.b_ball_in_own_box) == (True, True, False)
    assert (r.b_offense_to_right, r.b_ball_in_offense_half, r.b_opponent_near) == (False, True, True)
    assert r.b_offside_line_x == pytest.approx(49.4433)
    assert not r.b_in_offside_position
    assert r.b_ball_dist == pytest.approx(19.502911939759148)
    assert r.b_ball_angle == pytest.approx(31.284471254036944)


def test_the_teams_see_each_other_mirrored(features_con: duckdb.DuckDBPyConnection) -> None:
    """At one show the true ball is in the left team's own box exactly when it is in the right team's opponent box
    (the omniscient predicates: each agent's own belief is of the ball it saw)."""
    bad = features_con.execute(
        """
        with l as (select columns('oracle_(b_.*)') as '\\1', cycle, stopped, log_id from belief_oracle
                   where side = 'l' and unum = 2),
             r as (select columns('oracle_(b_.*)') as '\\1', cycle, stopped, log_id from belief_oracle
                   where side = 'r' and unum = 2)
        select
            count(*) filter (where l.b_ball_in_own_box <> r.b_ball_in_opp_box),
            count(*) filter (where l.b_ball_in_opp_goal_area <> r.b_ball_in_own_goal_area),
            count(*) filter (where abs(l.b_ball_dist_top_line - r.b_ball_dist_bottom_line) > 1e-9),
            count(*) filter (where l.b_ball_in_offense_half = r.b_ball_in_offense_half and l.b_ball_dist_top_line
                                   between 1 and 67),
            count(*) filter (where l.b_ball_in_own_box), count(*) filter (where r.b_ball_in_own_box)
        from l inner join r using (log_id, cycle, stopped)
        """
    ).fetchone()
    assert bad[:3] == (0, 0, 0)
    assert bad[4] > 0 and bad[5] > 0


def test_predicate_types_and_ranges(features_con: duckdb.DuckDBPyConnection) -> None:
    domain = load_domain()
    types = {d[0]: d[1] for d in features_con.execute("select * from belief limit 0").description}
    for b in domain.compiled.beliefs:
        column = f"b_{b.name}"
        assert column in types
        if b.type == "angle":
            assert f"{column}_sin" in types and f"{column}_cos" in types
    bad = features_con.execute(
        """
        select
            count(*) filter (where b_opp_goal_mid_angle < -180 or b_opp_goal_mid_angle >= 180),
            count(*) filter (where abs(b_ball_dist_top_line + b_ball_dist_bottom_line - 68) > 1e-9),
            count(*) filter (where b_offense_to_right <> (side = 'l')),
            count(*) filter (where b_opponent_near is null or b_nearest_teammate_open is null),
            count(*) filter (where b_opponent_near)
        from belief
        """
    ).fetchone()
    assert bad[:4] == (0, 0, 0, 0) and bad[4] > 0


def test_boolean_predicates_compare_their_operands_rounded_to_a_nanometre() -> None:
    """A ball at the kickable distance but for the last bits of sin and cos (which differ between DuckDB and Spark)
    is kickable on every engine: a boolean belief compares its numbers rounded to 1e-9; text and float beliefs are
    as written."""
    from pylogmine.domain.expressions import compile_expression

    columns = {"x", "y", "ball_x", "ball_y", "kickable_area", "side"}
    kickable = compile_expression("dist(x, y, ball_x, ball_y) <= kickable_area", columns, "test", compared=True)
    con = duckdb.connect()
    for offset, want in ((0.0, True), (1e-12, True), (-1e-12, True), (1e-6, False)):
        got = con.execute(f"select {kickable} from (select 3.0 as x, -2.0 as y, 3.0 + 1.085 + ? as ball_x, "
                          "-2.0 as ball_y, 1.085 as kickable_area)", [offset]).fetchone()[0]
        assert got is want, offset
    assert str(compile_expression("side = 'l'", columns, "test", compared=True)) == "side = 'l'"
    assert "round(" not in str(compile_expression("ball_x > 0", columns, "test"))
    beliefs = {b.name: b for b in load_domain().compiled.beliefs}
    assert "round(" in str(beliefs["ball_kickable"].sql)
    assert "round(" not in str(beliefs["opp_goal_mid_dist"].sql)


def test_an_angle_a_last_bit_below_180_wraps_as_180_does() -> None:
    """A ball straight behind, seen a last bit to one side (sin and cos differ there between engines), is at about
    -180 degrees either way, never 360 apart; angles away from the seam are as computed."""
    from pylogmine.domain.expressions import compile_expression

    columns = {"x", "y", "ball_x", "ball_y", "body"}
    angle = compile_expression("angle_to(x, y, ball_x, ball_y, body)", columns, "test")
    wrapped = compile_expression("wrap180(body)", columns, "test")
    con = duckdb.connect()

    def at(ball_y: float, body: float = 0.0) -> tuple[float, float]:
        return con.execute(f"select {angle}, {wrapped} from (select 0.0 as x, 0.0 as y, -1.0 as ball_x, "
                           "? as ball_y, ? as body)", [ball_y, body]).fetchone()

    for side in (1e-17, -1e-17, 0.0):
        assert at(side)[0] == pytest.approx(-180.0, abs=1e-12)
    assert at(0.0, 180.0 - 1e-13)[1] == pytest.approx(-180.0, abs=1e-12)
    assert at(-1.0)[0] == pytest.approx(-135.0) and at(0.0, 179.5)[1] == 179.5
