"""Database mode: `mine --db`, `export-sequences`, Workspace.mine, and the real 2018 log's figures (README)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import pylogmine
from pylogmine.sequences.counting import MiningParams
from pylogmine.sequences.formats import InputError, read_patterns
from pylogmine.sequences.from_database import export_connection, mine_connection
from pylogmine.sequences.from_files import mine_files

REAL_2018 = "robocup/real/20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz"
SMALL = "robocup/real/20200428141309-HELIOS_base_2-vs-null"


@pytest.fixture(scope="module")
def real_2018_db(shared_data: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("r2018") / "r2018.duckdb"
    with pylogmine.open(path) as ws:
        ws.ingest([shared_data / REAL_2018])
    return path


def test_real_2018_figures(real_2018_db: Path, tmp_path: Path) -> None:
    """The figures README.md's "Sequence counting figures" section reports, database and file mode alike."""
    copy = tmp_path / "r2018.duckdb"
    shutil.copy(real_2018_db, copy)
    with pylogmine.open(copy) as ws:
        written = export_connection(ws.con, ws.domain, tmp_path / "r2018")
        run = mine_connection(ws.con, ws.domain, MiningParams(100, 1, 3))
        stored = ws.sql("select * from pattern_run where run_id = ?", [run.run_id]).iloc[0]
        in_table = ws.sql("select count(*) as n from pattern where run_id = ?", [run.run_id])["n"][0]
    assert (written.n_sequences, written.n_items, written.n_edges) == (1891, 303380, 8704)
    assert (run.stats.n_sequences, run.stats.n_items, run.stats.n_nodes) == (1891, 303380, 5077)
    assert run.stats.patterns_by_length == {2: 6327, 3: 83574}
    assert stored["n_patterns"] == in_table == 89901
    assert (stored["min_support"], stored["gap"], stored["max_len"]) == (100, 1, 3)

    top = run.patterns.iloc[0]
    assert (top["pattern"], top["support"]) == ("turn#? turn_neck#?", 1876)
    assert (written.seq_path.read_text().count("\n"), written.tax_path.read_text().count("\n")) == (1891, 8704)


def test_team_selection_and_levels(real_2018_db: Path, tmp_path: Path) -> None:
    copy = tmp_path / "r2018.duckdb"
    shutil.copy(real_2018_db, copy)
    with pylogmine.open(copy) as ws:
        exported = export_connection(ws.con, ws.domain, tmp_path / "mt", team="MT2018")
        frame = ws.mine(200, gap=0, max_len=2, team="MT2018")
        runs = ws.sql("select run_id, team, n_sequences from pattern_run order by run_id")
        leftovers = ws.sql("select table_name from duckdb_tables() where starts_with(table_name, '_mine')")
    assert leftovers.empty, "counting leaves no work tables in the user's session"
    sizes = [exported.n_sequences]
    assert 0 < sizes[0] < 1891
    assert runs["team"].tolist() == ["MT2018"] and runs["n_sequences"][0] == sizes[0]
    assert not frame.empty and (frame["length"] == 2).all() and (frame["support"] >= 200).all()
    assert frame["support"].max() <= sizes[0]
    # levels: coarsening steps from a logged symbol, so turn#? is 3 above turn#0 (FwdR, Fwd, ?), a logged symbol 0
    by_pattern = dict(zip(frame["pattern"], frame["levels"].map(list)))
    general = next(p for p in by_pattern if p.split(" ")[0] == "turn#?")
    assert by_pattern[general][0] == 3
    assert all(len(levels) == 2 for levels in by_pattern.values())
    coarse = ("?", "Fwd", "Bwd", "Back", "Low", "Medium", "High", "MAX")
    ground = [p for p in by_pattern if not any(part in p for part in coarse)]
    assert ground and all(by_pattern[p] == [0, 0] for p in ground)


def test_executed_commands_only_when_there_is_a_game_record(full_match_db: Path, tmp_path: Path) -> None:
    with pylogmine.open(full_match_db) as ws:
        kept, body, executed = ws.sql(
            """
            select
                (select count(*) from action_symbol),
                count(*),
                count(*) filter (where executed),
            from executed_action
            where action in ('dash', 'kick', 'turn', 'tackle', 'catch', 'move', 'turn_neck')
            """
        ).iloc[0]
    # a game record tells which commands ran (12 of this match's were not); the rcl alone keeps all 293,940
    assert kept == executed < body


def test_cli_database_mode(shared_data: Path, tmp_path: Path) -> None:
    db = tmp_path / "small.duckdb"
    with pylogmine.open(db) as ws:
        ws.ingest([shared_data / f"{SMALL}.rcl.gz"])
    prefix = tmp_path / "small"
    run = subprocess.run(
        [sys.executable, "-m", "pylogmine", "export-sequences", "--db", str(db), "--prefix", str(prefix)],
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stderr
    out_db = tmp_path / "db.tsv"
    run = subprocess.run(
        [sys.executable, "-m", "pylogmine", "mine", "--db", str(db), "--min-support", "20", "--gap", "1",
         "--max-len", "3", "--patterns", str(out_db)],
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "table pattern, run_id 1" in run.stderr
    files = mine_files(prefix.with_suffix(".seq"), prefix.with_suffix(".tax"), MiningParams(20, 1, 3))
    assert read_patterns(out_db) == list(zip(files.patterns["pattern"], files.patterns["support"]))
    assert len(files.patterns) > 100

    with pylogmine.open(db) as ws:
        with pytest.raises(InputError, match="team 'Nobody' has no action sequences.*teams: HELIOS_base"):
            ws.mine(10, team="Nobody")
        assert ws.sql("select table_name from duckdb_tables() where starts_with(table_name, '_mine')").empty

    both = subprocess.run(
        [sys.executable, "-m", "pylogmine", "mine", "--db", str(db), "--sequences", str(prefix.with_suffix(".seq")),
         "--min-support", "5"],
        capture_output=True, text=True, timeout=120,
    )
    assert both.returncode == 1 and "either --sequences and --taxonomy" in both.stderr
