"""`pylogmine demo` on its default league recovers what the generator planted (issue 8's checks).

- fast-forward labels realise the planted intent for >= 95% of kicks;
- the power team's kick power (P1) is learned with R^2 >= 0.9 from state + beliefs, clearly above state alone;
- the dribbling team's planted macro is in the top-10 summary of its action windows;
- the command itself runs, writes demo.duckdb and report.html, and prints the three commands to try next.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory):
    from pylogmine.pipeline import run_demo

    return run_demo(tmp_path_factory.mktemp("demo"), matches=2, seed=0)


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
        assert sb - s >= 0.05, (team, s, sb)


def test_planted_macro_is_in_the_top_10_summary(demo) -> None:
    assert demo.macros, "the league has a dribbling team with a planted macro"
    for team, macro in demo.macros.items():
        rank = demo.macro_rank.get(team)
        assert rank is not None and rank <= 10, (macro, demo.summaries[team])


def test_outputs(demo) -> None:
    import pylogmine

    assert demo.report.exists() and "planted macro" in demo.report.read_text()
    assert (demo.out / "learn" / "results.json").exists()
    with pylogmine.open(demo.db) as ws:
        n = ws.sql("select count(*) as n from log")["n"][0]
    assert n == len(demo.matches)


def test_cli_demo_runs(tmp_path: Path) -> None:
    from pylogmine.cli import _register_commands
    from pylogmine.cli.app import app

    _register_commands()
    out = tmp_path / "d"
    result = CliRunner().invoke(app, ["demo", "--out", str(out), "--matches", "1", "--cycles", "1200"])
    assert result.exit_code == 0, result.output
    assert (out / "demo.duckdb").exists() and (out / "report.html").exists()
    assert "Try next" in result.output and "duckdb " in result.output and "pylogmine learn" in result.output
