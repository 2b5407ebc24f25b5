"""The five action datasets: one row per executed command, the decision show's S_t and B_t, the column contract."""

from __future__ import annotations

import math

import duckdb
import pytest

from pylogmine.domain import ANGLE_TARGET_SUFFIXES, DATASET_IDENTITY_COLUMNS, load_domain

DATASETS = ["kick", "dash", "turn", "turn_neck", "tackle"]


def _columns(con: duckdb.DuckDBPyConnection, name: str) -> list[str]:
    return [d[0] for d in con.execute(f"select * from {name} limit 0").description]


@pytest.mark.parametrize("action", DATASETS)
def test_column_contract(features_con: duckdb.DuckDBPyConnection, action: str) -> None:
    """Identity first, then targets, then only s_*, ord_*, unum_* and b_* features (the learning flow relies on it)."""
    columns = _columns(features_con, f"{action}_dataset")
    params = load_domain()["actions"][action]["params"]
    targets = []
    for p in params:
        targets.append(p["name"])
        if p.get("angle"):
            targets += [f"{p['name']}_{s}" for s in ANGLE_TARGET_SUFFIXES]
    head = list(DATASET_IDENTITY_COLUMNS) + targets
    assert columns[: len(head)] == head
    rest = columns[len(head):]
    assert rest and all(c.startswith(("s_", "ord_", "unum_", "b_")) for c in rest), \
        [c for c in rest if not c.startswith(("s_", "ord_", "unum_", "b_"))]
    for needed in ("s_x", "s_body_sin", "s_tm3_dist", "s_op5_dir_sin", "ord_tm1_dist", "ord_op1_dir_cos",
                   "unum_op5_dist", "s_tm1_age", "s_ball_age",
                   "b_opp_goal_mid_dist", "b_opponent_near", "b_own_goal_top_angle_sin"):
        assert needed in rest
    assert len(set(columns)) == len(columns)


@pytest.mark.parametrize("action", DATASETS)
def test_one_row_per_executed_command(features_con: duckdb.DuckDBPyConnection, action: str) -> None:
    expected, rows, keys = features_con.execute(
        f"""
        select
            (select count(*) from executed_action where action = '{action}' and executed
                and decided_cycle is not null),
            (select count(*) from {action}_dataset),
            (select count(distinct (log_id, line_no, cmd_index)) from {action}_dataset)
        """
    ).fetchone()
    assert rows == expected == keys and rows > 0


@pytest.mark.parametrize("action", ["kick", "dash", "turn", "turn_neck", "tackle"])
def test_mirror_sign_and_cyclic_targets(features_con: duckdb.DuckDBPyConnection, action: str) -> None:
    angle = next(p["name"] for p in load_domain()["actions"][action]["params"] if p.get("angle"))
    bad = features_con.execute(
        f"""
        select
            count(*) filter (where {angle}_mirror < 0 or {angle}_mirror > 180),
            count(*) filter (where abs({angle}_sign * {angle}_mirror
                                       - ({angle} - 360 * floor(({angle} + 180) / 360))) > 1e-9),
            count(*) filter (where {angle}_sign not in (-1, 1)),
            count(*) filter (where abs(sin(radians({angle})) - {angle}_sin) > 1e-9
                                or abs(cos(radians({angle})) - {angle}_cos) > 1e-9),
            count(*) filter (where {angle} is null),
            count(*) filter (where {angle}_sign = -1), count(*) filter (where {angle}_sign = 1)
        from {action}_dataset
        """
    ).fetchone()
    assert bad[:5] == (0, 0, 0, 0, 0)
    if action != "tackle":  # 36 tackles; the others turn both ways many times
        assert bad[5] > 0 and bad[6] > 0


def test_hand_checked_kick(features_con: duckdb.DuckDBPyConnection) -> None:
    """rcl line 5891 `176,0 Recv HeliosB_5: (kick 100 -171.072)...`; rcg show 176: ((r 5) 17 0x1 51.0608 -17.5971
    0.2476 -0.1885 -8.945 -51 ...), show 177: ((r 5) 17 0x3 ... (c 1 ...)): executed (kick counter 0 -> 1, KICK bit).
    Decided on show 176: own frame x -51.0608, y 17.5971, body -8.945 + 180 = 171.055."""
    row = features_con.execute(
        "select * from kick_dataset where cycle = 176 and stopped = 0 and side = 'r' and unum = 5"
    ).df()
    assert len(row) == 1
    r = row.iloc[0]
    assert (r.team, bool(r.is_goalie), r.exec_cycle, r.exec_stopped) == ("HeliosB", False, 177, 0)
    assert (r.p1, r.p2, r.p2_mirror, r.p2_sign) == (100.0, -171.072, 171.072, -1)
    assert r.p2_sin == pytest.approx(math.sin(math.radians(-171.072)))
    assert r.p2_cos == pytest.approx(math.cos(math.radians(-171.072)))
    assert (r.s_x, r.s_y, r.s_body, r.s_neck) == pytest.approx((-51.0608, 17.5971, 171.055, -51.0))
    assert r.b_offense_to_right == False  # noqa: E712 - a numpy bool
    assert r.s_ball_dist == pytest.approx(r.b_ball_dist)


def test_hand_checked_tackle(features_con: duckdb.DuckDBPyConnection) -> None:
    """rcl line 2796 `47,0 Recv HeliosB_11: (tackle 18 on)...`; show 48 has (r 11) state 0x1801 and tackle counter
    0 -> 1. The foul flag `on` is p2 = 1; a tackle without a flag is p2 = 0 (rcl line 12554, `(tackle 72)`)."""
    on = features_con.execute(
        "select p1, p2, p1_mirror, p1_sign, s_x, s_body from tackle_dataset "
        "where cycle = 47 and side = 'r' and unum = 11"
    ).fetchone()
    assert on == pytest.approx((18.0, 1.0, 18.0, 1, -3.9972, 22.572))
    off = features_con.execute(
        "select p1, p2 from tackle_dataset where cycle = 453 and side = 'r' and unum = 4"
    ).fetchone()
    assert off == (72.0, 0.0)
    assert features_con.execute("select count(*) from tackle_dataset where p2 not in (0, 1)").fetchone()[0] == 0


def test_dash_direction_defaults_to_zero(features_con: duckdb.DuckDBPyConnection) -> None:
    omitted, total, nulls = features_con.execute(
        """
        select count(*) filter (where a.p2 is null), count(*), count(*) filter (where d.p2 is null)
        from dash_dataset as d
        inner join executed_action as a using (log_id, line_no, cmd_index)
        """
    ).fetchone()
    assert 0 < omitted < total and nulls == 0


def test_features_are_those_of_the_decision_show(features_con: duckdb.DuckDBPyConnection) -> None:
    """Each row's S_t is the agent's state at (cycle, stopped), the show before the one the command executed into,
    where the kick counter rose and the KICK (or KICK_FAULT) bit is set."""
    bad = features_con.execute(
        """
        select
            count(*) filter (where abs(d.s_x - case d.side when 'l' then a.x else -a.x end) > 1e-12),
            count(*) filter (where n.count_kick <= a.count_kick),
            -- the KICK bit is reset when the next show is not the next step (the half-time break at 2999 -> 3001)
            count(*) filter (where not n.is_kick and not n.is_kick_fault and d.exec_cycle <= d.cycle + 1),
            count(*)
        from kick_dataset as d
        inner join agent_state as a using (log_id, cycle, stopped, side, unum)
        inner join agent_state as n
            on n.log_id = d.log_id and n.cycle = d.exec_cycle and n.stopped = d.exec_stopped
            and n.side = d.side and n.unum = d.unum
        """
    ).fetchone()
    assert bad[:3] == (0, 0, 0) and bad[3] > 1000


def test_feature_set_parts_pick_the_agents_columns(features_con: duckdb.DuckDBPyConnection) -> None:
    """S: own state + recency slots; order / unum swap those slots for the distance / known-number ones; B the
    beliefs; oracle the same rules on the omniscient oracle_ columns only (joined by the learning flow)."""
    from pylogmine.learn.features import FeatureSet, select_columns

    columns = _columns(features_con, "kick_dataset") + ["oracle_s_x", "oracle_s_tm3_dist", "oracle_ord_tm1_dist",
                                                         "oracle_b_ball_dist"]
    pick = {name: select_columns(columns, FeatureSet.parse(name))
            for name in ("S", "S+order", "S+unum", "S+B", "S+B+oracle", "S+order+B")}
    assert "s_x" in pick["S"] and "s_tm1_dist" in pick["S"] and "ord_tm1_dist" not in pick["S"]
    assert "s_x" in pick["S+order"] and "s_tm1_dist" not in pick["S+order"] and "ord_tm1_dist" in pick["S+order"]
    assert "unum_op5_dist" in pick["S+unum"] and "s_op5_dist" not in pick["S+unum"] and "s_ball_age" in pick["S+unum"]
    assert not any(c.startswith(("b_", "oracle_")) for c in pick["S"] + pick["S+order"] + pick["S+unum"])
    assert set(pick["S+B"]) - set(pick["S"]) == {c for c in columns if c.startswith("b_")}
    assert pick["S+B+oracle"] == ["oracle_s_x", "oracle_s_tm3_dist", "oracle_b_ball_dist"]
    assert set(pick["S+order+B"]) == set(pick["S+order"]) | set(pick["S+B"]) - set(pick["S"])
