"""The domain file is user input that becomes SQL: every expression is checked, and editing it changes the views."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import duckdb
import pytest
import sqlglot

from pylogmine.build import create_views
from pylogmine.domain import (
    BELIEF_COLUMNS,
    DomainError,
    compile_expression,
    domain_path,
    landmark_columns,
    load_domain,
)

FIRST_BELIEF = 'expr = "pitch_half_width - ball_y"'


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = domain_path().read_text()
    assert old in text, f"the default domain file no longer contains {old!r}"
    path = tmp_path / "edited.toml"
    path.write_text(text.replace(old, new, 1))
    return path


REFUSED = {
    "statement": ("select 1", "subqueries and tables are not allowed"),
    "two statements": ("ball_y; select 1", "statements"),
    "subquery": ("ball_y + (select max(x) from agent_state)", "subqueries"),
    "in subquery": ("ball_y in (select y from agent_state)", "subqueries"),
    "table function": ("(select * from range(3))", "subqueries"),
    "range": ("range(3)", "not allowed"),
    "read_csv": ("read_csv('/etc/passwd')", "read_csv"),
    "read_parquet": ("read_parquet('x.parquet')", "read_parquet"),
    "read_json": ("read_json_auto('x.json')", "not allowed"),
    "copy": ("COPY agent_state TO '/tmp/out.csv'", "Copy"),
    "attach": ("ATTACH '/tmp/other.duckdb'", "Attach"),
    "pragma": ("PRAGMA database_list", "Pragma"),
    "set": ("SET threads = 1", "Set"),
    "unknown function": ("getenv('HOME')", "getenv"),
    "aggregate": ("max(ball_y)", "not allowed"),
    "window": ("sum(ball_y) over ()", "window"),
    "unknown column": ("ball_z + 1", "unknown column 'ball_z'"),
    "qualified column": ("agent_state.x", "qualified column"),
    "helper arity": ("dist(x, y, ball_x)", "takes 4 arguments"),
}


@pytest.mark.parametrize("name", list(REFUSED))
def test_refused_expression_names_file_and_entry(tmp_path: Path, name: str) -> None:
    expression, reason = REFUSED[name]
    path = _edited(tmp_path, FIRST_BELIEF, "expr = '''" + expression + "'''")
    with pytest.raises(DomainError) as caught:
        load_domain(path)
    message = str(caught.value)
    assert str(path) in message
    assert "ball_dist_bottom_line" in message
    assert reason in message


# edits outside the belief expressions: (text in the default domain file, its replacement, what the error says)
BAD_EDITS = {
    "perceived rule": ('perceived = "visible and p_team_known > 0"', "perceived = \"read_csv('x')\"",
                       "agent_view.perceived.*read_csv"),
    "landmark point": ('own_goal_top = [-52.5, "-goal_width / 2"]', 'own_goal_top = [-52.5, "ball_x"]',
                       "landmarks.points.own_goal_top.*unknown column 'ball_x'"),
    "number": ("visible_distance = 3.0", 'visible_distance = "3; drop table log"',
               "perception.visible_distance must be a number"),
    "name used twice": ('name = "ball_dist_top_line"', 'name = "ball_dist_bottom_line"', "used twice"),
    "belief type": ('type = "float"', 'type = "vector"', "type must be one of"),
    "parameter name": ('{ name = "p1", meaning = "power", column = "p1"', '{ name = "power", meaning = "power", column = "p1"',
                       "named p1 or p2"),
    # values that templates paste as they are must not carry SQL
    "parameter default": ('angle = true, default = 0.0, scale = "angle" }',
                          "angle = true, default = \"(select count(*) from read_csv('/etc/passwd'))\", scale = \"angle\" }",
                          "default must be a number"),
    "view width name": ("narrow = 60.0", "\"x' || (select 1) || '\" = 60.0", "width names are lower-case identifiers"),
    "landmark number": ("pitch_half_length = 52.5", 'pitch_half_length = "50 + 2.5"',
                        "landmarks.pitch_half_length must be a number"),
}


@pytest.mark.parametrize("name", list(BAD_EDITS))
def test_a_bad_edit_elsewhere_is_refused(tmp_path: Path, name: str) -> None:
    old, new, message = BAD_EDITS[name]
    with pytest.raises(DomainError, match=message):
        load_domain(_edited(tmp_path, old, new))


# settings that multiply the rendered SQL (slots per side, scan levels) or are packed into it (3-bit counter digits,
# nested ticks): (text in the default domain file, its replacement, the message after the file's path)
OUT_OF_RANGE = {
    "more players than a side": ("max_unum = 11", "max_unum = 3000", "agent_view.max_unum: an integer from 1 to 11 "
                                 "(the most players of one side in soccer simulation is 11), got 3000"),
    "no player": ("max_unum = 11", "max_unum = 0", "agent_view.max_unum: an integer from 1 to 11 "
                  "(the most players of one side in soccer simulation is 11), got 0"),
    "a string": ("max_unum = 11", 'max_unum = "11"', "agent_view.max_unum: an integer from 1 to 11 "
                 "(the most players of one side in soccer simulation is 11), got '11'"),
    "scan levels": ("doubling_levels = 15", "doubling_levels = 1000", "perception.see.doubling_levels: an integer "
                    "from 1 to 24 (2^24 steps per player is a week of play; each level is one more pass), got 1000"),
    "send interval": ("wide = 3 }", "wide = 9 }", "perception.see.synch_interval.wide: an integer from 1 to 8 "
                      "(the send counter holds 0 to 7), got 9"),
    "ticks per step": ("async_ticks = [3, 2, 3]", "async_ticks = [3, 2, 30]",
                       "perception.see.async_ticks[2]: an integer from 1 to 3, got 30"),
    "a slot feature twice": ('{ name = "y", column = "y", angle = false },',
                             '{ name = "y", column = "y", angle = false }, '
                             '{ name = "y2", column = "y", angle = false },',
                             "agent_view.slot_features[4] 'y2': column 'y' is already slot_features[3]"),
    "a negative seed": ("seed = 0\n", "seed = -1\n", "learning.seed: an integer from 0 to 4294967295 (numpy and "
                        "scikit-learn seeds are 32-bit), got -1"),
    "a test share over 1": ("test_size = 0.25", "test_size = 2.0", "learning.test_size: the share of rows held out, "
                            "a number between 0 and 1, got 2.0"),
    "a million folds": ("cv_folds = 3 ", "cv_folds = 1000000 ", "learning.cv_folds: an integer from 2 to 20, "
                        "got 1000000"),
    "negative rows": ("min_rows = 40 ", "min_rows = -5 ", "learning.min_rows: an integer of at least 2 (a train and "
                      "a test row at least), got -5"),
    "a budget of nan": ("sweep_time_budget = 120 ", "sweep_time_budget = nan ", "learning.sweep_time_budget: "
                        "seconds per fit, a positive number, got nan"),
    "stored as text": ('goal_view = "kick_outcome"\nstored = true', 'goal_view = "kick_outcome"\nstored = "yes"',
                       "actions.kick.learning.stored: true or false, got 'yes'"),
}


@pytest.mark.parametrize("name", list(OUT_OF_RANGE))
def test_a_size_outside_the_domain_is_refused_with_its_range(tmp_path: Path, name: str) -> None:
    old, new, message = OUT_OF_RANGE[name]
    path = _edited(tmp_path, old, new)
    with pytest.raises(DomainError) as caught:
        load_domain(path)
    assert str(caught.value) == f"{path}: {message}"


def test_max_unum_sets_the_slots_of_each_side(tmp_path: Path) -> None:
    """Teammate slots are one fewer than the side's players (the agent itself is not one), opponents all of them."""
    from pylogmine import views

    def slots(domain_file: Path | None) -> dict[tuple[str, str], int]:
        sql = views.render("agent_view", load_domain(domain_file)).sql
        found: dict[tuple[str, str], int] = {}
        for order, kind, n in re.findall(r"\b(s|ord|unum)_(tm|op)(\d+)_dist\b", sql):
            found[(order, kind)] = max(found.get((order, kind), 0), int(n))
        return found

    assert slots(None) == {("s", "tm"): 10, ("s", "op"): 11, ("ord", "tm"): 10, ("ord", "op"): 11,
                           ("unum", "tm"): 11, ("unum", "op"): 11}
    assert slots(_edited(tmp_path, "max_unum = 11", "max_unum = 5")) == {
        ("s", "tm"): 4, ("s", "op"): 5, ("ord", "tm"): 4, ("ord", "op"): 5, ("unum", "tm"): 5, ("unum", "op"): 5}


def test_helpers_expand_to_plain_sql() -> None:
    sql = compile_expression("angle_to(x, y, 0.0, 0.0, body) + dist(x, y, 1.0, 2.0)", ["x", "y", "body"], "t")
    assert "angle_to" not in sql and "dist(" not in sql
    value = duckdb.connect().execute(f"select {sql} from (select 3.0 as x, 4.0 as y, 90.0 as body)").fetchone()[0]
    # direction to the origin from (3, 4) is atan2(-4, -3) = -126.87 degrees; minus body 90 -> -216.87 -> 143.13
    # distance to (1, 2) is sqrt(8)
    assert value == pytest.approx(143.13010235415598 + 8 ** 0.5)
    for statement in sqlglot.parse(f"select {sql}", read="duckdb"):
        assert statement is not None


def test_every_belief_compiles_against_columns_the_context_view_has(features_con: duckdb.DuckDBPyConnection) -> None:
    domain = load_domain()
    have = {d[0] for d in features_con.execute("select * from belief_context limit 0").description}
    missing = (set(BELIEF_COLUMNS) | set(landmark_columns(domain))) - have
    assert not missing, f"belief_context lacks {missing}"
    assert len(domain.compiled.beliefs) == len(domain["beliefs"]) >= 23


def test_editing_the_domain_file_changes_the_views(full_match_db: Path, tmp_path: Path) -> None:
    """A wider visible_distance senses more, a new belief entry becomes a column, a dropped order drops its slots."""
    text = domain_path().read_text()
    edited = text.replace("visible_distance = 3.0", "visible_distance = 10.0", 1)
    edited = edited.replace('orders = ["recency", "distance", "unum"]', 'orders = ["distance"]', 1)
    edited += (
        '\n[[beliefs]]\nname = "ball_far_ahead"\ntype = "bool"\n'
        'description = "ball more than 20 m ahead of the agent"\nexpr = "ball_x - x > 20"\n'
    )
    path = tmp_path / "edited.toml"
    path.write_text(edited)
    copy = tmp_path / "copy.duckdb"
    shutil.copy(full_match_db, copy)
    con = duckdb.connect(str(copy))
    try:
        counts = []
        for domain in (load_domain(), load_domain(path)):
            create_views(con, domain, ["perception", "agent_view", "belief"])
            counts.append(con.execute(
                "select count(*) filter (where visible), count(*) filter (where visible and not in_cone) "
                "from perception where cycle between 100 and 110"
            ).fetchone())
        assert counts[1][0] > counts[0][0] and counts[1][1] > counts[0][1]
        belief_columns = [d[0] for d in con.execute("select * from belief limit 0").description]
        assert "b_ball_far_ahead" in belief_columns
        view_columns = [d[0] for d in con.execute("select * from agent_view limit 0").description]
        assert "ord_tm1_dist" in view_columns and "s_tm3_dist" not in view_columns
        far, total = con.execute(
            "select count(*) filter (where b_ball_far_ahead), count(*) from belief where cycle = 300"
        ).fetchone()
        assert total == 22 and 0 < far < 22
    finally:
        con.close()
