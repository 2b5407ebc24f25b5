"""The synthetic league: real formats, reproducible bytes, truth consistent with the logs, honest physics.

The generator is only useful if its files are indistinguishable in structure from what rcssserver 19 writes (so the
same strict ingest reads them) and if truth.json says exactly what the logs show. These tests check both directly on
the text, independently of the ingest code, and then through the strict ingest and the fast-forward views.
"""

from __future__ import annotations

import collections
import gzip
import json
import math
import re
from pathlib import Path

import pytest

from pylogmine.synth import INTENT_LABELS, generate_league, generate_match
from pylogmine.synth.params import ServerParams

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "robocup" / "full"
REAL_V6 = REAL / "20261212192240-HELIOS_base_2-vs-HeliosB_1"
REAL_V5 = REAL / "20261212192335-HELIOS_base_4-vs-Agent2D_4"

NUM = r"-?\d+(?:\.\d+)?(?:e[-+]\d+)?"
PLAYER_V6 = re.compile(
    rf"\(\((?P<side>[lr]) (?P<unum>\d+)\) (?P<type>\d+) (?P<state>0|0x[0-9a-f]+) (?P<x>{NUM}) (?P<y>{NUM}) "
    rf"(?P<vx>{NUM}) (?P<vy>{NUM}) (?P<body>{NUM}) (?P<neck>{NUM})(?: {NUM} {NUM})? \(v [hl] \d+\) \(fp {NUM} {NUM}\) "
    rf"\(s {NUM} {NUM} {NUM} {NUM}\)(?: \(f [lr] \d+\))? \(c (?P<c>\d+(?: \d+){{11}})\)\)")
PLAYER_V5 = re.compile(
    rf"\(\((?P<side>[lr]) (?P<unum>\d+)\) (?P<type>\d+) (?P<state>0|0x[0-9a-f]+) (?P<x>{NUM}) (?P<y>{NUM}) "
    rf"(?P<vx>{NUM}) (?P<vy>{NUM}) (?P<body>{NUM}) (?P<neck>{NUM})(?: {NUM} {NUM})? \(v [hl] \d+\) "
    rf"\(s {NUM} {NUM} {NUM} {NUM}\)(?: \(f [lr] \d+\))? \(c (?P<c>\d+(?: \d+){{10}})\)\)")
BALL = re.compile(rf"^\(show (?P<cycle>\d+) \(\(b\) (?P<x>{NUM}) (?P<y>{NUM}) (?P<vx>{NUM}) (?P<vy>{NUM})\) ")
OTHER_RCG = [
    re.compile(r"^\(playmode \d+ [a-z_]+\)$"),
    re.compile(r"^\(team \d+ \S+ \S+ \d+ \d+\)$"),
    re.compile(r'^\(msg \d+ \d+ "\(result \d{12} \S+_\d+-vs-\S+_\d+\)"\)$'),
]
RCL_LINE = re.compile(r"^(\d+),(\d+)\t(?:Recv (\S+)_(\d+|Coach): ((?:\((?:[^()]|\([^()]*\))*\))+)|\(referee [a-z_0-9]+\))$")


def _lines(path: Path) -> list[str]:
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", encoding="ascii") as f:
        return f.read().splitlines()


def _head(path: Path, n: int) -> list[str]:
    out = []
    with gzip.open(path, "rt", encoding="ascii") as f:
        for line in f:
            out.append(line.rstrip("\n"))
            if len(out) >= n:
                break
    return out


def parse_show(line: str, version: int) -> tuple[int, tuple[float, ...], dict[tuple[str, int], dict]]:
    """Cycle, ball (x, y, vx, vy) and players of one show line (a reader written for the tests, not the ingest)."""
    m = BALL.match(line)
    assert m, line[:120]
    pat = PLAYER_V6 if version == 6 else PLAYER_V5
    players = {}
    for pm in pat.finditer(line):
        players[(pm["side"], int(pm["unum"]))] = {
            "state": int(pm["state"], 16) if pm["state"] != "0" else 0,
            "x": float(pm["x"]), "y": float(pm["y"]), "body": float(pm["body"]),
            "counts": [int(c) for c in pm["c"].split()],
        }
    ball = (float(m["x"]), float(m["y"]), float(m["vx"]), float(m["vy"]))
    return int(m["cycle"]), ball, players


@pytest.fixture(scope="session")
def league(tmp_path_factory: pytest.TempPathFactory):
    """Two full 6000-cycle matches (ULG6 then ULG5, sides swapped), generated once per session."""
    out = tmp_path_factory.mktemp("synth_league")
    return generate_league(out, n_matches=2, seed=0, cycles=6000)


@pytest.fixture(scope="session")
def shows(league):
    """Per match: the list of (cycle, ball, players, playmode) for every show line, in file order."""
    out = {}
    for m in league:
        lines = _lines(m.rcg)
        version = int(lines[0][3:])
        mode = None
        rows = []
        for line in lines:
            if line.startswith("(playmode "):
                mode = line.split()[2][:-1]
            elif line.startswith("(show "):
                cycle, ball, players = parse_show(line, version)
                rows.append((cycle, ball, players, mode))
        out[m.stem] = (version, rows)
    return out


def test_same_seed_same_bytes(tmp_path: Path) -> None:
    a = generate_match(tmp_path / "a", seed=7, cycles=800)
    b = generate_match(tmp_path / "b", seed=7, cycles=800)
    c = generate_match(tmp_path / "c", seed=8, cycles=800, gz=True)
    d = generate_match(tmp_path / "d", seed=8, cycles=800, gz=True)
    for x, y in ((a.rcg, b.rcg), (a.rcl, b.rcl), (a.truth, b.truth), (c.rcg, d.rcg), (c.rcl, d.rcl)):
        assert x.name == y.name
        assert x.read_bytes() == y.read_bytes()
    assert a.rcl.read_bytes() != _lines_bytes(c.rcl)
    assert re.fullmatch(r"\d{14}-Power_A_\d+-vs-Dribble_B_\d+", a.stem)


def _lines_bytes(path: Path) -> bytes:
    return ("\n".join(_lines(path)) + "\n").encode()


def test_header_is_rcssserver19s(league) -> None:
    real = _head(REAL_V6.with_suffix(".rcg.gz"), 21)
    for m in league:
        lines = _lines(m.rcg)
        version = int(lines[0][3:])
        assert lines[0] in ("ULG5", "ULG6")
        names = [re.findall(r"\(([a-z_0-9]+) ", line) for line in lines[1:21]]
        real_names = [re.findall(r"\(([a-z_0-9]+) ", line) for line in real[1:21]]
        assert names == real_names  # same parameters, same order, 18 player types
        assert f"(game_log_version {version})" in lines[1]
        assert "(ball_rand 0)" in lines[1] and "(kick_rand 0)" in lines[1]  # the noise we do not simulate
        assert lines[21] == "(playmode 1 kick_off_l)"
        assert lines[22].startswith("(team 1 ") and lines[22].endswith(" 0 0)")
        assert lines[23].startswith("(show 1 ")
        assert lines[-4] == "(playmode 6000 time_over)" and lines[-3].startswith("(show 6000 ")
        assert lines[-2].startswith('(msg 6000 1 "(result ') and lines[-1].startswith("(team 6000 ")
        assert [ln for ln in lines if ln.startswith("(show 3000 ")] == []  # no shows before the second kick-off


def test_every_line_follows_the_real_grammar(league) -> None:
    # the grammar is the real logs' own: check it on their first lines too
    for stem, version in ((REAL_V6, 6), (REAL_V5, 5)):
        for line in _head(stem.with_suffix(".rcg.gz"), 400)[21:]:
            if line.startswith("(show "):
                assert len((PLAYER_V6 if version == 6 else PLAYER_V5).findall(line)) == 22
        real_rcl = [ln for ln in _head(stem.with_suffix(".rcl.gz"), 3000) if "(say " not in ln]  # free text
        assert all(RCL_LINE.match(ln) for ln in real_rcl)
    for m in league:
        lines = _lines(m.rcg)
        version = int(lines[0][3:])
        pat = PLAYER_V6 if version == 6 else PLAYER_V5
        for line in lines[21:]:
            if line.startswith("(show "):
                assert BALL.match(line) and len(pat.findall(line)) == 22, line[:200]
                assert ("(fp " in line) == (version == 6)
            else:
                assert any(p.match(line) for p in OTHER_RCG), line
        for line in _lines(m.rcl):
            mm = RCL_LINE.match(line)
            assert mm, line
            if mm.group(3) and "(init " not in line and "(bye)" not in line:
                assert line.endswith("(done)"), line


def test_stoppages_look_like_the_servers(league) -> None:
    for m in league:
        lines = _lines(m.rcg)
        goals = [i for i, ln in enumerate(lines) if re.match(r"\(playmode \d+ goal_[lr]\)", ln)]
        for i in goals:
            cycle = int(lines[i].split()[1])
            assert lines[i + 1].startswith(f"(team {cycle} ")
            repeats = [ln for ln in lines[i + 2:i + 60] if ln.startswith(f"(show {cycle} ")]
            assert len(repeats) == 51
            assert lines[i + 53] .startswith(f"(playmode {cycle + 1} kick_off_")
        rcl = _lines(m.rcl)
        for i, line in enumerate(rcl):
            if line.endswith("(referee play_on)") and i > 0 and "kick_off" not in rcl[i - 1]:
                prev = rcl[i - 1]
                if "(kick " in prev:  # a restart kick switches to play_on in the same step (goal kicks later)
                    assert prev.split("\t")[0] == line.split("\t")[0]


def test_truth_kicks_are_rcl_kicks_and_show_in_the_next_show(league, shows) -> None:
    for m in league:
        truth = json.loads(m.truth.read_text())
        assert truth["stem"] == m.stem and truth["kicks"]
        kicks = {}
        for line in _lines(m.rcl):
            key, _, rest = line.partition("\t")
            if rest.startswith("Recv ") and "(kick " in rest:
                name, cmds = rest[5:].split(": ", 1)
                team, unum = name.rsplit("_", 1)
                power, direction = re.search(r"\(kick ([^ ()]+) ([^ ()]+)\)", cmds).groups()
                kicks[(key, team, int(unum))] = (float(power), float(direction))
        assert len(kicks) == len(truth["kicks"])  # every kick command is in the truth, and nothing else
        version, rows = shows[m.stem]
        first_show = {}
        for idx, (cycle, _b, _p, _mode) in enumerate(rows):
            first_show.setdefault(cycle, idx)
        for k in truth["kicks"]:
            key = (f"{k['cycle']},{k['stopped']}", k["team"], k["unum"])
            assert key in kicks, key
            assert kicks[key] == (k["power"], k["direction"])
            after = rows[first_show[k["cycle"] + 1]][2][(k["side"], k["unum"])]
            before = rows[first_show[k["cycle"] + 1] - 1][2][(k["side"], k["unum"])]
            assert after["counts"][0] == before["counts"][0] + 1
            assert after["state"] & 0x2
            assert k["intent"] in INTENT_LABELS


def test_ball_physics(league, shows) -> None:
    decay = ServerParams.load().value("ball_decay")
    checked = 0
    for m in league:
        _v, rows = shows[m.stem]
        for (c0, b0, p0, mode0), (c1, b1, p1, mode1) in zip(rows, rows[1:]):
            assert math.hypot(b1[2], b1[3]) <= 3.0 + 1e-9
            if c1 != c0 + 1 or mode0 != mode1 or mode1 != "play_on":
                continue
            if any(p["state"] & 0x2 for p in p1.values()):
                continue
            assert abs(b1[2] - decay * b0[2]) < 2e-4 and abs(b1[3] - decay * b0[3]) < 2e-4
            assert abs(b1[0] - b0[0] - b0[2] / 1.0) < 3e-4 and abs(b1[1] - b0[1] - b0[3]) < 3e-4
            checked += 1
    assert checked > 5000


def test_kick_speed_follows_kick_power_rate(league, shows) -> None:
    """A kick of a still ball: the new speed is power * kick_power_rate * effective factor (<= 1), times decay."""
    sp = ServerParams.load()
    rate, decay = sp.value("kick_power_rate"), sp.value("ball_decay")
    n = 0
    for m in league:
        truth = json.loads(m.truth.read_text())
        _v, rows = shows[m.stem]
        first = {}
        for idx, (cycle, *_rest) in enumerate(rows):
            first.setdefault(cycle, idx)
        for k in truth["kicks"]:
            i = first[k["cycle"] + 1]
            b0, b1 = rows[i - 1][1], rows[i][1]
            if math.hypot(b0[2], b0[3]) > 1e-4:
                continue
            speed = math.hypot(b1[2], b1[3]) / decay
            assert speed <= min(k["power"] * rate, 2.7) + 2e-3
            assert speed >= 0.5 * k["power"] * rate - 2e-3  # the effective factor never drops below 1/2
            n += 1
    assert n > 20


def test_planted_power_function_is_in_the_commands(league) -> None:
    """The power team's logged kick powers equal truth's function of truth's features, up to its noise."""
    resid = []
    for m in league:
        truth = json.loads(m.truth.read_text())
        for side, team in truth["teams"].items():
            if team["policy"]["style"] != "power":
                continue
            q = team["policy"]["parameters"]
            for k in truth["kicks"]:
                if k["side"] != side or k["unum"] == 1:
                    continue
                f = k["features"]
                raw = (q["a0"] + q["a1"] * f["d_goal"] + q["a4"] * max(0.0, q["near_goal"] - f["d_goal"])
                       + q["a2"] * math.cos(math.radians(f["angle_goal_body"])) + q["a3"] * f["mate_dist"])
                if q["p_min"] + 5 < raw < q["p_max"] - 5:
                    resid.append(k["power"] - raw)
    assert len(resid) > 100
    mean = sum(resid) / len(resid)
    sd = math.sqrt(sum((r - mean) ** 2 for r in resid) / len(resid))
    assert abs(mean) < 0.5 and 1.5 < sd < 2.5


def test_planted_macro_is_frequent(league) -> None:
    """The dribbling team's body commands, symbolised (power to 10, angles to 30), have its macro among the
    ten most frequent consecutive triples."""
    def symbol(cmd: str) -> str | None:
        name, *args = cmd.strip("()").split()
        if name not in ("kick", "dash", "turn", "tackle", "catch", "move"):
            return None
        vals = [float(a) for a in args]
        if name == "kick":
            return f"kick#{round(vals[0] / 10) * 10}#{round(vals[1] / 30) * 30}"
        if name == "dash":
            return f"dash#{round(vals[0] / 10) * 10}#{round((vals[1] if len(vals) > 1 else 0) / 30) * 30}"
        if name == "turn":
            return f"turn#{round(vals[0] / 30) * 30}"
        return name
    for m in league:
        truth = json.loads(m.truth.read_text())
        for side, team in truth["teams"].items():
            for macro in team["macros"]:
                seqs: dict[int, list[str]] = collections.defaultdict(list)
                for line in _lines(m.rcl):
                    _key, _, rest = line.partition("\t")
                    if not rest.startswith(f"Recv {team['name']}_") or "Coach" in rest:
                        continue
                    name, cmds = rest[5:].split(": ", 1)
                    for cmd in re.findall(r"\([a-z_]+[^()]*\)", cmds):
                        s = symbol(cmd)
                        if s:
                            seqs[int(name.rsplit("_", 1)[1])].append(s)
                tri = collections.Counter()
                for seq in seqs.values():
                    tri.update(tuple(seq[i:i + 3]) for i in range(len(seq) - 2))
                top = [t for t, _n in tri.most_common(10)]
                assert tuple(macro["symbols"]) in top, (macro, tri.most_common(12))


def test_the_league_has_goals_outs_passes_and_losses(league) -> None:
    events = collections.Counter()
    outcomes = collections.Counter()
    for m in league:
        truth = json.loads(m.truth.read_text())
        events.update(e["event"].rsplit("_", 1)[0] for e in truth["events"])
        outcomes.update(k["outcome"] for k in truth["kicks"])
    assert events["goal"] >= 2
    assert events["kick_in"] + events["corner_kick"] + events["goal_kick"] >= 2
    for label in ("pass", "dribble", "lost"):
        assert outcomes[label] > 0, outcomes


def test_strict_ingest_and_fast_forward_labels_agree_with_intent(league, tmp_path: Path) -> None:
    """The strict ingest (no lenient mode) loads every file; kick_outcome's labels realise the planted intents."""
    import pylogmine

    with pylogmine.open(tmp_path / "synth.duckdb") as ws:
        results = ws.ingest([p for m in league for p in (m.rcg, m.rcl)])
        assert [r.status for r in results] == ["loaded", "loaded"]
        for m, r in zip(league, results):
            assert r.rows["env_state"] == sum(1 for ln in _lines(m.rcg) if ln.startswith("(show "))
            assert r.rows["agent_state"] == 22 * r.rows["env_state"]
            assert r.skipped_lines == []
        ws.build_views(["kick_outcome"])
        df = ws.sql("select l.stem, o.cycle, o.side, o.unum, o.label from kick_outcome o join log l using (log_id)")
    labels = {(r.stem, int(r.cycle), r.side, int(r.unum)): r.label for r in df.itertuples()}
    agree = total = 0
    for m in league:
        truth = json.loads(m.truth.read_text())
        for k in truth["kicks"]:
            label = labels[(m.stem, k["cycle"], k["side"], k["unum"])]
            total += 1
            agree += label in truth["intent_labels"][k["intent"]]
    assert total == len(labels)
    assert agree / total >= 0.95, (agree, total)
