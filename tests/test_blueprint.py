"""The *_dataset views are one blueprint (sql/datasets/{action}_dataset.sql) rendered per learned action."""

from __future__ import annotations

import shutil
from pathlib import Path

import duckdb

from pylogmine import views
from pylogmine.build import create_views
from pylogmine.domain import DATASET_IDENTITY_COLUMNS, domain_path, load_domain
from pylogmine.resources import sql_dir

LEARNED = ["kick", "tackle", "dash", "turn", "turn_neck"]


def test_one_file_gives_the_five_dataset_views() -> None:
    domain = load_domain()
    assert list(domain.learned_actions) == LEARNED
    datasets = {name: f for name, f in views.catalog(domain).items() if name.endswith("_dataset") and f.action}
    assert sorted(datasets) == sorted(f"{a}_dataset" for a in LEARNED)
    assert {f.path for f in datasets.values()} == {sql_dir() / "datasets" / "{action}_dataset.sql"}
    assert not any(p.name.endswith("_dataset.sql") and "{" not in p.name for p in (sql_dir() / "datasets").iterdir())
    tackle = views.render("tackle_dataset", domain).sql
    assert tackle.splitlines()[0].startswith("-- tackle_dataset: one row per executed tackle: ")
    assert "where action = 'tackle'" in tackle and "p1_sin" in tackle


def test_a_new_action_in_the_domain_file_gets_its_dataset(full_match_db: Path, tmp_path: Path) -> None:
    text = domain_path().read_text().replace(
        "\n[actions.move]\n",
        '\n[actions.catch.learning]\ntasks = [{ name = "p1", targets = ["p1"], kind = "regression" }]\n'
        "\n[actions.move]\n",
    )
    path = tmp_path / "catch.toml"
    path.write_text(text)
    domain = load_domain(path)
    assert "catch_dataset" in views.catalog(domain) and "catch_dataset" not in views.catalog(load_domain())
    copy = tmp_path / "m.duckdb"
    shutil.copy(full_match_db, copy)
    con = duckdb.connect(str(copy))
    create_views(con, domain)
    columns = [row[0] for row in con.execute("describe catch_dataset").fetchall()]
    assert columns[: len(DATASET_IDENTITY_COLUMNS) + 5] == [
        *DATASET_IDENTITY_COLUMNS, "p1", "p1_mirror", "p1_sign", "p1_sin", "p1_cos"]
    targets, executed = con.execute(
        """
        select
            (select count(*) from action_target where action = 'catch'),
            (select count(*) from executed_action where action = 'catch' and executed)
        """
    ).fetchone()
    assert targets == executed > 0
    con.close()
