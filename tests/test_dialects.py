"""The dialect classes: each construct class DuckDB and Spark read differently is rewritten to a form that computes
DuckDB's answer, or refused; no JVM needed (row-for-row parity on Spark itself: tests/test_spark.py)."""

from __future__ import annotations

import random
import re
import subprocess
import sys

import duckdb
import pytest

from pylogmine import views
from pylogmine.dialects import DIALECTS, dialect, to_dialect
from pylogmine.domain import load_domain
from pylogmine.errors import ViewError


def spark(sql: str) -> str:
    """The Spark SQL on one line, without the pretty printer's spaces inside parentheses."""
    return re.sub(r"\( | \)", lambda m: m.group(0).strip(), " ".join(to_dialect(sql, "spark").split()))


def refused(sql: str, name: str = "spark") -> str:
    with pytest.raises(ViewError) as error:
        to_dialect(sql, name, "v")
    assert str(error.value).startswith(f"view v cannot be written for {name}: ")
    return str(error.value)


def test_one_object_per_engine_and_duckdb_is_the_templates_own_sql() -> None:
    assert list(DIALECTS) == ["duckdb", "spark", "trino"]
    sql = "select l[i], list(x order by y) from t group by g"
    assert dialect("duckdb").translate(sql) == sql
    with pytest.raises(ViewError, match="unknown dialect 'oracle'; choose one of duckdb, spark, trino"):
        dialect("oracle")


def test_the_not_materialized_hint_is_dropped() -> None:
    # DuckDB's `as not materialized` inlines an import CTE read twice; the other engines take the CTE as it is
    for name in ("spark", "trino"):
        out = " ".join(to_dialect("with a as not materialized (select * from t) select * from a, a as b", name).split())
        assert "MATERIALIZED" not in out.upper() and out.startswith("WITH a AS ( SELECT * FROM t )")


def test_subscript_by_a_column_is_one_based_and_null_out_of_range() -> None:
    # sqlglot shifts only literal indices for 0-based Spark: l[i] would read the next element
    assert spark("select l[i] from t") == "SELECT TRY_ELEMENT_AT(l, CAST(NULLIF(i, 0) AS INT)) FROM t"
    assert spark("select l[2], l[-1], l[0] from t") == "SELECT TRY_ELEMENT_AT(l, 2), TRY_ELEMENT_AT(l, -1), NULL FROM t"
    assert spark("select s['a'] from t") == "SELECT s['a'] FROM t"
    assert "slice" in refused("select l[2:3] from t")


def test_len_of_a_list_is_array_size_not_size() -> None:
    # size(NULL) is -1 with ANSI off; length() of a string stays length()
    assert spark("select len(l), length(s) from t") == "SELECT ARRAY_SIZE(l), LENGTH(s) FROM t"


def test_list_position_is_null_when_absent() -> None:
    assert spark("select list_position(l, 3) from t") == "SELECT NULLIF(ARRAY_POSITION(l, 3), 0) FROM t"
    assert "NULL elements" in refused("select list_position(l, null) from t")


def test_list_slice_takes_an_end_not_a_length() -> None:
    assert spark("select list_slice(l, b, e) from t") == "SELECT SLICE(l, b, GREATEST(e - b + 1, 0)) FROM t"
    assert "from the end" in refused("select list_slice(l, 2, -1) from t")


def test_ordered_list_sorts_structs_and_keeps_nulls() -> None:
    out = spark("select list(x order by k) from t group by g")
    assert "ARRAY_SORT(COLLECT_LIST(CASE WHEN TRUE THEN STRUCT(k IS NULL AS n0, k AS k0, x AS v) END))" in out
    assert out.count("COLLECT_LIST(") == 1 and "COLLECT_LIST(x)" not in out and "__e -> __e.v" in out
    # without an order: structs are never NULL, so a NULL value is kept as DuckDB keeps it
    assert "COLLECT_LIST(CASE WHEN TRUE THEN STRUCT(x AS v) END)" in spark("select list(x) from t group by g")
    # FILTER: the rows it leaves out are NULL structs, which collect_list drops; no row at all gives NULL
    filtered = spark("select list(x) filter (where z > 1) from t group by g")
    assert "WHEN COUNT(CASE WHEN z > 1 THEN 1 END) = 0 THEN NULL" in filtered
    assert "COLLECT_LIST(CASE WHEN z > 1 THEN STRUCT(x AS v) END)" in filtered
    assert "desc" in refused("select list(x order by k desc) from t group by g")
    assert "window" in refused("select list(x) over (partition by g) from t")


def test_list_sort_keeps_nulls_last() -> None:
    assert spark("select list_sort(l), list_sort(l, 'DESC') from t") == (
        "SELECT ARRAY_SORT(l), SORT_ARRAY(l, FALSE) FROM t"
    )
    assert "NULLS FIRST" in refused("select list_sort(l, 'ASC', 'NULLS FIRST') from t")


def test_lateral_range_is_an_explode_of_a_guarded_sequence() -> None:
    assert spark("select t.a, u.i from t, range(1, len(t.l) + 1) as u(i)") == (
        "SELECT t.a, u.i FROM t CROSS JOIN LATERAL EXPLODE(IF(ARRAY_SIZE(t.l) + 1 - 1 < 1, ARRAY(), "
        "SEQUENCE(1, ARRAY_SIZE(t.l) + 1 - 1))) AS u(i)"
    )
    assert " ".join(to_dialect("select * from t, range(3) as u(i)", "trino").split()) == (
        "SELECT * FROM t CROSS JOIN UNNEST(IF(3 - 1 < 0, ARRAY[], SEQUENCE(0, 3 - 1))) AS u(i)"
    )
    assert "range(a, b)" in refused("select * from t, range(1, 9, 2) as u(i)")


ASOF = (
    "select c.id, c.k, s.k as sk, s.label from c asof left join s on c.g = s.g and c.k >= s.k order by c.id"
)


def test_asof_join_is_an_equi_join_on_the_matched_key() -> None:
    out = spark(ASOF)
    assert "ASOF" not in out.upper().replace("__ASOF", "")
    assert ("MAX(CASE WHEN __asof_side = 0 THEN __asof_k END) OVER (PARTITION BY __asof_e0 ORDER BY __asof_k NULLS "
            "LAST, __asof_side") in out.replace("( ", "(")
    assert "select takes *" in refused("select * from c asof left join s on c.g = s.g and c.k >= s.k")
    assert "one inequality" in refused("select c.id from c asof join s on c.g = s.g and c.k <= s.k and c.k < s.k")
    assert "without an inequality" in refused("select c.id from c asof join s on c.g = s.g")


@pytest.mark.parametrize("op", [">=", ">", "<=", "<", "s.k < c.k"])
def test_asof_rewrite_gives_duckdbs_rows(op: str) -> None:
    """A brute-force check: the rewritten SQL (plain joins and a window, which DuckDB also runs) against DuckDB's
    own ASOF join, on random streams with repeated keys, NULL keys and groups without a match."""
    rng = random.Random(7)
    con = duckdb.connect()
    con.execute("create table c (id integer, g integer, k integer)")
    con.execute("create table s (g integer, k integer, label varchar)")
    con.executemany("insert into c values (?, ?, ?)",
                    [(i, rng.randint(0, 3), rng.choice([None, *range(40)])) for i in range(300)])
    # one label per (g, k), so "whichever of equal keys" cannot differ between the two forms
    keys = {(rng.randint(0, 2), rng.choice([None, *range(0, 40, 3)])) for _ in range(60)}
    con.executemany("insert into s values (?, ?, ?)", [(g, k, f"{g}:{k}") for g, k in keys for _ in range(2)])
    sql = ASOF.replace("c.k >= s.k", op if " " in op else f"c.k {op} s.k")
    rewritten = to_dialect(sql, "trino")
    expected = con.execute(sql).fetchall()
    assert con.execute(rewritten).fetchall() == expected
    assert len(expected) == 300 and sum(row[2] is None for row in expected) > 10


@pytest.mark.parametrize("view", ["see_event", "executed_action"])
def test_asof_rewrite_of_a_real_view_gives_its_rows(view: str, tmp_path) -> None:
    """The views with an ASOF join (see_event's looks forward, executed_action's back), with only that join
    rewritten and written back as DuckDB SQL, give the view's own rows on a real match."""
    import sqlglot

    import pylogmine
    from pylogmine import dialects
    from pylogmine.build import build

    from conftest import ROBOCUP

    stem = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"
    with pylogmine.open(tmp_path / "m.duckdb") as ws:
        ws.ingest([stem.with_suffix(".rcg.gz"), stem.with_suffix(".rcl.gz")])
        build(ws.con, ws.domain, [view], plain=True)
        duckdb_dialect = dialects.DuckDBDialect()

        def asof_only(node):
            if isinstance(node, sqlglot.exp.Select) and any(dialects._is_asof(j) for j in node.args.get("joins") or []):
                return dialects._asof_join(node, view, duckdb_dialect)
            return None

        tree = sqlglot.parse_one(views.render(view, ws.domain).sql, read=dialects._Reader)
        rewritten = dialects._post_order(tree, asof_only).sql(dialect="duckdb")
        assert "asof" not in rewritten.lower().replace("__asof", "")
        rows = ws.con.execute(f"select count(*) from {view}").fetchone()[0]
        extra = ws.con.execute(f"select count(*) from (({rewritten}) except all (from {view}))").fetchone()[0]
        lost = ws.con.execute(f"select count(*) from ((from {view}) except all ({rewritten}))").fetchone()[0]
    assert rows > 1000 and (extra, lost) == (0, 0)


def test_error_raises_on_every_engine() -> None:
    assert spark("select error('too many steps')") == "SELECT RAISE_ERROR('too many steps')"
    assert " ".join(to_dialect("select error('too many steps')", "trino").split()) == "SELECT FAIL('too many steps')"


def test_grade_up_sorts_key_position_structs_nulls_last() -> None:
    # DuckDB's grade_up: NULLs last, equal keys in position order; Spark's transform counts from 0
    assert spark("select list_grade_up(l) from t") == (
        "SELECT TRANSFORM(ARRAY_SORT(TRANSFORM(l, (__g, __p) -> STRUCT(__g IS NULL AS n, __g AS k, __p AS p))), "
        "__s -> __s.p + 1) FROM t"
    )
    assert "ascending, NULLs last only" in refused("select list_grade_up(l, 'DESC') from t")
    assert "list_grade_up" in refused("select list_grade_up([3, 1, 2])", "trino")


def test_grade_up_of_structs_puts_each_null_field_last() -> None:
    # Spark sorts a NULL struct field first, DuckDB last: each field of struct_pack becomes (is null, value)
    assert "STRUCT(__g IS NULL AS n, __g.`d` IS NULL AS n0, __g.`d` AS k0, __g.`u` IS NULL AS n1, __g.`u` AS k1, "\
        "__p AS p)" in spark("select list_grade_up(list_transform(l, lambda e: struct_pack(d := e.d, u := e.u))) from t")


def test_sort_of_structs_puts_each_null_field_last() -> None:
    assert spark("select list_sort(list_transform(l, lambda p: struct_pack(a := p.x))) from t") == (
        "SELECT TRANSFORM(ARRAY_SORT(TRANSFORM(TRANSFORM(l, p -> STRUCT(p.x AS a)), __g -> STRUCT(__g IS NULL AS n, "
        "__g.`a` IS NULL AS n0, __g.`a` AS k0, __g AS v))), __s -> __s.v) FROM t"
    )
    assert "__g.`a` IS NULL AS n0" in spark("select list_sort(list(struct_pack(a := x)) filter (where y)) from t")
    assert "descending" in refused("select list_sort(list_transform(l, lambda p: struct_pack(a := p.x)), 'DESC')")


def test_lambda_index_counts_from_one() -> None:
    assert spark("select list_transform(l, lambda e, i: struct_pack(i := i, n := e.i)) from t") == (
        "SELECT TRANSFORM(l, (e, i) -> STRUCT((i + 1) AS i, e.i AS n)) FROM t"
    )
    assert spark("select list_filter(l, lambda e, i: i > 1) from t") == "SELECT FILTER(l, (e, i) -> (i + 1) > 1) FROM t"
    assert "same name" in refused("select list_transform(l, lambda e, i: list_filter(e, lambda i: i > 0)) from t")
    assert "index" in refused("select list_transform(l, lambda e, i: i) from t", "trino")


def test_list_select_is_null_out_of_range_and_an_error_for_a_null_index() -> None:
    assert spark("select list_select(v, x) from t") == (
        "SELECT CASE WHEN v IS NULL THEN NULL ELSE TRANSFORM(x, __j -> CASE WHEN __j IS NULL THEN "
        "RAISE_ERROR('list_select: NULLs are not allowed as indices') WHEN __j >= 1 AND __j <= ARRAY_SIZE(v) "
        "THEN ELEMENT_AT(v, CAST(__j AS INT)) END) END FROM t"
    )


def test_hash_is_duckdbs_told_each_arguments_type() -> None:
    # Spark's hash() is another function: DuckDB's, ported (pylogmine.engines.duckdb_hash), as a UDF
    assert spark("select hash(1, a, 'x') from t") == (
        "SELECT PYLOGMINE_DUCKDB_HASH(ARRAY(TYPEOF(1), TYPEOF(a), TYPEOF('x')), 1, a, 'x') FROM t"
    )
    assert "hash" in refused("select hash(1, a) from t", "trino")


def test_star_replace_is_refused_and_star_exclude_kept() -> None:
    assert "* replace" in refused("select * replace (x + 1 as x) from t")
    assert " ".join(spark("select * exclude (x) from t").split()) == "SELECT * EXCEPT (x) FROM t"


def test_recursive_cte_imports_are_dropped_and_union_refused() -> None:
    out = spark("with recursive e as (select * from e), w(n) as (select 1 union all select n + 1 from w "
                "where n < 3) select * from w join e on e.x = w.n")
    assert out.startswith("WITH RECURSIVE w(n) AS (") and "e AS (" not in out and "JOIN e ON" in out
    assert "write UNION ALL" in refused("with recursive w(n) as (select 1 union select n + 1 from w) select * from w")


def test_hugeint_product_and_renames() -> None:
    assert spark("select 1::hugeint, round_even(x, 2) from t") == "SELECT CAST(1 AS DECIMAL(38, 0)), BROUND(x, 2) FROM t"
    assert "ROUND(x, 2)" in to_dialect("select round_even(x, 2) from t", "trino")
    assert spark("select product(x) from t") == (
        "SELECT CASE WHEN COUNT(x) = 0 THEN NULL ELSE AGGREGATE(COLLECT_LIST(CAST(x AS DOUBLE)), CAST(1 AS DOUBLE), "
        "(acc, v) -> acc * v) END FROM t"
    )
    assert "product" in refused("select product(x) from t", "trino")


def test_macro_becomes_a_session_function() -> None:
    assert spark("create or replace macro twice(x) as 2 * x") == (
        "CREATE OR REPLACE TEMPORARY FUNCTION twice(x DOUBLE) RETURNS DOUBLE RETURN 2 * x"
    )
    assert "macro" in refused("create or replace macro twice(x) as 2 * x", "trino")


#: what Trino cannot be given faithfully, and why (Spark takes every view); the datasets run the agent_view chain
TRINO_REFUSES = {
    "psi_1_correct": "a DuckDB macro",
    # the perception draws: Trino's hash functions are others than DuckDB's
    "perception": "hash",
    "sighting": "hash",
    "agent_view": "untyped key-value",
    **{f"{action}_dataset": "untyped key-value" for action in ("dash", "kick", "tackle", "turn", "turn_neck")},
    "agent_view_oracle": "untyped key-value",
    "belief_context": "untyped key-value",
    "belief_context_oracle": "descending with NULLs last",
    "summary_tuple_leaf_count": "product",
    "world_model": "untyped key-value",
}
#: what must never reach Spark: DuckDB-only syntax or a function Spark reads differently
UNSAFE_IN_SPARK = {
    "an ASOF join": re.compile(r"\bASOF\b"),
    "a subscript other than a field name": re.compile(r"\w\)?\[(?!')"),
    "size(), -1 for NULL with ANSI off": re.compile(r"(?<![_\w])SIZE\("),
    "a bare array_position (0 when absent)": re.compile(r"(?<!NULLIF\()ARRAY_POSITION\("),
    "INT128": re.compile(r"INT128"),
    "a DuckDB list_ function": re.compile(r"\bLIST_\w+\("),
    "grade_up": re.compile(r"GRADE_UP\("),
    # collect_list of CASE WHEN structs (list()) or of CAST(x AS DOUBLE) (product, which skips NULLs too)
    "a bare collect_list (drops NULLs, no order)": re.compile(r"COLLECT_LIST\((?! ?CASE WHEN| ?CAST\()"),
    "round_even": re.compile(r"ROUND_EVEN"),
    "DuckDB's error() (Spark: raise_error)": re.compile(r"(?<![_\w])ERROR\("),
    "product()": re.compile(r"\bPRODUCT\("),
    "IGNORE NULLS before FILTER (Spark's parser stops there)": re.compile(r"IGNORE NULLS FILTER"),
}


@pytest.mark.parametrize("name", sorted(views.catalog()))
def test_every_template_is_written_for_spark_and_trino_or_refused(name: str) -> None:
    rendered = views.render(name, load_domain())
    out = to_dialect(rendered.sql, "spark", name)
    code = " ".join(re.sub(r"/\*.*?\*/|'(?:[^']|'')*'", "''", out, flags=re.S).replace("__asof", "").split())
    for what, pattern in UNSAFE_IN_SPARK.items():
        assert not pattern.search(code), f"{name}: {what} in the Spark SQL"
    if name in TRINO_REFUSES:
        with pytest.raises(ViewError, match=TRINO_REFUSES[name]):
            to_dialect(rendered.sql, "trino", name)
    else:
        assert to_dialect(rendered.sql, "trino", name).strip()


def test_render_prints_the_spark_sql_and_refuses_in_one_line() -> None:
    run = subprocess.run([sys.executable, "-m", "pylogmine", "render", "summary_action_window", "--dialect", "spark"],
                         capture_output=True, text=True, check=True)
    assert "ARRAY_SORT(" in run.stdout and "COLLECT_LIST(a.symbol)" not in run.stdout
    bad = subprocess.run([sys.executable, "-m", "pylogmine", "render", "agent_view", "--dialect", "trino"],
                         capture_output=True, text=True)
    assert bad.returncode == 1 and "Traceback" not in bad.stderr
    assert bad.stderr.startswith("error: view agent_view cannot be written for trino: ")
    assert len(bad.stderr.strip().splitlines()) == 1


def test_the_command_line_offers_every_dialect() -> None:
    from pylogmine.cli.render import DIALECT_NAMES

    assert DIALECT_NAMES == tuple(DIALECTS)
