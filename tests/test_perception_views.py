"""The perception, belief and dataset views: they parse, they are created, the CLI prints them, the duckdb CLI reads
them from the saved file, and agent_view's slots agree with perception."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest
import sqlglot

from pylogmine import views
from pylogmine.build import FEATURE_VIEWS
from pylogmine.dialects import to_dialect
from pylogmine.domain import load_domain

MINE = [
    "see_event", "perception", "sighting", "world_model", "agent_view", "belief_context", "belief", "agent_view_oracle",
    "belief_context_oracle", "belief_oracle", "action_target", "decision_state",
    "kick_dataset", "dash_dataset", "turn_dataset", "turn_neck_dataset", "tackle_dataset",
]


@pytest.mark.parametrize("name", MINE)
def test_view_parses_in_every_dialect_and_follows_the_conventions(name: str) -> None:
    rendered = views.render(name, load_domain())
    views.check(rendered)
    first = rendered.sql.splitlines()[0]
    assert first.startswith(f"-- {name}: one row per ")
    assert "select * from final" in rendered.sql and "->" not in rendered.sql.replace("-->", "")
    assert sqlglot.parse_one(rendered.sql, read="duckdb") is not None
    # every one of these runs on Spark (tests/test_spark.py); what is refused: tests/test_dialects.py
    assert to_dialect(rendered.sql, "spark", name).strip()
    assert "ROUND_EVEN" not in to_dialect(rendered.sql, "spark").upper()


def test_views_exist_in_the_ingested_database(full_match_db: Path) -> None:
    with duckdb.connect(str(full_match_db), read_only=True) as con:
        have = {r[0] for r in con.execute("select view_name from duckdb_views() where not internal").fetchall()}
        tables = {r[0] for r in con.execute("select table_name from duckdb_tables()").fetchall()}
        kept = dict(con.execute("select name, kind from rendered_view").fetchall())
    assert set(MINE) <= have | tables and set(MINE) <= set(kept)
    # the header of each file decides: what is costly to compute and small to keep is stored (the visuals, the
    # sightings, B_t, the targets, and the datasets of the rare actions the domain marks stored), the wide S_t and
    # the datasets that repeat it at every show a player acts are views
    assert {n for n in MINE if kept[n] == "table"} == {"see_event", "sighting", "belief", "action_target",
                                                        "kick_dataset"}
    assert all((n in tables) == (kept[n] == "table") for n in MINE)


def test_render_command_prints_the_sql() -> None:
    run = subprocess.run(
        [sys.executable, "-m", "pylogmine", "render", "perception"], capture_output=True, text=True, check=True
    )
    assert run.stdout.startswith("-- perception: one row per observer")
    assert "round_even(" in run.stdout
    spark = subprocess.run(
        [sys.executable, "-m", "pylogmine", "render", "action_target", "--dialect", "spark"],
        capture_output=True, text=True, check=True,
    )
    assert "p2_mirror" in spark.stdout and "SELECT" in spark.stdout
    # the agent_view chain orders the believed players by sorting structs (array_sort on Spark); Trino refuses it
    sorted_ = subprocess.run([sys.executable, "-m", "pylogmine", "render", "kick_dataset", "--dialect", "spark"],
                             capture_output=True, text=True, check=True)
    assert "ARRAY_SORT(" in sorted_.stdout and "GRADE_UP" not in sorted_.stdout.upper()
    refused = subprocess.run([sys.executable, "-m", "pylogmine", "render", "kick_dataset", "--dialect", "trino"],
                             capture_output=True, text=True)
    assert refused.returncode == 1 and refused.stderr.count("\n") == 1 and "untyped key-value" in refused.stderr
    bad = subprocess.run([sys.executable, "-m", "pylogmine", "render", "no_such_view"], capture_output=True, text=True)
    assert bad.returncode == 1 and "no view named" in bad.stderr


def test_duckdb_cli_queries_the_views_on_the_saved_file(full_match_db: Path, tmp_path: Path) -> None:
    """The CLI on PyPI is DuckDB 1.5: the stored view SQL must bind there too."""
    cli = shutil.which("duckdb")
    if cli is None:
        pytest.fail("the duckdb CLI (PyPI duckdb-cli) is not installed")
    copy = tmp_path / "cli.duckdb"
    shutil.copy(full_match_db, copy)
    query = (
        "select count(*) as n, count(p2_mirror) as m, max(ord_tm1_dist) <= 125 as ok, "
        "count(*) filter (where b_offense_to_right = (side = 'l')) as o from kick_dataset where cycle < 1500;"
    )
    run = subprocess.run([cli, "-readonly", "-csv", str(copy), "-c", query], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    header, values = run.stdout.strip().splitlines()[-2:]
    assert header == "n,m,ok,o"
    n, m, ok, o = values.split(",")
    assert int(n) > 100 and int(m) == int(n) and ok == "true" and int(o) == int(n)
    run = subprocess.run(
        [cli, "-readonly", "-csv", str(copy), "-c",
         "select count(*) from perception where cycle = 178 and stopped = 0;"],
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().splitlines()[-1] == str(22 * 24)


def test_one_agent_view_row_per_player_and_show(features_con: duckdb.DuckDBPyConnection) -> None:
    players, rows, keys = features_con.execute(
        "select (select count(*) from agent_state), count(*), count(distinct (log_id, cycle, stopped, side, unum)) "
        "from agent_view"
    ).fetchone()
    assert rows == keys == players


def test_distance_order_is_increasing_and_complete(features_con: duckdb.DuckDBPyConnection) -> None:
    # increasing as compared (sql/macros/floats.sql: to 1e-9): two players seen equally far but for the last bits
    # of sin and cos are a tie, broken by the other fields
    bad = features_con.execute(
        """
        select
            count(*) filter (where round(ord_tm1_dist, 9) > round(ord_tm2_dist, 9)
                or round(ord_tm2_dist, 9) > round(ord_tm3_dist, 9)),
            count(*) filter (where round(ord_op1_dist, 9) > round(ord_op2_dist, 9)
                or round(ord_op10_dist, 9) > round(ord_op11_dist, 9)),
            count(*) filter (where (ord_tm1_dist is null) <> (s_tm_count = 0)),
            count(*) filter (where (ord_op3_dist is null) <> (s_op_count < 3)),
            count(*) filter (where s_tm_count > 10 or s_op_count > 11),
            max(s_tm_count), max(s_op_count)
        from agent_view
        """
    ).fetchone()
    assert bad[:5] == (0, 0, 0, 0, 0)
    assert bad[5] == 10 and bad[6] == 11


def test_oracle_slots_match_perception(features_con: duckdb.DuckDBPyConnection) -> None:
    """In the omniscient agent_view_oracle, oracle_s_op<n>_* is visible opponent n, NULL when not visible;
    oracle_ord_tm1_* is the nearest visible teammate."""
    mismatches = features_con.execute(
        """
        with p as (
            select * from perception where object_kind = 'opponent' and object_unum = 5 and cycle between 1000 and 1400
        ),
        near as (
            select log_id, cycle, stopped, observer_side, observer_unum,
                   min(distance) as d, arg_min(object_unum, distance) as u
            from perception
            where object_kind = 'teammate' and visible and p_team_known > 0 and cycle between 1000 and 1400
            group by all
        )
        select
            count(*) filter (where p.visible and abs(a.oracle_s_op5_dist - p.distance) > 1e-12),
            count(*) filter (where p.visible and abs(a.oracle_s_op5_dir_sin - sin(radians(p.direction))) > 1e-12),
            count(*) filter (where not p.visible and a.oracle_s_op5_dist is not null),
            count(*) filter (where p.visible),
            count(*) filter (where n.d is not null and (a.oracle_ord_tm1_dist <> n.d or a.oracle_ord_tm1_unum <> n.u)),
            count(*) filter (where n.d is null and a.oracle_ord_tm1_dist is not null)
        from agent_view_oracle as a
        inner join p on p.log_id = a.log_id and p.cycle = a.cycle and p.stopped = a.stopped
            and p.observer_side = a.side and p.observer_unum = a.unum
        left join near as n on n.log_id = a.log_id and n.cycle = a.cycle and n.stopped = a.stopped
            and n.observer_side = a.side and n.observer_unum = a.unum
        """
    ).fetchone()
    assert mismatches[0] == mismatches[1] == mismatches[2] == 0
    assert mismatches[3] > 1000
    assert mismatches[4] == mismatches[5] == 0


def test_own_slot_is_always_empty_and_angles_are_cyclic(features_con: duckdb.DuckDBPyConnection) -> None:
    bad = features_con.execute(
        """
        select
            count(*) filter (where unum = 3 and unum_tm3_dist is not null),
            count(*) filter (where abs(s_body_sin * s_body_sin + s_body_cos * s_body_cos - 1) > 1e-9),
            count(*) filter (where s_body < -180 or s_body >= 180 or s_face < -180 or s_face >= 180),
            count(*) filter (where s_ball_visible and abs(sin(radians(s_ball_dir)) - s_ball_dir_sin) > 1e-12),
            count(*) filter (where s_ball_age is null and s_ball_dist is not null),
            count(*) filter (where s_ball_visible and not (s_ball_age = 0 and s_seen))
        from agent_view
        """
    ).fetchone()
    assert bad == (0, 0, 0, 0, 0, 0)


def test_feature_chain_names_are_views() -> None:
    assert set(FEATURE_VIEWS) <= set(views.catalog())


def test_features_command_stores_the_chain_in_a_schema(full_match_db: Path, tmp_path: Path) -> None:
    copy = tmp_path / "features.duckdb"  # the catalog is then also named features: names must be qualified
    shutil.copy(full_match_db, copy)
    run = subprocess.run(
        [sys.executable, "-m", "pylogmine", "features", "--db", str(copy), "--view", "belief"],
        capture_output=True, text=True, timeout=600,
    )
    assert run.returncode == 0, run.stderr
    assert "belief" in run.stdout and "total" in run.stdout
    with duckdb.connect(str(copy), read_only=True) as con:
        tables = dict(con.execute(
            "select table_name, estimated_size from duckdb_tables() where schema_name = 'features'"
        ).fetchall())
        assert set(tables) == {"see_event", "sighting", "belief_context", "belief"}
        assert con.execute("select count(*) from features.features.belief").fetchone()[0] == 6569 * 22
        same = con.execute(
            "select count(*) from (select * from features.features.belief where cycle = 300 except "
            "select * from features.main.belief where cycle = 300)"
        ).fetchone()[0]
        assert same == 0


def test_a_team_that_never_connected_and_an_old_protocol(shared_data: Path, tmp_path: Path) -> None:
    """The HIT-SZ log: protocol 14 on the left, the right team parked with STATE 0. The right players neither sense
    nor are sensed; the left team's team identity fades between 40 and 60 m (protocol <= 17)."""
    import pylogmine

    stem = shared_data / "robocup" / "real" / "20200428141309-HELIOS_base_2-vs-null"
    with pylogmine.open(tmp_path / "null.duckdb") as ws:
        ws.ingest([stem.with_suffix(".rcg.gz"), stem.with_suffix(".rcl.gz")])
        ws.build_views(["perception", "agent_view", "belief", "kick_dataset"])
        shows, per_show, sides, kinds = ws.con.execute(
            """
            select count(distinct (cycle, stopped)), count(*) / count(distinct (cycle, stopped)),
                   list(distinct observer_side), list(distinct object_kind order by object_kind)
            from perception
            """
        ).fetchone()
        assert shows == 343 and per_show == 11 * (1 + 10 + 2)
        assert sides == ["l"] and kinds == ["ball", "goal", "teammate"]
        fade = ws.con.execute(
            """
            select min(p_team_known), max(p_team_known), count(*)
            from perception
            where object_kind = 'teammate' and in_cone and distance between 45 and 55
            """
        ).fetchone()
        assert fade[2] > 0 and 0.25 <= fade[0] <= fade[1] <= 0.75
        rows, opponents, teammates = ws.con.execute(
            "select count(*), count(ord_op1_dist), count(ord_tm1_dist) from agent_view"
        ).fetchone()
        assert rows == 343 * 11 and opponents == 0 and teammates > 0
        assert ws.con.execute("select count(*) from kick_dataset").fetchone()[0] > 0


def test_still_objects_have_no_heading_and_global_coordinates_stay(features_con) -> None:
    rows = features_con.execute(
        """
        select observer_side,
               count(*) filter (where global_x <> case observer_side when 'l' then x else -x end),
               min(heading), max(heading)
        from perception
        group by observer_side order by observer_side
        """
    ).fetchall()
    assert [side for side, *_ in rows] == ["l", "r"]
    for _, frame_mismatch, low, high in rows:
        assert frame_mismatch == 0  # the right team's frame is the global one rotated by 180 degrees
        assert -180 <= low and high < 180
    still = features_con.execute(
        "select count(*) filter (where heading is not null) from perception where speed = 0").fetchone()[0]
    assert still == 0
