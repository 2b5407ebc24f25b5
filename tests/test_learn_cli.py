"""`pylogmine learn` end to end on a small database whose dataset and fast-forward tables are built here with the
views' column names: results.json (deterministic), report.html (images embedded), labels written back to SQL."""

from __future__ import annotations

import json
from pathlib import Path

import duckdb
import pandas as pd
import pytest

from typer.testing import CliRunner, Result

import pylogmine
from pylogmine.cli import _register_commands, app
from test_learn import synthetic_frame

FEATURE_SETS = "S,S+B,S+B+FF-Perfect,S+B+FF-AUTO,S+B+Cluster-AUTO"


@pytest.fixture(scope="module")
def synthetic_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("learn") / "synthetic.duckdb"
    frame = pd.concat([synthetic_frame(300, "Alpha", seed=1), synthetic_frame(300, "Beta", seed=2)],
                      ignore_index=True)
    frame.loc[frame["team"] == "Beta", "side"] = "r"
    frame.loc[frame.index[:3], "is_goalie"] = True  # a goalie row must not join the outfield dataset
    with pylogmine.open(path) as ws:
        ws.con.register("frame", frame)
        ws.con.execute("create table kick_dataset as select * exclude (ff_label) from frame")
        ws.con.execute("create table kick_outcome as select log_id, cycle, stopped, side, unum, ff_label as label "
                       "from frame")
    return path


def invoke(*args: str) -> Result:
    """The command in this process (typer's runner): the same code path as the console script, without paying
    scikit-learn's import once per call."""
    _register_commands()
    return CliRunner().invoke(app, ["learn", *args])


def run_cli(db: Path, out: Path, *extra: str) -> Result:
    return invoke("--db", str(db), "--action", "kick", "--feature-sets", FEATURE_SETS,
                  "--models", "ExtraTreesRegressor,DummyRegressor", "--out", str(out), *extra)


def test_learn_command_writes_results_report_and_labels(synthetic_db, tmp_path):
    first = run_cli(synthetic_db, tmp_path / "a")
    assert first.exit_code == 0, first.output
    second = run_cli(synthetic_db, tmp_path / "b")
    assert second.exit_code == 0, second.output
    a = (tmp_path / "a" / "results.json").read_text()
    assert a == (tmp_path / "b" / "results.json").read_text()  # same seed, same file
    results = json.loads(a)
    records = results["records"]
    assert {r["team"] for r in records} == {"Alpha", "Beta"}
    assert len(records) == 2 * 5 * 2 and all(r["status"] == "ok" for r in records)
    alpha = next(r for r in records if r["team"] == "Alpha" and r["feature_set"] == "S+B")
    assert alpha["n_train"] + alpha["n_test"] == 297  # the three goalie rows are a dataset apart
    assert {"r2", "rmse", "mae", "mse", "explained_variance"} <= set(alpha)
    html = (tmp_path / "a" / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 8 and "Final comparison" in html
    assert "GaussianMixture" in html and "Execution states" in html
    assert f"pylogmine learn --db {synthetic_db} --out {tmp_path / 'a'} --feature-sets {FEATURE_SETS} " \
           "--models ExtraTreesRegressor,DummyRegressor" in html  # the command line, as given
    assert html.count('alt="predicted vs actual"') == 2 and html.count('alt="feature importances"') == 2
    with duckdb.connect(str(synthetic_db), read_only=True) as con:
        joined = con.execute("""
            select k.team, count(*) as n, count(distinct c.label) as clusters
            from kick_dataset as k
            join param_cluster as c using (log_id, cycle, stopped, side, unum)
            where c.algorithm = 'GaussianMixture' and c.action = 'kick'
            group by k.team order by k.team
        """).fetchall()
    assert joined == [("Alpha", 297, 5), ("Beta", 300, 5)]


def test_learn_command_refuses_bad_input(synthetic_db, tmp_path):
    bad = invoke("--db", str(synthetic_db), "--action", "pass", "--out", str(tmp_path))
    assert bad.exit_code == 1 and "unknown action" in bad.output
    bad = invoke("--db", str(synthetic_db), "--feature-sets", "S+Q", "--out", str(tmp_path))
    assert bad.exit_code == 1 and "unknown part" in bad.output
    bad = invoke("--db", str(tmp_path / "missing.duckdb"), "--out", str(tmp_path))
    assert bad.exit_code == 1 and "no such database" in bad.output


def test_dataset_sampling_and_team_filter_are_seeded_sql(synthetic_db):
    """dash and turn keep up to N rows per team (thesis ch. 6: 6,000), chosen by a seeded hash in SQL."""
    from dataclasses import replace

    from pylogmine.domain import load_domain
    from pylogmine.learn import load_config
    from pylogmine.learn.data import load_dataset

    config = load_config(load_domain())
    spec = replace(config.action("kick"), sample=50)
    with duckdb.connect(str(synthetic_db), read_only=True) as con:
        a = load_dataset(con, spec, config)
        b = load_dataset(con, spec, config)
        other = load_dataset(con, spec, load_config(load_domain(), seed=5))
        beta = load_dataset(con, spec, config, teams=["Beta"])
    sizes = a.groupby(["team", "is_goalie"]).size().to_dict()
    assert sizes == {("Alpha", False): 50, ("Alpha", True): 3, ("Beta", False): 50}
    keys = ["log_id", "cycle", "stopped", "side", "unum"]
    assert a[keys].equals(b[keys]) and not a[keys].equals(other[keys])
    assert set(beta["team"]) == {"Beta"} and beta[keys].reset_index(drop=True).equals(
        a[a["team"] == "Beta"][keys].reset_index(drop=True))
    assert a["ff_label"].notna().all()


def test_help_names_every_feature_set_part() -> None:
    """`learn --help` lists every part a feature set may join (S, order, unum, B, oracle, ... as FeatureSet parses
    them), so none of them is known only to the code."""
    from pylogmine.learn.features import PARTS

    shown = "".join(invoke("--help").output.split())  # the help wraps its lines, also inside a name
    listed = shown[shown.index("partsjoinedby'+':") + len("partsjoinedby'+':"):shown.index("(default:the")]
    assert listed.split(",") == list(PARTS)
