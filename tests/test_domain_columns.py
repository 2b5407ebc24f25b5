"""The column lists beside the views (sql/**/<view>.columns.toml) name columns the views really have.

The domain loader accepts an expression only over a list's names, so a list that promised a column its view
lacks would let a domain file pass the check and then fail in DuckDB; this test fails first.
"""

from __future__ import annotations

import sys

import duckdb

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from pylogmine import views
from pylogmine.domain import columns_for, landmark_columns, load_domain
from pylogmine.domain.columns import USES, column_files


def test_every_list_sits_beside_its_view_and_every_use_has_one() -> None:
    files = column_files()
    catalog = views.catalog()
    assert set(files) == {view for view, _ in USES.values()}
    for view, path in files.items():
        assert path.parent == catalog[view].path.parent, (view, path)
        tables = tomllib.loads(path.read_text())
        assert tables and all(isinstance(t, dict) and t for t in tables.values()), path
    for use in USES:
        assert len(columns_for(use)) >= 1


def test_every_listed_column_is_in_describe_of_its_view(features_con: duckdb.DuckDBPyConnection) -> None:
    for view, path in column_files().items():
        described = {row[0] for row in features_con.execute(f"describe {view}").fetchall()}
        for table, columns in tomllib.loads(path.read_text()).items():
            missing = set(columns) - described
            assert not missing, f"{path.name} [{table}] lists {sorted(missing)}, which {view} lacks"
    # the landmark columns a belief may also read are computed in belief_context from the domain file
    described = {row[0] for row in features_con.execute("describe belief_context").fetchall()}
    assert set(landmark_columns(load_domain())) <= described
