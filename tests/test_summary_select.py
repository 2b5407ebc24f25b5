"""Selection on real windows, integrated counting, next-action priors, the CLI and database mode."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pylogmine.summary import api, integrated, priors, select, store

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
SEQ = DATA / "sequences" / "hh.seq.gz"
TAX = DATA / "sequences" / "hh.tax.gz"
SMALL_LOG = DATA / "robocup" / "real" / "20200428141309-HELIOS_base_2-vs-null.rcl.gz"


@pytest.fixture(scope="module")
def hh_pairs():
    """D = every window of 2 consecutive symbols of the fixture match (291,823 windows)."""
    con, run = api.file_run(SEQ, TAX, length=2)
    return con, run


def test_integrated_counting_gives_the_same_summary_with_less_counting(hh_pairs):
    con, run = hh_pairs
    cands = store.candidates(con, run)
    flat = select.greedy(cands, 30)
    sel, patterns, freqs, stats = integrated.integrated_greedy(con, run, 30)
    assert patterns == [cands.patterns[j] for j in flat.chosen]
    assert freqs == [int(cands.freq[j]) for j in flat.chosen]
    assert sel.value == pytest.approx(flat.value, rel=1e-12)
    assert stats.patterns_counted < cands.size / 2  # most patterns are never counted
    # with a support threshold both keep to the same candidates
    cands_100 = store.candidates(con, run, min_freq=100)
    _, patterns_100, _, _ = integrated.integrated_greedy(con, run, 10, min_freq=100)
    assert patterns_100 == [cands_100.patterns[j] for j in select.greedy(cands_100, 10).chosen]


def test_greedy_measured_against_the_milp_on_real_windows(hh_pairs):
    con, run = hh_pairs
    cands = store.candidates(con, run, limit=300)
    greedy = select.greedy(cands, 10)
    opt = select.exact(cands, k=10)
    assert opt.optimum_is_exact
    assert (1 - 1 / math.e) * opt.value <= greedy.value <= opt.value + 1e-6
    store.put_summary(con, run, [(cands.patterns[j], int(cands.freq[j])) for j in opt.chosen])
    assert store.measures(con, run)["accuracy"] == pytest.approx(opt.accuracy, abs=1e-9)


def test_cover_on_real_windows(hh_pairs):
    con, run = hh_pairs
    cands = store.candidates(con, run, limit=300)
    greedy = select.cover(cands, 0.5)
    exact = select.exact_cover(cands, 0.5)
    assert greedy.accuracy >= 0.5 and exact.accuracy >= 0.5
    assert len(exact.chosen) <= len(greedy.chosen) <= math.ceil(greedy.guarantee * len(exact.chosen))


def test_knapsack_respects_the_budget(hh_pairs):
    con, run = hh_pairs
    cands = store.candidates(con, run, limit=500, cost="specific")
    ks = select.knapsack(cands, 12.0)
    assert cands.costs[ks.chosen].sum() <= 12.0
    opt = select.exact(cands, budget=12.0)
    assert ks.guarantee * opt.value <= ks.value <= opt.value + 1e-6


def test_thesis_prior_example():
    """Chapter 10: (Kick#100#30; Turn#90) 300 times and (Kick#100#30; TurnNeck#270) 100 times."""
    prior = priors.NextActionPrior([("Kick#100#30 Turn#90", 300), ("Kick#100#30 TurnNeck#270", 100)], {}, {})
    assert prior.distribution(["Kick#100#30"]) == [("Turn#90", 0.75), ("TurnNeck#270", 0.25)]
    assert prior.distribution(["Dash#100#0"]) is None


def test_prior_from_a_generalised_tuple_prefers_the_most_specific():
    """(t'h) spreads over th and Th; a specific (T x) tuple overrides the general one for T."""
    ancestors = {"t": {"t'"}, "T": {"t'"}, "h": {"h'"}, "H": {"h'"}}
    leaves = {"t'": ["T", "t"], "h'": ["H", "h"]}
    prior = priors.NextActionPrior([("t' h'", 40), ("T H", 30)], ancestors, leaves)
    assert prior.distribution(["t"]) == [("H", 0.5), ("h", 0.5)]  # 40 / 4 each
    # for T: T H from the ground tuple (30), T h from t'h' (10)
    assert prior.distribution(["T"]) == [("H", 0.75), ("h", 0.25)]
    features = priors.prior_features(prior, [["T"], ["x"]], ["H", "h"])
    assert features["prior_H"][0] == 0.75 and math.isnan(features["prior_H"][1])


def test_prior_evaluation_counts_hits():
    prior = priors.NextActionPrior([("a b", 3), ("a c", 1)], {}, {})
    train = ["a b", "a b", "a b", "a c", "x c", "y c", "z c"]
    test = ["a b", "a c", "x c"]
    result = priors.evaluate(prior, train, test)
    # prior: a -> b (hit, miss for a c); x uncovered -> baseline c (hit); baseline always c: miss, hit, hit
    assert result.prior_top1 == pytest.approx(2 / 3) and result.baseline_top1 == pytest.approx(2 / 3)
    assert result.prior_top3 == 1.0 and result.covered == pytest.approx(2 / 3)


def _cli(args: list[str]):
    from pylogmine.cli import _register_commands
    from pylogmine.cli.app import app

    _register_commands()
    return CliRunner().invoke(app, args)


def test_cli_score_and_summarize(tmp_path):
    forms = {"The": 4059, "the": 3915, "ThE": 4032, "THe": 3987, "thE": 3854, "tHe": 3881, "THE": 3999,
             "tHE": 3941}
    seq = tmp_path / "the.seq"
    seq.write_text("".join(" ".join(w) + "\n" for w, n in forms.items() for _ in range(n)))
    tax = tmp_path / "the.tax"
    tax.write_text("".join(f"{c} {c.lower()}'\n" for c in "tThHeE"))
    summary = tmp_path / "s.tsv"
    summary.write_text("T h e\t4059\nt' h e\t7974\n")
    result = _cli(["score-summary", "--summary", str(summary), "--sequences", str(seq), "--taxonomy", str(tax),
                   "--json"])
    assert result.exit_code == 0, result.output
    scored = json.loads(result.output)
    assert scored["k"] == 2 and scored["n"] == 31668 and round(scored["accuracy"], 4) == 0.2495
    assert round(scored["relative_coverage"], 4) == 0.2518 and scored["compactness"] == 0.25
    out = tmp_path / "out.tsv"
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--k", "2", "--method", "exact",
                   "--summary", str(out), "--json"])
    assert result.exit_code == 0, result.output
    chosen = json.loads(result.output)
    lines = out.read_text().splitlines()
    assert len(lines) == 2 and all("\t" in x for x in lines)
    # what was written scores to what was printed
    result = _cli(["score-summary", "--summary", str(out), "--sequences", str(seq), "--taxonomy", str(tax), "--json"])
    assert json.loads(result.output)["accuracy"] == pytest.approx(chosen["accuracy"])
    assert chosen["accuracy"] >= 0.9847  # the best pair is at least as good as t'h'e' alone (Table 8.5)
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--min-accuracy", "0.99",
                   "--compare-exact", "--json"])
    cover = json.loads(result.output)
    assert cover["accuracy"] >= 0.99 and cover["reached"] and cover["k"] >= cover["optimum_size"]


def test_database_mode(tmp_path):
    import pylogmine

    db = tmp_path / "m.duckdb"
    with pylogmine.open(db) as ws:
        ws.ingest(SMALL_LOG)
    out = tmp_path / "s.tsv"
    result = _cli(["summarize", "--db", str(db), "--team", "HELIOS_base", "--length", "2", "--k", "5",
                   "--summary", str(out), "--json"])
    assert result.exit_code == 0, result.output
    printed = json.loads(result.output)
    assert printed["k"] == 5 and len(out.read_text().splitlines()) == 5
    with pylogmine.open(db) as ws:
        stored = ws.sql("select * from summary_measure where run_id = ?", [printed["run_id"]])
        assert stored["accuracy"][0] == pytest.approx(printed["accuracy"], abs=1e-12)
        assert ws.sql("select count(*) as n from summary_tuple")["n"][0] == 5
        frame = ws.summarize("l", 2, k=3)  # by side, through the Workspace
        assert len(frame) == 3 and frame.attrs["k"] == 3
        prior = ws.next_action_priors(frame.attrs["run_id"])
        assert not prior.empty
        sums = prior.groupby("prefix")["probability"].sum()
        assert sums.between(1 - 1e-9, 1 + 1e-9).all()
    result = _cli(["summarize", "--db", str(db), "--team", "nobody", "--length", "2", "--k", "5"])
    assert result.exit_code == 1 and "teams:" in result.output
