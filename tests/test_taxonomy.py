"""Action symbols and their taxonomy (sql/sequences/action_symbol, taxonomy_edge, taxonomy_closure).

The symbolisation is checked three ways: on hand-made commands whose labels are worked out here (ties, defaults,
missing parameters, segments, the executed filter), against the fixture of ../shared/data/sequences (the same
match's symbols written by an independent implementation, which the domain's levels must reproduce exactly), and
structurally on a real match (every edge coarsens one parameter by one level, the closure is a DAG's).
"""

from __future__ import annotations

import gzip
import math
import shutil
from pathlib import Path

import duckdb
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pylogmine
from pylogmine.domain import DomainError, load_domain
from pylogmine.sequences.from_database import export_connection
from pylogmine.sequences.formats import find_cycle
from pylogmine.domain.scales import parse_scale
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
        ("kick", 75.0, 120.0, None, 1, 1),     # thesis 7.1: kick#75#120 -> High, Backward & Right, Backward
        ("dash", 45.0, -75.0, None, 2, 2),     # -75 degrees is 285: forward left
        ("dash", 100.0, None, None, 3, 3),     # the direction defaults to 0; 100 alone is MAX
        ("dash", -30.0, 15.0, None, 4, 4),     # a backward dash
        ("turn", -170.0, None, None, 5, 5),    # -170 is 190: backward left
        ("turn_neck", -0.5, None, None, 6, 6),  # floor of 359.5: forward left, not forward right
        ("kick", 99.9, -90.0, None, 7, 7),     # 99.9 is High (floor 99); -90 is 270, forward left
        ("move", -14.0, 26.0, None, 8, 8),     # floor at 10 m
        ("turn", 180.0, None, None, 9, 9),     # 180 and -180 are both backward left
        ("turn", -180.0, None, None, 10, 10),
        ("kick", 150.0, -1e-15, None, 11, 11),  # clamped to the server's 100; a tiny negative angle wraps to 0
        ("dash", -100.5, 90.0, None, 12, 12),  # clamped to -100; 90 starts backward right
    ])
    assert rows == [
        (0, 1, "kick#75#120", ["75", "High", "?"], ["120", "BwdR", "Bwd", "?"]),
        (0, 2, "dash#45#285", ["45", "Medium", "?"], ["285", "FwdL", "Fwd", "?"]),
        (0, 3, "dash#100#0", ["100", "MAX", "?"], ["0", "FwdR", "Fwd", "?"]),
        (0, 4, "dash#-30#15", ["-30", "Back", "?"], ["15", "FwdR", "Fwd", "?"]),
        (0, 5, "turn#190", ["190", "BwdL", "Bwd", "?"], None),
        (0, 6, "turn_neck#359", ["359", "FwdL", "Fwd", "?"], None),
        (0, 7, "kick#99#270", ["99", "High", "?"], ["270", "FwdL", "Fwd", "?"]),
        (0, 8, "move#-20#20", ["-20", "?"], ["20", "?"]),
        (0, 9, "turn#180", ["180", "BwdL", "Bwd", "?"], None),
        (0, 10, "turn#180", ["180", "BwdL", "Bwd", "?"], None),
        (0, 11, "kick#100#0", ["100", "MAX", "?"], ["0", "FwdR", "Fwd", "?"]),
        (0, 12, "dash#-100#90", ["-100", "Back", "?"], ["90", "BwdR", "Bwd", "?"]),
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


ANGLE_LEVELS = """levels = [
    { FwdR = [0, 90], BwdR = [90, 180], BwdL = [180, 270], FwdL = [270, 360] },
    { Fwd = ["FwdR", "FwdL"], Bwd = ["BwdR", "BwdL"] },
]"""


def test_scales_that_do_not_nest_are_refused(tmp_path: Path) -> None:
    # octants, then thirds: 120 is no octant boundary, so the octant [90, 135) straddles two thirds
    thirds = domain_file(tmp_path, replace=(ANGLE_LEVELS, """levels = [
    { O1 = [0, 45], O2 = [45, 90], O3 = [90, 135], O4 = [135, 180], O5 = [180, 225], O6 = [225, 270], O7 = [270, 315], O8 = [315, 360] },
    { T1 = [0, 120], T2 = [120, 240], T3 = [240, 360] },
]"""))
    with pytest.raises(DomainError) as caught:
        load_domain(thirds)
    assert str(caught.value) == (
        f"{thirds}: taxonomy.scales.angle: level 2 does not nest in level 1: the values 90 and 120 are both in "
        "'O3' of level 1 but in 'T1' and 'T2' of level 2"
    )
    # a union level that puts one class below into two classes, or forgets one
    twice = domain_file(tmp_path, replace=('Bwd = ["BwdR", "BwdL"]', 'Bwd = ["BwdR", "BwdL", "FwdL"]'))
    with pytest.raises(DomainError, match="taxonomy.scales.angle.levels.2.: the levels do not nest: 'FwdL'"):
        load_domain(twice)
    forgot = domain_file(tmp_path, replace=('Bwd = ["BwdR", "BwdL"]', 'Bwd = ["BwdR"]'))
    with pytest.raises(DomainError, match="'BwdL' of the level below is in no class"):
        load_domain(forgot)
    # a gap and an overlap in the value range, each named by a value
    gap = domain_file(tmp_path, replace=("Medium = [33, 66]", "Medium = [34, 66]"))
    with pytest.raises(DomainError, match=r"taxonomy.scales.power.levels\[1\]: the value 33 is in no class"):
        load_domain(gap)
    overlap = domain_file(tmp_path, replace=("Medium = [33, 66]", "Medium = [30, 66]"))
    with pytest.raises(DomainError, match="the value 30 is in two classes, 'Low' and 'Medium'"):
        load_domain(overlap)


def test_scale_entries_are_checked(tmp_path: Path) -> None:
    hostile = domain_file(tmp_path, replace=("MAX = 100", "\"MAX'); drop table x; --\" = 100"))
    with pytest.raises(DomainError, match="class label .* must start with a letter"):
        load_domain(hostile)
    numeric = domain_file(tmp_path, replace=("Low = [0, 33]", "\"33\" = [0, 33]"))
    with pytest.raises(DomainError, match="class label '33' must start with a letter"):
        load_domain(numeric)
    huge = domain_file(tmp_path, replace=("range = [-60, 60]\nresolution = 10", "range = [-60, 60]\nresolution = 1e-9"))
    with pytest.raises(DomainError, match="taxonomy.scales.position.resolution: .* finest bins"):
        load_domain(huge)
    unknown = domain_file(tmp_path, replace=('angle = false, scale = "position" },', 'angle = false, scale = "metres" },'))
    with pytest.raises(DomainError, match="scale 'metres' is not in taxonomy.scales"):
        load_domain(unknown)


def _fixture_label(value: float, scale: str) -> str:
    """The fixture's own finest levels (its README): nearest 10, or nearest 30 degrees as 0..330, ties to even."""
    if scale == "power":
        return str(int(round(value / 10)) * 10)
    return str(int(round(value / 30)) * 30 % 360)


def test_export_reproduces_the_fixture(hh_rcl_db: Path, shared_data: Path, tmp_path: Path) -> None:
    # the fixture leaves out move and labels the parameters its own way (nearest 10 / 30): the sequences must be the
    # same commands in the same order, which the raw values behind each exported item, relabelled, show
    with pylogmine.open(hh_rcl_db, domain=domain_file(tmp_path, drop="actions.move")) as ws:
        written = export_connection(ws.con, ws.domain, tmp_path / "hh")
        raw = ws.con.execute(
            "select dense_rank() over (order by log_id, segment_id, side, unum) as sid, action, p1, coalesce(p2, 0.0) "
            "from action_symbol where sequence_length >= 2 order by sid, seq_no"
        ).fetchall()
    scales = {"dash": ["power", "angle"], "kick": ["power", "angle"]}
    relabelled: dict[int, list[str]] = {}
    for sid, action, p1, p2 in raw:
        params = [_fixture_label(v, scale) for v, scale in zip((p1, p2), scales.get(action, ["angle"]))]
        relabelled.setdefault(sid, []).append("#".join([action, *params]))
    expected_seq = gzip.decompress((shared_data / "sequences" / "hh.seq.gz").read_bytes()).decode().splitlines()
    assert (written.n_sequences, written.n_items) == (2002, 293825)
    assert sorted(" ".join(items) for items in relabelled.values()) == sorted(expected_seq)
    # and the exported file holds those sequences under the domain's own labels
    lines = written.seq_path.read_text().splitlines()
    assert [[item.split("#")[0] for item in line.split(" ")] for line in lines] == [
        [item.split("#")[0] for item in relabelled[sid]] for sid in sorted(relabelled)
    ]


def test_taxonomy_structure(hh_rcl_db: Path) -> None:
    with pylogmine.open(hh_rcl_db) as ws:
        ws.build_views(["taxonomy_closure"])
        edges = ws.sql("select child, parent from taxonomy_edge").itertuples(index=False)
        closure = ws.sql("select item, ancestor, distance from taxonomy_closure")
        symbols = set(ws.sql("select distinct symbol from action_symbol")["symbol"])
    edges = list(edges)
    on_parameter: dict[tuple[str, int], list[str]] = {}
    for child, parent in edges:
        c, p = child.split("#"), parent.split("#")
        assert c[0] == p[0] and len(c) == len(p)
        changed = [i for i, (a, b) in enumerate(zip(c, p)) if a != b]
        assert len(changed) == 1, (child, parent)
        on_parameter.setdefault((child, changed[0]), []).append(parent)
    # the levels nest: no node has two parents on the same parameter (the old kick#0#0 had kick#0#FwdL and FwdR)
    assert {k: v for k, v in on_parameter.items() if len(v) > 1} == {}
    names = sorted({n for e in edges for n in e})
    ids = {n: i for i, n in enumerate(names)}
    assert find_cycle([(ids[c], ids[p]) for c, p in edges]) is None
    # every logged symbol reaches its action's root at one step per level: power 2 (Low, ?), angle 3 (FwdR, Fwd,
    # ?), position 1 (?)
    root = {r.item: r.distance for r in closure.itertuples() if set(r.ancestor.split("#")[1:]) == {"?"}}
    assert symbols <= set(root)
    steps = {"dash": 5, "kick": 5, "move": 2, "turn": 3, "turn_neck": 3, "tackle": 3, "catch": 3}
    for symbol in symbols:
        assert root[symbol] == steps[symbol.split("#")[0]], symbol
    assert set(closure[closure["distance"] == 0]["item"]) == set(names)
    # each parameter generalises on its own, so a leaf with two parameters has two parents (a DAG, not a tree)
    parents: dict[str, int] = {}
    for child, _ in edges:
        parents[child] = parents.get(child, 0) + 1
    kicks = [s for s in symbols if s.startswith("kick#")]
    assert kicks and all(parents[s] == 2 for s in kicks)


# The thesis' classes (7.1, Fig. 7-1) written out on the raw value, apart from the domain file and its SQL: power is
# clamped to the server's [-100, 100], a direction taken modulo 360.
def _power_classes(v: float) -> dict[str, bool]:
    v = min(max(v, -100.0), 100.0)
    return {str(math.floor(v)): True, "Back": v < 0, "Low": 0 <= v < 33, "Medium": 33 <= v < 66,
            "High": 66 <= v < 100, "MAX": v == 100, "?": True}


def _angle_classes(v: float) -> dict[str, bool]:
    a = v % 360.0
    a = 0.0 if a >= 360.0 else a
    return {str(math.floor(a)): True, "FwdR": a < 90, "BwdR": 90 <= a < 180, "BwdL": 180 <= a < 270,
            "FwdL": 270 <= a, "Fwd": a < 90 or a >= 270, "Bwd": 90 <= a < 270, "?": True}


def _contains(classes: dict[str, bool], label: str) -> bool:
    """Is the value in the class `label` (a finest label not in `classes` is another bin)?"""
    return classes.get(label, False)


_COMMAND_SCALES = {"kick": (_power_classes, _angle_classes), "dash": (_power_classes, _angle_classes),
                   "turn": (_angle_classes,)}
_power = st.one_of(st.floats(-120, 120), st.sampled_from([-100.0, -0.5, 0.0, 32.9, 33.0, 66.0, 99.99, 100.0]))
_angle = st.one_of(st.floats(-180, 180), st.sampled_from([-180.0, -90.0, -1e-12, -0.0, 0.0, 89.5, 90.0, 180.0]))
_command = st.one_of(
    st.tuples(st.sampled_from(["kick", "dash"]), _power, _angle),
    st.tuples(st.just("turn"), _angle, st.none()),
)


@settings(max_examples=25, deadline=None)
@given(st.lists(_command, min_size=1, max_size=30))
def test_an_item_supports_exactly_the_classes_its_value_is_in(commands: list[tuple]) -> None:
    con = duckdb.connect()
    domain = load_domain()
    con.execute("create table ea as select * from (values ('m', 1, 0, 1, 0, 'A', 'l', 7, 'turn', 0.0::double, "
                "0.0::double, true)) as t(log_id, line_no, cmd_index, cycle, stopped, team, side, unum, action, p1, "
                "p2, executed) limit 0")
    con.executemany("insert into ea values ('m', ?, 0, ?, 0, 'A', 'l', 7, ?, ?, ?, true)",
                    [[i, i, a, p1, p2] for i, (a, p1, p2) in enumerate(commands)])
    con.execute("create table re (log_id varchar, line_no integer, cycle integer)")
    con.execute("create table te (log_id varchar, cycle integer, kind varchar, line_no integer)")
    symbols = render_with("action_symbol", domain, {"executed_action": "ea", "referee_event": "re", "team_event": "te"})
    con.execute(f"create table action_symbol as {symbols}")
    con.execute(f"create table taxonomy_edge as {render_with('taxonomy_edge', domain, {})}")
    con.execute(f"create table closure as {render_with('taxonomy_closure', domain, {})}")
    nodes = [r[0] for r in con.execute("select item from closure where distance = 0").fetchall()]
    ancestors: dict[str, set[str]] = {}
    for item, ancestor in con.execute("select item, ancestor from closure").fetchall():
        ancestors.setdefault(item, set()).add(ancestor)
    items = con.execute("select symbol, action, p1, p2 from action_symbol order by line_no").fetchall()
    assert len(items) == len(commands)
    for symbol, action, p1, p2 in items:
        classes = [f(v) for f, v in zip(_COMMAND_SCALES[action], (p1, p2))]
        for node in nodes:
            name, *labels = node.split("#")
            inside = name == action and all(_contains(c, label) for c, label in zip(classes, labels))
            assert (node in ancestors[symbol]) == inside, (symbol, p1, p2, node)


def test_the_documented_example_scales_load_and_label_as_written(tmp_path: Path) -> None:
    """docs/TAXONOMY.md's second scale set (power by 5, angle octants): the SQL labels equal the loader's reference,
    and the kick the page works through is kick#33#330 under Medium and F4 / FwdL / Fwd."""
    doc = (Path(pylogmine.__file__).resolve().parents[1] / "docs" / "TAXONOMY.md").read_text()
    example = doc.split("```toml\n")[1].split("```")[0]
    text = (domains_dir() / "robocup.toml").read_text()
    start, end = text.index("[taxonomy.scales.power]"), text.index("[taxonomy.scales.position]")
    path = tmp_path / "octants.toml"
    path.write_text(text[:start] + example + "\n" + text[end:])
    domain = load_domain(path)
    scales = {name: parse_scale(name, table, name, {"?", "#"})
              for name, table in domain["taxonomy"]["scales"].items()}
    values = [-100.5, -30.0, -1.0, 0.0, 32.0, 33.0, 34.0, 47.5, 65.9, 66.0, 99.9, 100.0, 120.0]
    angles = [-180.0, -90.0, -30.0, -1.0, -1e-12, 0.0, 44.9, 45.0, 90.0, 134.0, 180.0]
    con = duckdb.connect()
    con.execute("create table ea (log_id varchar, line_no integer, cmd_index integer, cycle integer, stopped integer, "
                "team varchar, side varchar, unum integer, action varchar, p1 double, p2 double, executed boolean)")
    rows = [(p, a) for p in values for a in angles]
    con.executemany("insert into ea values ('m', ?, 0, ?, 0, 'A', 'l', 7, 'kick', ?, ?, true)",
                    [[i, i, p, a] for i, (p, a) in enumerate(rows)])
    con.execute("create table re (log_id varchar, line_no integer, cycle integer)")
    con.execute("create table te (log_id varchar, cycle integer, kind varchar, line_no integer)")
    sql = render_with("action_symbol", domain, {"executed_action": "ea", "referee_event": "re", "team_event": "te"})
    got = con.execute(f"select symbol, p1_levels, p2_levels from ({sql}) order by line_no").fetchall()
    for (p, a), (symbol, p1_levels, p2_levels) in zip(rows, got):
        assert p1_levels == scales["power"].labels_of(p) + ["?"], (p, p1_levels)
        assert p2_levels == scales["angle"].labels_of(a) + ["?"], (a, p2_levels)
    worked = got[rows.index((34.0, -30.0))]
    assert worked == ("kick#33#330", ["33", "Medium", "?"], ["330", "F4", "FwdL", "Fwd", "?"])
