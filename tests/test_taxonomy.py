"""Action symbols and their taxonomy (sql/sequences/action_symbol, taxonomy_edge, taxonomy_closure).

The symbolisation is checked three ways: on hand-made commands whose labels are worked out here (ties, defaults,
missing parameters, segments, the executed filter), against the fixture of ../shared/data/sequences (the same
match's symbols written by an independent implementation, which the domain's levels must reproduce exactly), and
structurally on a real match (every edge coarsens one parameter by one level, the closure is a DAG's).
"""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

import duckdb
import pytest

import pylogmine
from pylogmine.domain import DomainError, load_domain
from pylogmine.sequences.from_database import export_connection
from pylogmine.sequences.formats import find_cycle
from pylogmine.sequences.session import render_with
from pylogmine.resources import domains_dir

FULL_RCL = "robocup/full/20261212192240-HELIOS_base_2-vs-HeliosB_1.rcl.gz"


def domain_file(tmp_path: Path, drop: str | None = None, replace: tuple[str, str] | None = None) -> Path:
    """A copy of the shipped domain file with one table ([drop] up to the next blank line) dropped or one string
    replaced."""
    text = (domains_dir() / "robocup.toml").read_text()
    if drop is not None:
        start = text.index(f"\n[{drop}]\n")
        end = text.index("\n\n", start + 1)
        text = text[:start] + text[end:]
    if replace is not None:
        assert replace[0] in text
        text = text.replace(*replace)
    path = tmp_path / "domain.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def hh_rcl_db(shared_data: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The fixture's match from its rcl alone (no rcg, so every logged command counts, as in the fixture)."""
    folder = tmp_path_factory.mktemp("hh")
    rcl = folder / Path(FULL_RCL).name
    shutil.copy(shared_data / FULL_RCL, rcl)
    path = folder / "hh.duckdb"
    with pylogmine.open(path) as ws:
        ws.ingest([rcl])
    return path


def _symbols(rows: list[tuple], referee_lines: list[int] = (), playmode_cycles: list[int] = ()) -> list[tuple]:
    """Run action_symbol over hand-made executed_action rows (action, p1, p2, executed, line_no, cycle)."""
    con = duckdb.connect()
    con.execute(
        "create table ea (log_id varchar, line_no integer, cmd_index integer, cycle integer, stopped integer, "
        "team varchar, side varchar, unum integer, action varchar, p1 double, p2 double, executed boolean)"
    )
    for action, p1, p2, executed, line_no, cycle in rows:
        con.execute("insert into ea values ('m', ?, 0, ?, 0, 'A', 'l', 7, ?, ?, ?, ?)",
                    [line_no, cycle, action, p1, p2, executed])
    con.execute("create table re as select 'm' as log_id, unnest(?::integer[]) as line_no, 0 as cycle",
                [list(referee_lines)])
    con.execute("create table te as select 'm' as log_id, unnest(?::integer[]) as cycle, 'playmode' as kind, "
                "unnest(?::integer[]) as line_no", [list(playmode_cycles), list(range(len(playmode_cycles)))])
    sql = render_with("action_symbol", load_domain(), {"executed_action": "ea", "referee_event": "re",
                                                        "team_event": "te"})
    return con.execute(
        f"select segment_id, seq_no, symbol, p1_levels, p2_levels from ({sql}) order by line_no"
    ).fetchall()


def test_labels_at_every_level() -> None:
    rows = _symbols([
        ("kick", 75.0, 120.0, None, 1, 1),     # thesis 7.1: kick#75#120 -> High, Backward & Right
        ("dash", 45.0, -75.0, None, 2, 2),     # ties go to the even multiple: 45 -> 40, -75 / 30 = -2.5 -> -60 = 300
        ("dash", 100.0, None, None, 3, 3),     # the direction defaults to 0
        ("dash", -30.0, 15.0, None, 4, 4),     # a backward dash; 15 / 30 = 0.5 -> 0, but raw 15 is to the right
        ("turn", -170.0, None, None, 5, 5),    # -170 rounds to -180 = 180, backward left
        ("turn_neck", 0.0, None, None, 6, 6),
        ("kick", 99.0, 0.0, None, 7, 7),       # 99 rounds to 100 but is High, not MAX (levels read the raw value)
        ("move", -14.0, 26.0, None, 8, 8),
    ])
    assert rows == [
        (0, 1, "kick#80#120", ["80", "High", "?"], ["120", "BwdR", "?"]),
        (0, 2, "dash#40#300", ["40", "Med", "?"], ["300", "FwdL", "?"]),
        (0, 3, "dash#100#0", ["100", "MAX", "?"], ["0", "FwdR", "?"]),
        (0, 4, "dash#-30#0", ["-30", "Back", "?"], ["0", "FwdR", "?"]),
        (0, 5, "turn#180", ["180", "BwdL", "?"], None),
        (0, 6, "turn_neck#0", ["0", "FwdR", "?"], None),
        (0, 7, "kick#100#0", ["100", "High", "?"], ["0", "FwdR", "?"]),
        (0, 8, "move#-10#30", ["-10", "?"], ["30", "?"]),
    ]


def test_segments_executed_and_missing_parameters() -> None:
    rows = _symbols(
        [
            ("turn", 0.0, None, True, 1, 1),
            ("turn", 30.0, None, False, 2, 1),   # not executed: left out
            ("kick", 50.0, None, None, 3, 2),    # a kick without direction has no symbol
            ("turn", 60.0, None, True, 5, 3),    # after the referee line 4: next segment
            ("turn", 45.0, None, None, 10, 9),   # execution unknown (after the last show) in a match whose other
                                                 # commands have it: left out (NULL is executed only without an rcg)
            ("say", 1.0, None, True, 6, 3),      # not a body command
            ("turn", 90.0, None, True, 8, 9),    # after referee line 7
            ("turn", 120.0, None, True, 9, 9),
        ],
        referee_lines=[4, 7],
        playmode_cycles=[5],                     # ignored: the log has referee lines
    )
    assert [(seg, seq, sym) for seg, seq, sym, _, _ in rows] == [
        (0, 1, "turn#0"), (1, 1, "turn#60"), (2, 1, "turn#90"), (2, 2, "turn#120"),
    ]


def test_playmode_changes_split_when_there_are_no_referee_lines() -> None:
    rows = _symbols(
        [("turn", 0.0, None, None, 1, 1), ("turn", 0.0, None, None, 2, 5), ("turn", 0.0, None, None, 3, 6)],
        playmode_cycles=[5],
    )
    assert [(seg, seq) for seg, seq, _, _, _ in rows] == [(0, 1), (1, 1), (1, 2)]


def test_level_expressions_are_checked(tmp_path: Path) -> None:
    bad = domain_file(tmp_path, replace=('    "cast(10 * round(v / 10) as integer)",',
                                         '    "(select 1 from read_csv(\'/etc/passwd\'))",'))
    with pytest.raises(DomainError, match="taxonomy.scales.position"):
        load_domain(bad)
    unknown = domain_file(tmp_path, replace=('angle = false, scale = "position" },', 'angle = false, scale = "metres" },'))
    with pytest.raises(DomainError, match="scale 'metres' is not in taxonomy.scales"):
        load_domain(unknown)


def test_export_reproduces_the_fixture(hh_rcl_db: Path, shared_data: Path, tmp_path: Path) -> None:
    # the fixture leaves out move; everything else is the shipped domain's symbolisation
    with pylogmine.open(hh_rcl_db, domain=domain_file(tmp_path, drop="actions.move")) as ws:
        written = export_connection(ws.con, ws.domain, tmp_path / "hh")
    folder = shared_data / "sequences"
    expected_seq = gzip.decompress((folder / "hh.seq.gz").read_bytes()).decode().splitlines()
    expected_tax = gzip.decompress((folder / "hh.tax.gz").read_bytes()).decode().splitlines()
    assert (written.n_sequences, written.n_items, written.n_edges) == (2002, 293825, 1008)
    assert sorted(written.seq_path.read_text().splitlines()) == sorted(expected_seq)
    assert sorted(written.tax_path.read_text().splitlines()) == sorted(expected_tax)


def test_taxonomy_structure(hh_rcl_db: Path) -> None:
    with pylogmine.open(hh_rcl_db) as ws:
        ws.build_views(["taxonomy_closure"])
        edges = ws.sql("select child, parent from taxonomy_edge").itertuples(index=False)
        closure = ws.sql("select item, ancestor, distance from taxonomy_closure")
        symbols = set(ws.sql("select distinct symbol from action_symbol")["symbol"])
    edges = list(edges)
    for child, parent in edges:
        c, p = child.split("#"), parent.split("#")
        assert c[0] == p[0] and len(c) == len(p)
        assert sum(a != b for a, b in zip(c, p)) == 1, (child, parent)
    names = sorted({n for e in edges for n in e})
    ids = {n: i for i, n in enumerate(names)}
    assert find_cycle([(ids[c], ids[p]) for c, p in edges]) is None
    # every logged symbol reaches its action's root, at one step per level of each parameter
    root = {r.item: r.distance for r in closure.itertuples() if set(r.ancestor.split("#")[1:]) == {"?"}}
    assert symbols <= set(root)
    for symbol in symbols:
        action, *params = symbol.split("#")
        expected = {"move": 1}.get(action, 2) * len(params)
        assert root[symbol] == expected, symbol
    # the closure holds every node with itself at distance 0, and two-parent symbols exist (a DAG, not a tree)
    assert set(closure[closure["distance"] == 0]["item"]) == set(names)
    parents: dict[str, int] = {}
    for child, _ in edges:
        parents[child] = parents.get(child, 0) + 1
    assert parents["kick#0#0"] == 3   # kick#Low#0, kick#0#FwdL and kick#0#FwdR
