"""Shared fixtures: the read-only match logs beside the checkout, and databases built from them once."""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
ROBOCUP = SHARED_DATA / "robocup"
FULL_MATCH = ROBOCUP / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    if not SHARED_DATA.is_dir():
        raise RuntimeError(f"the shared data folder {SHARED_DATA} is missing")
    return SHARED_DATA


@pytest.fixture(scope="session")
def full_match_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A database holding the first full match (rcg ULG6 + rcl), ingested once per test session.

    Tests open it read-only or copy it; never write to it.
    """
    import pylogmine

    path = tmp_path_factory.mktemp("full") / "full.duckdb"
    with pylogmine.open(path) as ws:
        ws.ingest([FULL_MATCH.with_suffix(".rcg.gz"), FULL_MATCH.with_suffix(".rcl.gz")])
        ws.build_views()
    return path


@pytest.fixture(scope="session")
def features_con(full_match_db: Path, tmp_path_factory: pytest.TempPathFactory):
    """A connection to a copy of full_match_db with the feature chain (perception, agent_view, belief, the datasets)
    materialised once per session as temp tables shadowing the views, so feature tests query tables, not views."""
    import shutil

    import duckdb

    from pylogmine.build import materialize

    path = tmp_path_factory.mktemp("features") / "features.duckdb"
    shutil.copy(full_match_db, path)
    con = duckdb.connect(str(path))
    materialize(con)
    yield con
    con.close()
