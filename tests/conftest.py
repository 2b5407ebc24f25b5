"""Shared fixtures: the read-only match logs beside the checkout, databases built from them once, and a small
generated league for tests that need no real log.

Marks (registered in pyproject.toml): `real` for a test that reads ../shared/data (found from its fixtures and
its own code: see `_reads_real_data`), skipped with the reason when that folder is absent; `slow` for the tests
of SLOW_MODULES; `core` for every other test. `pytest -m core` is the quick loop; `pytest -m "not real"` runs
on a checkout without the data.
"""

from __future__ import annotations

import inspect
import types
from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
ROBOCUP = SHARED_DATA / "robocup"
FULL_MATCH = ROBOCUP / "full" / "20261212192240-HELIOS_base_2-vs-HeliosB_1"
#: 277 cycles of a real match in which only the left team connected: the shortest built database with sequences
SHORT_MATCH = ROBOCUP / "real" / "20200428141309-HELIOS_base_2-vs-null"

#: names by which a test or fixture reaches ../shared/data
REAL_DATA_NAMES = ("SHARED_DATA", "ROBOCUP", "FULL_MATCH", "SHORT_MATCH", "shared_data", "full_match_db",
                   "short_match_db", "features_con")
#: modules whose tests run a whole pipeline or many fits (minutes of CPU on a shared machine)
SLOW_MODULES = {"test_demo", "test_learn_real"}


def _names(code: types.CodeType) -> set[str]:
    """Every global name a function's code (and the functions and comprehensions inside it) refers to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _names(const)
    return names


def _is_real(value: object) -> bool:
    if isinstance(value, (str, Path)):
        try:
            return Path(value).resolve().is_relative_to(SHARED_DATA.resolve())
        except (OSError, ValueError):
            return False
    if isinstance(value, (list, tuple, set, frozenset)):
        return any(_is_real(v) for v in value)
    if isinstance(value, dict):
        return any(_is_real(v) for v in value.values())
    return False


def _reaches(function: object, seen: set[int]) -> bool:
    """Whether a function, or a module-level function or value it names, reaches the shared data folder."""
    code = getattr(function, "__code__", None)
    if code is None or id(code) in seen:
        return False
    seen.add(id(code))
    space = getattr(function, "__globals__", {})
    for name in _names(code):
        if name in REAL_DATA_NAMES:
            return True
        value = space.get(name)
        if _is_real(value) or (inspect.isfunction(value) and _reaches(value, seen)):
            return True
    return False


def _reads_real_data(item: pytest.Item) -> bool:
    """Whether the test, or a fixture it uses (directly or through other fixtures), reaches the shared data:
    a real-data fixture, one of its names, or a module-level path inside the folder (followed through the
    module's helper functions)."""
    if any(name in REAL_DATA_NAMES for name in getattr(item, "fixturenames", ())):
        return True
    if _is_real(getattr(getattr(item, "callspec", None), "params", {})):
        return True
    functions = [getattr(item, "function", None)]
    info = getattr(item, "_fixtureinfo", None)
    if info is not None:
        functions += [d.func for defs in info.name2fixturedefs.values() for d in defs]
    seen: set[int] = set()
    return any(_reaches(f, seen) for f in functions if f is not None)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    missing = not SHARED_DATA.is_dir()
    skip = pytest.mark.skip(reason=f"needs the shared match logs in {SHARED_DATA} (not present)")
    for item in items:
        if _reads_real_data(item):
            item.add_marker(pytest.mark.real)
            if missing:
                item.add_marker(skip)
        if item.module is not None and item.module.__name__.rpartition(".")[2] in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)
        if not any(item.iter_markers("real")) and not any(item.iter_markers("slow")):
            item.add_marker(pytest.mark.core)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    if not SHARED_DATA.is_dir():
        pytest.skip(f"needs the shared match logs in {SHARED_DATA} (not present)")
    return SHARED_DATA


@pytest.fixture(scope="session")
def synthetic_league(tmp_path_factory: pytest.TempPathFactory):
    """A small generated league (pylogmine.synth, seed 0): two 1200-cycle matches between two planted policies,
    ULG6 then ULG5 with sides swapped, each an rcg, an rcl and its truth file. For tests that need a real-looking
    match but no real log; read-only (copy before changing)."""
    from pylogmine.synth.league import generate_league

    return generate_league(tmp_path_factory.mktemp("synthetic_league"), n_matches=2, seed=0, cycles=1200)


@pytest.fixture(scope="session")
def synthetic_league_db(synthetic_league, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """synthetic_league ingested into one database (raw tables only). Open it read-only, or copy it."""
    import pylogmine

    path = tmp_path_factory.mktemp("synthetic_db") / "league.duckdb"
    with pylogmine.open(path) as ws:
        ws.ingest([f for m in synthetic_league for f in (m.rcg, m.rcl)])
    return path


@pytest.fixture()
def league_db(synthetic_league_db: Path, tmp_path: Path) -> Path:
    """A private copy of the generated league's database, for a test that writes to it."""
    import shutil

    path = tmp_path / "league.duckdb"
    shutil.copy(synthetic_league_db, path)
    return path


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
def short_match_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """SHORT_MATCH (rcg + rcl) ingested and every view built, once per test session (~20 s of CPU).

    Tests open it read-only or copy it; never write to it.
    """
    if not SHORT_MATCH.with_suffix(".rcg.gz").is_file():
        pytest.skip(f"the real match {SHORT_MATCH.name} is not in the shared data folder")
    import pylogmine

    path = tmp_path_factory.mktemp("short") / "short.duckdb"
    with pylogmine.open(path) as ws:
        ws.ingest([SHORT_MATCH.with_suffix(".rcg.gz"), SHORT_MATCH.with_suffix(".rcl.gz")])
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
