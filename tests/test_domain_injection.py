"""No text of a domain file runs as SQL: every string reaches a view checked, quoted, or not at all.

Each string of the shipped domain file is replaced, one at a time, by a hostile one (a quote, a newline, a stacked
COPY, comment markers): the loader either refuses it with one line naming the file and the entry, or accepts it; then
every accepted string is made hostile at once and every view is rendered. Each view must still be one statement
whose parse tree is the shipped one's, up to the values of string literals (a description may change a comment or a
literal, nothing else).
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import sqlglot
from sqlglot import exp

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from pylogmine import views
from pylogmine.domain import DomainError, domain_path, load_domain
from pylogmine.domain.load import build_domain
from pylogmine.errors import ViewError
from pylogmine.learn.config import load_config
from pylogmine.learn.data import dataset_sql

HOSTILE = "x'\n; copy (select 1) to '/tmp/pylogmine_pwned' -- \" */ ;\r\nattach 'y' as z; --"
PATH = Path("/hostile/robocup.toml")


def string_leaves(node: Any, where: tuple = ()) -> Iterator[tuple]:
    """The path of every string in the parsed TOML (keys of tables, indices of arrays)."""
    if isinstance(node, str):
        yield where
    elif isinstance(node, dict):
        for key, value in node.items():
            yield from string_leaves(value, (*where, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from string_leaves(value, (*where, i))


def with_values(sections: dict[str, Any], paths: list[tuple], value: str) -> dict[str, Any]:
    edited = copy.deepcopy(sections)
    for path in paths:
        node = edited
        for step in path[:-1]:
            node = node[step]
        node[path[-1]] = value
    return edited


def shape(sql: str) -> exp.Expression:
    """The parse tree of one view's statement with every string literal's value blanked."""
    statements = [s for s in sqlglot.parse(sql, read="duckdb") if s is not None]
    assert len(statements) == 1, f"{len(statements)} statements"

    def blank(node: exp.Expression) -> exp.Expression:
        if isinstance(node, exp.Literal) and node.is_string:
            return exp.Literal.string("")
        return node

    return statements[0].transform(blank)


@pytest.fixture(scope="module")
def shipped() -> dict[str, Any]:
    return tomllib.loads(domain_path().read_text())


@pytest.fixture(scope="module")
def accepted(shipped: dict[str, Any]) -> list[tuple]:
    """The strings the loader accepts with a hostile value; every other one must be refused in one line."""
    kept = []
    leaves = list(string_leaves(shipped))
    assert len(leaves) > 250  # every belief, rule, level, model name, description ...
    for path in leaves:
        try:
            build_domain(with_values(shipped, [path], HOSTILE), PATH, "0")
        except DomainError as error:
            message = str(error)
            assert "\n" not in message and "\r" not in message, (path, message)
            assert message.startswith(f"{PATH}: "), (path, message)
            continue
        kept.append(path)
    return kept


def test_names_and_expressions_with_sql_in_them_are_refused(accepted: list[tuple]) -> None:
    # a task's name labels results (not SQL); every other accepted string is free text
    kinds = {path[-1] for path in accepted if isinstance(path[-1], str) and "tasks" not in path}
    for refused in ("name", "expr", "when", "label", "column", "scale", "perceived", "goal_view", "separator",
                    "kick_fallback", "chosen", "same_cycle_as", "type"):
        assert refused not in kinds, f"a hostile {refused} was accepted"
    # free text is accepted: it may only ever reach a comment or a string literal
    assert {"description", "meaning"} <= kinds <= {"description", "meaning", "goal_classifier", "cluster_classifier"}


def test_every_view_renders_the_same_statement_with_hostile_text(shipped: dict[str, Any],
                                                                 accepted: list[tuple]) -> None:
    benign = load_domain()
    hostile = build_domain(with_values(shipped, accepted, HOSTILE), PATH, "1")
    before = {v.name: v for v in views.render_all(benign)}
    after = {v.name: v for v in views.render_all(hostile)}
    assert set(before) == set(after) and len(after) >= 40
    for name, view in after.items():
        assert shape(views._statement(view)) == shape(views._statement(before[name])), name
        for line in view.sql.splitlines():  # the hostile text only ever stands in a comment
            assert "pylogmine_pwned" not in line or line.lstrip().startswith("--"), (name, line)


def test_the_renderer_refuses_a_raw_string() -> None:
    template = views._environment().from_string("select {{ x }} from t")
    assert template.render(x="plain_word_1") == "select plain_word_1 from t"
    assert template.render(x="t.col_1") == "select t.col_1 from t"  # a qualified name is inert too
    assert template.render(x=2.5) == "select 2.5 from t"
    for bad in ("a; drop table log", "x'", "1 -- c", "a\nb", "a..b", "a.", float("inf"), None):
        with pytest.raises(Exception, match="not SQL|finite"):
            template.render(x=bad)
    for bypass in ("safe", "e", "escape", "tojson", "replace('a', 'b')"):  # filters that would make Markup of text
        with pytest.raises(Exception, match="filter"):
            views._environment().from_string(f"-- {{{{ x | {bypass} }}}}\nselect 1").render(x="a\ndrop table log")
    quoted = views._environment().from_string("select {{ x | literal }} as {{ y | ident }}")
    sql = quoted.render(x=HOSTILE, y=HOSTILE)
    (statement,) = sqlglot.parse(sql, read="duckdb")
    assert statement.expressions[0].alias == HOSTILE and statement.expressions[0].this.this == HOSTILE


def test_a_view_that_puts_a_raw_string_into_sql_names_itself(tmp_path: Path) -> None:
    """The belief description went into a comment raw (a newline ended it); a template that forgot its filter
    is refused with the view's name, not rendered."""
    text = domain_path().read_text().replace('"Distance of the ball from the bottom outside line (line b)"',
                                             '"""two\nlines; drop table log"""')
    path = tmp_path / "d.toml"
    path.write_text(text)
    view = views.render("belief", load_domain(path))
    assert len(sqlglot.parse(view.sql, read="duckdb")) == 1
    assert "-- two lines; drop table log" in view.sql
    environment = views._environment()
    raw = environment.from_string("-- {{ b }}\nselect 1")
    with pytest.raises(Exception, match="not SQL"):
        raw.render(b="two\nlines")
    assert issubclass(ViewError, Exception)


def test_learning_names_reach_sql_quoted(shipped: dict[str, Any]) -> None:
    config = load_config(load_domain())
    spec = config.action("kick")
    hostile = type(spec)(name=spec.name, dataset=HOSTILE, tasks=spec.tasks, goal_view=None)
    import duckdb

    con = duckdb.connect()
    sql, _ = dataset_sql(con, hostile, config)
    (statement,) = sqlglot.parse(sql, read="duckdb")
    assert statement.find(exp.Table).name == HOSTILE


@pytest.mark.parametrize("edit, message", [
    ("[clustering.params.Ward]\nn_clusters = 4\nmemory = \"/tmp/cache\"", "clustering.params.Ward.memory: not a parameter"),
    ("[clustering.params.Ward]\nn_clusters = \"4\"", "clustering.params.Ward.n_clusters: must be an integer"),
    ("[clustering.params.DBSCAN]\neps = 4.5\nmin_samples = 512\nalgorithm = \"ball_tree\"\nleaf_size = 60\nn_jobs = 64",
     "clustering.params.DBSCAN.n_jobs: not a parameter"),
    ("[clustering.params.GaussianMixture]\nn_components = 5\ncovariance_type = \"../x\"",
     "covariance_type: must be one of full"),
])
def test_estimator_parameters_are_checked_against_an_allow_list(tmp_path: Path, edit: str, message: str) -> None:
    text = domain_path().read_text()
    table = edit.split("\n")[0]
    start = text.index(table)
    end = text.index("\n[", start + 1)
    path = tmp_path / "c.toml"
    path.write_text(text[:start] + edit + text[end:])
    with pytest.raises(DomainError, match=message) as error:
        load_domain(path)
    assert str(error.value).startswith(f"{path}: ") and "\n" not in str(error.value)


@pytest.mark.parametrize("old, new, message", [
    ('[actions.kick.learning]\n', '[actions.kick.learning]\ndataset = "kick_dataset; copy log to \'/tmp/x\'"\n',
     "actions.kick.learning: unknown key 'dataset'"),
    ('[actions.kick.learning]\ngoal_view = "kick_outcome"', '[actions.kick.learning]\ngoal_view = "kick_outcome g, log"',
     "actions.kick.learning.goal_view: the name of a view"),
    ('[clustering]\n', '[learning.actions.kick]\ntasks = []\n\n[clustering]\n',
     "learning.actions: an action's learning table is now"),
    ('min_sequence_length = 2', 'min_sequence_length = 2\nactions.kick = [{ column = "p1", scale = "power" }]',
     "symbols.actions: a symbol's parameters are now"),
    ('[actions.kick]\n', '[actions.kick]\nsymbol = "kick"\n', "actions.kick: unknown key 'symbol'"),
])
def test_table_names_and_old_layouts_are_refused(tmp_path: Path, old: str, new: str, message: str) -> None:
    text = domain_path().read_text()
    assert old in text
    path = tmp_path / "d.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(DomainError, match=message) as error:
        load_domain(path)
    assert str(error.value).startswith(f"{path}: ") and "\n" not in str(error.value)
