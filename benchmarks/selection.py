"""Benchmark: choosing summaries of a real match's action windows (thesis ch. 9-10), and what it costs.

    python benchmarks/selection.py                  # the real 2018 log (MT2018 vs YuShan2018), team MT2018
    python benchmarks/selection.py --fixture        # the LASH fixture hh.seq.gz (another match), no ingest
    python benchmarks/selection.py --priors         # also next-action priors: train on one full match, test on the other

Prints, for windows of --length consecutive symbols of one team:
1. top-K (K = 50) from 100,000 candidate patterns by lazy greedy: time (target <= 5 s) and accuracy;
2. knapsack (cost 1 + specific items, budget 100) by the modified greedy;
3. the MILP optimum on the 2,000 most frequent candidates, and greedy's measured gap to it;
4. Minimal Accuracy Summary on the 300 most frequent: greedy cover vs the exact MILP size;
5. integrated counting + selection against counting every pattern first: patterns counted, pairs, same result.
Each step is printed by the harness (wall and CPU seconds, peak RSS, load, ratio to its reference loop) with its
figures beside it; the selection methods' own seconds (without building their inputs) are `*_s`. Results:
benchmarks/results/selection.json (selection_fixture.json with --fixture).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from harness import DATA, REAL_2018, ROBOCUP, Run, parser

from pylogmine.summary import integrated, priors, select, store

FULL = ROBOCUP / "full"


def team_windows(db_path: Path, files: list[Path], team: str, length: int):
    """Ingest the files (if the database is new) and return (windows, closure frame) of the team."""
    import pylogmine
    from pylogmine.summary import windows

    ws = pylogmine.open(db_path)
    try:
        if not ws.sql("select count(*) as n from log")["n"][0]:
            ws.ingest(files)
        run_id = windows.prepare_run(ws.con, ws.domain, team, length)
        elements = [s for (s,) in ws.con.execute("select seq from summary_element where run_id = ?",
                                                 [run_id]).fetchall()]
        closure = ws.con.execute("select item, ancestor, distance from taxonomy_closure").df()
    finally:
        ws.close()
    return elements, closure


def fixture_windows(length: int):
    seqs = store.read_sequences(DATA / "sequences" / "hh.seq.gz")
    edges = store.read_taxonomy(DATA / "sequences" / "hh.tax.gz")
    con = store.file_connection(edges, {i for s in seqs for i in s.split(" ")})
    return con, store.windows(seqs, length)


def main() -> None:
    p = parser(__doc__, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fixture", action="store_true", help="use hh.seq.gz instead of the 2018 log")
    p.add_argument("--team", default="MT2018")
    p.add_argument("--length", type=int, default=3)
    p.add_argument("--k", type=int, default=50)
    p.add_argument("--candidates", type=int, default=100_000)
    p.add_argument("--milp-candidates", type=int, default=2_000)
    p.add_argument("--time-limit", type=float, default=300.0)
    p.add_argument("--priors", action="store_true")
    args = p.parse_args()
    run = Run("selection_fixture" if args.fixture else "selection")
    with tempfile.TemporaryDirectory(prefix="pylogmine-bench-") as tmp:
        benchmark(run, args, Path(tmp))
    run.save(args.json, args.results)


def benchmark(run: Run, args: argparse.Namespace, tmp: Path) -> None:
    source = ("fixture hh.seq.gz (HELIOS_base_2 vs HeliosB_1, both teams)" if args.fixture
              else f"{REAL_2018.name}, team {args.team}")
    with run.measure(f"D: windows of {args.length} symbols, {source}: load (ingest, views, windows)") as step:
        if args.fixture:
            con, elements = fixture_windows(args.length)
        else:
            elements, closure = team_windows(tmp / "real.duckdb", [REAL_2018], args.team, args.length)
            con = store.closure_connection(closure)
        sel_run = store.new_run(con, elements, length=args.length)
        step.extra["windows"] = len(elements)

    with run.measure("candidates: the most frequent patterns, weights in SQL") as step:
        cands = store.candidates(con, sel_run, limit=args.candidates)
        step.extra.update(candidates=cands.size, ground_windows=len(cands.ground), nonzero_weights=cands.weights.nnz)

    with run.measure(f"1. top-K, K = {args.k}, lazy greedy over {cands.size:,} candidates (target <= 5 s)") as step:
        greedy = select.greedy(cands, args.k)
        step.extra.update(greedy_s=round(greedy.seconds, 3), accuracy=round(greedy.accuracy, 4))
    with run.measure("   the same summary measured by the SQL views") as step:
        store.put_summary(con, sel_run, [(cands.patterns[j], int(cands.freq[j])) for j in greedy.chosen])
        measured = store.measures(con, sel_run)
        step.extra.update(accuracy=round(measured["accuracy"], 4),
                          relative_coverage=round(measured["relative_coverage"], 4))

    with run.measure("2. knapsack, cost = 1 + number of items without '?', budget 100 (modified greedy)") as step:
        cands.costs = store.pattern_costs(cands.patterns, "specific")
        knap = select.knapsack(cands, 100.0)
        step.extra.update(knapsack_s=round(knap.seconds, 3), accuracy=round(knap.accuracy, 4),
                          tuples=len(knap.chosen), cost=int(cands.costs[knap.chosen].sum()))
        cands.costs = store.pattern_costs(cands.patterns, "unit")

    small = cands.subset(range(min(args.milp_candidates, cands.size)))
    with run.measure(f"3. exact optimum by MILP (HiGHS) on the {small.size:,} most frequent candidates, "
                     f"K = {args.k}") as step:
        g_small = select.greedy(small, args.k)
        opt = select.exact(small, k=args.k, time_limit=args.time_limit)
        bound = opt.optimum if opt.optimum is not None else opt.value
        step.extra.update(greedy_accuracy=round(g_small.accuracy, 6), greedy_s=round(g_small.seconds, 3),
                          milp_accuracy=round(opt.accuracy, 6), milp_s=round(opt.seconds, 1),
                          status="optimal" if opt.optimum_is_exact else f"stopped: {opt.extra['status']}",
                          greedy_over_optimum=round(g_small.value / bound, 6),
                          gap=f"{1 - g_small.value / bound:.2e}")

    few = cands.subset(range(min(300, cands.size)))
    target = round(0.9 * select.greedy(few, args.k).accuracy, 2)
    with run.measure(f"4. Minimal Accuracy Summary on the {few.size} most frequent candidates, "
                     f"psi >= {target}") as step:
        cov = select.cover(few, target)
        ocov = select.exact_cover(few, target, time_limit=args.time_limit)
        step.extra.update(greedy_tuples=len(cov.chosen), greedy_accuracy=round(cov.accuracy, 4),
                          wolsey_factor=round(cov.guarantee, 3), milp_tuples=len(ocov.chosen),
                          milp_s=round(ocov.seconds, 1))
        if not ocov.optimum_is_exact:
            step.extra["milp"] = ("stopped by the time limit; lower bound "
                                  + ("unknown" if ocov.optimum is None else f"{ocov.optimum:.0f}"))

    print(f"5. integrated counting + selection vs counting all patterns first (K = {args.k}, all patterns)")
    with run.measure("   separate: counting every pattern, then selection") as step:
        full = store.candidates(con, sel_run)
        flat = select.greedy(full, args.k)
        n_pairs = con.execute("select count(*) from internal.summary_generalisation where run_id = ?",
                              [sel_run]).fetchall()[0][0]
        step.extra.update(patterns_counted=full.size, pairs=n_pairs, greedy_s=round(flat.seconds, 2))
    with run.measure("   integrated") as step:
        _, patterns, _, stats = integrated.integrated_greedy(con, sel_run, args.k)
        same = patterns == [full.patterns[j] for j in flat.chosen]
        step.extra.update(patterns_counted=stats.patterns_counted, empty=stats.zero_probes, pairs=stats.pairs,
                          loading_posting_lists_s=round(stats.extra["load_seconds"], 2),
                          counting_saved=f"{1 - stats.patterns_counted / full.size:.1%} of patterns, "
                                         f"{1 - stats.pairs / n_pairs:.1%} of pairs", same_summary=same)
    if not same:
        raise SystemExit("integrated selection differs from the separate one")

    if args.priors:
        evaluate_priors(run, tmp, args.length, args.k)


def evaluate_priors(run: Run, tmp: Path, length: int, k: int) -> None:
    """Train on HELIOS_base_2's windows (first full match), test on HELIOS_base_4's (the second)."""
    train_files = sorted(FULL.glob("20261212192240-*"))
    test_files = sorted(FULL.glob("20261212192335-*"))
    with run.measure(f"6. next-action priors from a K = {k} summary: train match 1 (HELIOS_base), "
                     f"test match 2 (HELIOS_base)") as step:
        train, closure = team_windows(tmp / "train.duckdb", train_files, "HELIOS_base", length)
        test, test_closure = team_windows(tmp / "test.duckdb", test_files, "HELIOS_base", length)
        # the domain's taxonomy over both matches' symbols (the levels come from the domain file, not the counts),
        # so a symbol first logged in the test match still has its coarse classes
        import pandas as pd

        con = store.closure_connection(pd.concat([closure, test_closure]).drop_duplicates())
        sel_run = store.new_run(con, train, length=length)
        cands = store.candidates(con, sel_run, limit=100_000)
        chosen = select.greedy(cands, k)
        tuples = [(cands.patterns[j], int(cands.freq[j])) for j in chosen.chosen]
        prior = priors.NextActionPrior.from_connection(con, tuples)
        result = priors.evaluate(prior, train, test)
        step.extra.update(held_out_windows=result.n, covered=f"{result.covered:.1%}",
                          top1_prior=round(result.prior_top1, 4), top1_baseline=round(result.baseline_top1, 4),
                          top1_ngram=round(result.ngram_top1, 4), top3_prior=round(result.prior_top3, 4),
                          top3_baseline=round(result.baseline_top3, 4), top3_ngram=round(result.ngram_top3, 4))


if __name__ == "__main__":
    main()
