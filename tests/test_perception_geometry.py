"""Hand-computed geometry: distance, direction and visibility at chosen shows of the first full match.

Every expected number below was computed by hand (plain arithmetic, Python's math module) from the raw
`(show ...)` line of 20261212192240-HELIOS_base_2-vs-HeliosB_1.rcg.gz quoted in the comment: distance =
hypot(dx, dy); direction = atan2(dy, dx) - (body + neck), wrapped to [-180, 180); in the cone when |direction| <=
view width / 2; visible when in the cone or within 3 m; reported distance = Q(exp(Q(ln(d + 1e-10), 0.1)), 0.1)
(0.01 for goals). They are not read back from the views.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import duckdb
import pytest


@dataclass(frozen=True)
class Seen:
    cycle: int
    observer: tuple[str, int]
    object_id: str
    kind: str
    distance: float
    direction: float
    in_cone: bool
    visible: bool
    reported_distance: Optional[float]
    p_identity: float
    why: str


CASES = [
    # show 178: ((r 6) 4 0x1 42.2929 -6.5837 0.0007 0.0063 -150.956 61 (v h 60) ...), ((b) 46.9123 -14.6743 ...)
    # face = -89.956; ball at atan2(-8.0906, 4.6194) = -60.2757 -> 29.6806, half width 30: just inside (right team)
    Seen(178, ("r", 6), "ball", "ball", 9.31647276172694, 29.68059064126181, True, True, 9.0, 1.0,
         "ball just inside the cone, right team"),
    # show 269: ((r 7) ... -6.1087 19.7966 ... 175.469 44 (v h 60)), ((b) -25.0282 16.7144 ...)
    # face 219.469 = -140.531; ball at -170.747 -> -30.2162, half width 30: just outside, 19.2 m away
    Seen(269, ("r", 7), "ball", "ball", 19.168918516442183, -30.21615677618172, False, False, None, 0.0,
         "ball just outside the cone"),
    # show 310: ((l 5) ... -45.483 7.4557 ... 77.389 -83 (v h 180)), ((b) -47 -9.16 0 0): half width 90
    Seen(310, ("l", 5), "ball", "ball", 16.684806726180557, -89.60559611987664, True, True, 16.4, 1.0,
         "ball just inside a wide cone, left team"),
    # show 164: ((l 11) ... 43.6627 -12.7004 ... 72.146 -43 (v h 180)), ((b) 50.7853 -25.5881 ...)
    Seen(164, ("l", 11), "ball", "ball", 14.72495304067215, -90.21804163417356, False, False, None, 0.0,
         "ball just outside a wide cone"),
    # show 365: ((l 11) ... 0.2943 -11.8946 ... 9.147 90 (v h 60)), ((b) 0.4859 -12.5691 ...): 0.70 m behind
    Seen(365, ("l", 11), "ball", "ball", 0.7011852893493988, -173.28915218856145, False, True, 0.7, 0.0,
         "ball within 3 m behind: sensed without being in the cone"),
    # show 189: ((r 11) ... 21.3923 -3.2253 ... 151.311 36 (v h 60)), ((b) 22.6656 -3.0964 ...): 1.28 m behind
    Seen(189, ("r", 11), "ball", "ball", 1.2798078371380628, 178.46953173845122, False, True, 1.2, 0.0,
         "ball within 3 m behind, right team"),
    # show 465: ((l 11) ... 35.7 1.7131 ... 103.344 74 (v h 60)): face 177.344, the player looks back at its own goal
    Seen(465, ("l", 11), "own_goal", "goal", 88.21663511838342, 3.768710429874659, True, True, 88.2, 1.0,
         "left player looking backwards sees its own goal"),
    Seen(465, ("l", 11), "opponent_goal", "goal", 16.887116734658996, 176.8336601619084, False, False, None, 0.0,
         "and not the opponent goal 16.9 m behind it"),
    # show 400: ((r 2) ... 26.8824 0.0575 ... -3.215 5 (v h 60)): global face 1.785 looks at +x, its own goal
    Seen(400, ("r", 2), "own_goal", "goal", 25.61766453074909, -1.9136030615449835, True, True, 25.5, 1.0,
         "right player looking backwards (own frame face -178.2) sees its own goal (global x +52.5)"),
    Seen(400, ("r", 2), "opponent_goal", "goal", 79.38242082482746, 178.25650172766035, False, False, None, 0.0,
         "right player: opponent goal behind"),
    # show 178: (r 8) at 41.3493 -15.9593, seen by (r 6) at -5.79 degrees, 9.4 m: a teammate, identity sure
    Seen(178, ("r", 6), "r8", "teammate", 9.422964306416533, -5.7911367407812975, True, True, 9.0, 1.0,
         "teammate in the cone of a right player"),
    # show 365: (l 10) at -1.476 18.1325 and (r 4) at 2.4265 11.2221 seen by (l 11): identity fades past 20 m
    Seen(365, ("l", 11), "l10", "teammate", 30.079240291270658, -5.7729331725855815, True, True, 30.0,
         0.49603798543646715, "teammate at 30 m: unum known with p = 1 - (30.08 - 20) / 20"),
    Seen(365, ("l", 11), "r4", "opponent", 23.2148249127578, -14.41684277410883, True, True, 22.2,
         0.8392587543621101, "opponent at 23 m"),
    # show 178: (r 7) at 37.0125 1.6927 is behind (r 6) at -147.5 degrees and 9.8 m: not visible
    Seen(178, ("r", 6), "r7", "teammate", 9.817403990872537, -147.50584497140312, False, False, None, 0.0,
         "teammate behind, beyond 3 m"),
]


def _row(con: duckdb.DuckDBPyConnection, case: Seen) -> dict:
    frame = con.execute(
        """
        select * from perception
        where cycle = ? and stopped = 0 and observer_side = ? and observer_unum = ? and object_id = ?
        """,
        [case.cycle, case.observer[0], case.observer[1], case.object_id],
    ).df()
    assert len(frame) == 1, f"{case.why}: expected one perception row, got {len(frame)}"
    return frame.iloc[0].to_dict()


@pytest.mark.parametrize("case", CASES, ids=[c.why for c in CASES])
def test_hand_computed_geometry(features_con: duckdb.DuckDBPyConnection, case: Seen) -> None:
    row = _row(features_con, case)
    assert row["object_kind"] == case.kind
    assert row["distance"] == pytest.approx(case.distance, abs=1e-9)
    assert row["direction"] == pytest.approx(case.direction, abs=1e-9)
    assert bool(row["in_cone"]) is case.in_cone
    assert bool(row["visible"]) is case.visible
    if case.reported_distance is None:
        assert row["reported_distance"] != row["reported_distance"] or row["reported_distance"] is None
    else:
        assert row["reported_distance"] == pytest.approx(case.reported_distance, abs=1e-9)
    assert row["p_identity_known"] == pytest.approx(case.p_identity, abs=1e-9)


def test_right_team_sees_in_its_own_frame(features_con: duckdb.DuckDBPyConnection) -> None:
    """Show 178: ball at global (46.9123, -14.6743, vx -2.0467, vy 1.5941); (r 8) at (41.3493, -15.9593) moving
    (0.0017, 0.0302). A right observer gets them rotated by 180 degrees; a left observer as written."""
    right = features_con.execute(
        "select x, y, vx, vy, speed, heading from perception "
        "where cycle = 178 and stopped = 0 and observer_side = 'r' and observer_unum = 6 and object_id = 'r8'"
    ).fetchone()
    assert right[:4] == pytest.approx((-41.3493, 15.9593, -0.0017, -0.0302))
    assert right[4] == pytest.approx(0.03024780983806927)
    assert right[5] == pytest.approx(-93.2218589254659)  # atan2(-0.0302, -0.0017) in degrees
    left = features_con.execute(
        "select x, y, vx, vy from perception "
        "where cycle = 178 and stopped = 0 and observer_side = 'l' and observer_unum = 9 and object_id = 'ball'"
    ).fetchone()
    assert left == pytest.approx((46.9123, -14.6743, -2.0467, 1.5941))


def test_own_state_in_own_frame(features_con: duckdb.DuckDBPyConnection) -> None:
    """(r 2) at show 400: x 26.8824 y 0.0575 body -3.215 neck 5 -> own frame x -26.8824, body 176.785, face -178.215."""
    row = features_con.execute(
        "select s_x, s_y, s_body, s_neck, s_face, s_own_goal_visible, s_opp_goal_visible from agent_view "
        "where cycle = 400 and stopped = 0 and side = 'r' and unum = 2"
    ).fetchone()
    assert row[:5] == pytest.approx((-26.8824, -0.0575, 176.785, 5.0, -178.215))
    assert row[5:] == (True, False)


def test_every_show_has_one_row_per_observer_and_object(features_con: duckdb.DuckDBPyConnection) -> None:
    """22 players at each of the 6569 shows, each sensing the ball, 21 other players and 2 goals."""
    shows, players, rows = features_con.execute(
        "select (select count(*) from env_state), (select count(*) from agent_state), (select count(*) from perception)"
    ).fetchone()
    assert shows == 6569 and players == 6569 * 22
    assert rows == players * (1 + 21 + 2)
    kinds = dict(features_con.execute("select object_kind, count(*) from perception group by all").fetchall())
    assert kinds == {"ball": players, "goal": 2 * players, "teammate": 10 * players, "opponent": 11 * players}


def test_direction_range_and_visibility_rule(features_con: duckdb.DuckDBPyConnection) -> None:
    bad = features_con.execute(
        """
        select count(*) filter (where direction < -180 or direction >= 180),
               count(*) filter (where in_cone <> (abs(direction) < view_width / 2)),  -- strictly, as the server
               count(*) filter (where visible <> (in_cone or distance <= 3.0)),
               count(*) filter (where not visible and reported_distance is not null),
               count(*) filter (where not in_cone and (p_identity_known > 0 or p_team_known > 0))
        from perception
        """
    ).fetchone()
    assert bad == (0, 0, 0, 0, 0)
