"""`pylogmine demo` on its default league recovers what the generator planted.

- fast-forward labels realise the planted intent for >= 95% of kicks;
- the power team's kick power (P1) is learned with R^2 >= 0.9 from state + beliefs, clearly above state alone;
- the dribbling team's planted macro, stated as the classes that hold every value the generator draws
  (kick#Low#Fwd turn#FwdR dash#MAX#Fwd), explains >= 80 % of its kick-turn-dash windows (it is not in the top-10 summary);
- the command itself runs, writes demo.duckdb and report.html, and prints the three commands to try next;
- the report a person opens first has its pictures on the page, the commands behind each part, a symbol legend
  read from the database's taxonomy, and no text cut off (checked in headless Chromium when it is installed);
- the progress display advances with each view of each match while the build runs (and names it), with each
  pattern length and greedy pick, and starts the learning bar before the rows load.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

PROGRESS: list[tuple[str, float, int | None, str]] = []


#: run_demo's own defaults, the league `pylogmine demo` runs when given no option but --out
DEFAULT_LEAGUE = {"matches": 2, "seed": 0, "cycles": 6000, "n_teams": 2}


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory: pytest.TempPathFactory):
    """`pylogmine demo --out DIR` run once, in this process (typer's runner): the DemoResult that run_demo returned
    to the command, each progress call on its way to the command's bars, and the command's result. One run of the
    default league serves the figures below and the command's own output (a second demo took a minute of CPU)."""
    import pylogmine.pipeline as pipeline
    from pylogmine.cli import _register_commands
    from pylogmine.cli.app import app

    run_demo, calls, results = pipeline.run_demo, [], []

    def recorded(out, *, progress, **options):
        def both(stage: str, done: float, total: int | None, step: str) -> None:
            PROGRESS.append((stage, done, total, step))
            progress(stage, done, total, step)

        calls.append(options)
        results.append(run_demo(out, progress=both, **options))
        return results[-1]

    PROGRESS.clear()
    _register_commands()
    out = tmp_path_factory.mktemp("demo") / "d"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(pipeline, "run_demo", recorded)
        cli = CliRunner().invoke(app, ["demo", "--out", str(out)])
    assert cli.exit_code == 0, cli.output
    assert calls == [DEFAULT_LEAGUE]  # the command's defaults are the league this module's figures are about
    (result,) = results
    assert result.out == out
    return result, cli


@pytest.fixture(scope="module")
def demo(demo_run):
    return demo_run[0]


def _screenshots():
    """benchmarks/report_screenshots.py, the script that drives headless Chromium."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "report_screenshots.py"
    spec = importlib.util.spec_from_file_location("report_screenshots", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_labels_realise_the_planted_intents(demo) -> None:
    assert demo.agreement_rate >= 0.95, demo.agreement
    # every kick in the truth is a labelled kick of kick_outcome
    assert sum(n for _a, n in demo.agreement.values()) == sum(m.kicks for m in demo.matches)
    assert "missing" not in {label for c in demo.confusion.values() for label in c}


def test_kick_power_is_learned_from_beliefs(demo) -> None:
    power_teams = [t for t, p in demo.policies.items() if p.get("style") == "power"]
    assert power_teams
    for team in power_teams:
        s, sb = demo.p1_r2(team, "S"), demo.p1_r2(team, "S+B")
        assert sb is not None and s is not None
        assert sb >= 0.9, (team, s, sb)
        # S is the agent's own world model now, goals included as landmarks, so it already carries most of what
        # the planted power depends on; the beliefs still add to it (before the world model the gap was >= 0.05)
        assert sb - s >= 0.01, (team, s, sb)  # measured: 0.902 -> 0.921 for Power_A


def test_planted_macro_is_stated_as_the_classes_of_every_drawn_value() -> None:
    """The dribble macro's kick power 10 +- 4.4, kick direction within +-14, turn 20 +- 4, dash 100 within +-14
    (synth/policies.py) fall in one class per parameter only at Low, Fwd, FwdR, MAX and Fwd (thesis Fig. 7-1)."""
    import pylogmine
    from pylogmine.pipeline import macro_classes, same_classes
    from pylogmine.synth.policies import DribblePolicy

    with pylogmine.open() as ws:
        (macro,) = DribblePolicy().macros()
        stated = macro_classes(ws.domain, macro["ranges"])
        assert stated == "kick#Low#Fwd turn#FwdR dash#MAX#Fwd"
        assert same_classes(ws.domain, "kick#Low#Fwd turn#FwdR dash#100#Fwd", stated)  # MAX holds 100 alone
        for other in ("kick#Low#FwdR turn#FwdR dash#MAX#Fwd", "kick#10#Fwd turn#FwdR dash#MAX#Fwd",
                      "kick#Low#Fwd turn#? dash#MAX#Fwd", "kick#Low#Fwd turn#FwdR"):
            assert not same_classes(ws.domain, other, stated), other
        wider = [{"action": "kick", "params": [[20, 40], [-100, 100]]}, {"action": "turn", "params": [[80, 100]]}]
        assert macro_classes(ws.domain, wider) == "kick#?#? turn#?"


def test_planted_macro_explains_the_team_s_kick_turn_dash_windows(demo) -> None:
    """Measured (seed 0, 2 matches): the class-level macro is NOT in the top-10 summary (runs of exact dashes fill
    it), but it has Freq 376 of the 431 windows of the team that are a kick, a turn and a dash (its generalisation
    kick#?#? turn#? dash#?#?): the macro's classes explain >= 80 % of that shape."""
    import pylogmine

    assert demo.macros, "the league has a dribbling team with a planted macro"
    with pylogmine.open(demo.db, read_only=True) as ws:
        for team, (macro,) in demo.macros.items():
            (run,) = ws.con.execute("select max(run_id) from summary_run where team = ?", [team]).fetchone()
            freq = dict(ws.con.execute(
                "select pattern, freq from internal.summary_pattern_count where run_id = ? and pattern in (?, ?)",
                [run, macro, "kick#?#? turn#? dash#?#?"]).fetchall())
            assert freq.get(macro, 0) >= 0.8 * freq["kick#?#? turn#? dash#?#?"] > 0, (macro, freq)


def test_outputs(demo) -> None:
    import pylogmine

    assert demo.report.exists() and "planted macro" in demo.report.read_text()
    assert (demo.out / "learn" / "results.json").exists()
    with pylogmine.open(demo.db) as ws:
        n = ws.sql("select count(*) as n from log")["n"][0]
    assert n == len(demo.matches)


def test_report_has_pictures_commands_and_a_legend_from_the_taxonomy(demo) -> None:
    import pylogmine

    html = demo.report.read_text()
    assert html.count("data:image/png;base64,") == 2  # kicks on the pitch, the learning comparison
    assert 'alt="kick positions per team on a pitch' in html and "team_summary" in html
    shown = re.search(r"Total time <b>([0-9.]+) s</b>", html)  # the stages up to writing the page itself
    assert shown and demo.total_seconds - demo.seconds["report"] <= float(shown.group(1)) <= demo.total_seconds + 0.05
    for command in ("pylogmine demo --out", "pylogmine ingest", "pylogmine mine --db", "pylogmine summarize --db",
                    "pylogmine learn --db", "from team_summary"):
        assert command in html, command
    # each command on its own line with its own prompt: one summarize line per team
    assert html.count('<span>pylogmine summarize --db') == len(demo.summaries) >= 2
    for team, rows in demo.summaries.items():
        assert all(f"<span class=\"sym\">{s}</span>" in html for p, _f in rows for s in p.split(" ")), team
    # every level the legend names is a level of the database's taxonomy, and each team_summary row is a column
    legend = re.findall(r"<b>([^<]+)</b> = ", html)
    with pylogmine.open(demo.db) as ws:
        parents = {part for (p,) in ws.con.execute("select parent from taxonomy_edge").fetchall()
                   for part in p.split("#")[1:]}
        sides = ws.sql("select count(*) as n from team_summary")["n"][0]
    assert legend and set(legend) <= parents, set(legend) - parents
    assert len(demo.team_summary) == sides == 2 * len(demo.matches)
    assert "issue" not in html.lower()


def test_learning_report_explains_each_team_s_best_model(demo) -> None:
    html = (demo.out / "learn" / "report.html").read_text()
    teams = {x["team"] for x in demo.learning}
    assert html.count('alt="predicted vs actual"') == len(teams) == html.count('alt="feature importances"')
    assert demo.commands["learn"] in html


def test_progress_advances_per_view_and_starts_learning_before_the_load(demo) -> None:
    from pylogmine.pipeline import STAGES

    assert [s for s in dict.fromkeys(stage for stage, _d, _t, _s in PROGRESS)] == list(STAGES)
    views = [(d, t) for stage, d, t, _s in PROGRESS if stage == "views"]
    # one bar for the whole build: it starts empty, only moves forward, and ends full
    assert views[0] == (0, None) and views[-1][0] == views[-1][1] > 0
    assert all(a[0] <= b[0] for a, b in zip(views[1:], views[2:]))
    # ... and it moves with each view of each match, named beside it, and with each commit
    from pylogmine.build import plan
    from pylogmine.domain import load_domain

    named = {step.split(" ")[0] for stage, _d, _t, step in PROGRESS if stage == "views"}
    built = plan(load_domain())
    stored = {v.name for v in built.views if built.kind(v) == "table"}
    assert {"see_event", "sighting", "belief", "kick_outcome"} <= stored
    assert stored | {"commit"} <= named
    for stage, inner in (("mine", "count length 3"), ("summarize", "choose tuples")):
        assert any(inner in step for s, _d, _t, step in PROGRESS if s == stage), stage
    learn = [(d, t) for stage, d, t, _s in PROGRESS if stage == "learn"]
    # one step per job that ended, each moving the bar by one; an update between two steps says what runs
    ended = sum(1 for (a, _), (b, _t) in zip(learn, learn[1:]) if b > a)
    assert learn[0] == (0, None) and learn[-1][0] == learn[-1][1] == ended
    steps = [(d, step) for stage, d, _t, step in PROGRESS if stage == "learn"]
    assert all(step.startswith("running ") for (a, _), (b, step) in zip(steps[1:], steps[2:]) if b == a)
    for stage in STAGES:
        done, total = [(d, t) for s, d, t, _s in PROGRESS if s == stage][-1]
        assert total is not None and done == total, stage


def test_reports_in_headless_chromium(demo, tmp_path: Path) -> None:
    shots = _screenshots()
    if shots.chromium() is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    from PIL import Image

    for page in (demo.report, demo.out / "learn" / "report.html"):
        png = shots.screenshot(page, tmp_path / f"{page.parent.name}.png")
        with Image.open(png) as image:
            assert image.size == (shots.WIDTH, shots.HEIGHT)
            colours = image.convert("RGB").getcolors(maxcolors=1 << 20)
        assert colours is None or len(colours) > 200  # pictures drew, not a blank or error page
        assert shots.overflow(page) == 0, f"{page}: text wider than a {shots.WIDTH} px window"


def test_cli_demo_runs(demo_run) -> None:
    result, cli = demo_run
    assert (result.out / "demo.duckdb").exists() and (result.out / "report.html").exists()
    assert "Try next" in cli.output and "duckdb " in cli.output and "pylogmine learn" in cli.output
    # the headline the command prints is the run's own figure
    assert f"planted intent for {result.agreement_rate:.1%} of" in cli.output


def test_cli_demo_passes_its_options_to_the_pipeline(tmp_path: Path, monkeypatch) -> None:
    """--matches, --seed, --cycles (rounded up to even) and --teams reach run_demo (here a stand-in that returns an
    empty result, so the options are checked without running a second demo)."""
    import pylogmine.pipeline as pipeline
    from pylogmine.cli import _register_commands
    from pylogmine.cli.app import app

    calls = []

    def recorded(out, *, progress, **options):
        calls.append((out, options))
        return pipeline.DemoResult(out=out, db=out / "demo.duckdb", report=out / "report.html", matches=[])

    monkeypatch.setattr(pipeline, "run_demo", recorded)
    _register_commands()
    out = tmp_path / "d"
    cli = CliRunner().invoke(app, ["demo", "--out", str(out), "--matches", "1", "--seed", "3", "--cycles", "1201",
                                   "--teams", "3"])
    assert cli.exit_code == 0, cli.output
    assert calls == [(out, {"matches": 1, "seed": 3, "cycles": 1202, "n_teams": 3})]
    assert "Try next" in cli.output
