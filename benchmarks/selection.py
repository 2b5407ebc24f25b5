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
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pylogmine.summary import integrated, priors, select, store

SHARED = ROOT.parent / "shared" / "data"
REAL_2018 = SHARED / "robocup" / "real" / "20180504161434-MT2018_2-vs-YuShan2018_0.rcl.gz"
FULL = SHARED / "robocup" / "full"


def line(label: str, value: str) -> None:
    print(f"  {label:<52} {value}")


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
    seqs = store.read_sequences(SHARED / "sequences" / "hh.seq.gz")
    edges = store.read_taxonomy(SHARED / "sequences" / "hh.tax.gz")
    con = store.file_connection(edges, {i for s in seqs for i in s.split(" ")})
    return con, store.windows(seqs, length)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fixture", action="store_true", help="use hh.seq.gz instead of the 2018 log")
    parser.add_argument("--team", default="MT2018")
    parser.add_argument("--length", type=int, default=3)
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--candidates", type=int, default=100_000)
    parser.add_argument("--milp-candidates", type=int, default=2_000)
    parser.add_argument("--time-limit", type=float, default=300.0)
    parser.add_argument("--priors", action="store_true")
    args = parser.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="pylogmine-bench-"))
    t0 = time.perf_counter()
    if args.fixture:
        source = "fixture hh.seq.gz (HELIOS_base_2 vs HeliosB_1, both teams)"
        con, elements = fixture_windows(args.length)
    else:
        source = f"{REAL_2018.name}, team {args.team}"
        elements, closure = team_windows(tmp / "real.duckdb", [REAL_2018], args.team, args.length)
        con = store.closure_connection(closure)
    run = store.new_run(con, elements, length=args.length)
    print(f"D: windows of {args.length} symbols, {source}")
    line("|D| (windows)", f"{len(elements):,}")
    line("load (ingest, views, windows)", f"{time.perf_counter() - t0:.2f} s")

    t = time.perf_counter()
    cands = store.candidates(con, run, limit=args.candidates)
    line(f"candidates: {cands.size:,} most frequent patterns, weights in SQL", f"{time.perf_counter() - t:.2f} s")
    line("distinct ground windows x nonzero weights", f"{len(cands.ground):,} x {cands.weights.nnz:,}")

    print(f"1. top-K, K = {args.k}, lazy greedy over {cands.size:,} candidates")
    greedy = select.greedy(cands, args.k)
    line("selection time (target <= 5 s)", f"{greedy.seconds:.3f} s")
    line("accuracy psi (eq. 8.9)", f"{greedy.accuracy:.4f}")
    store.put_summary(con, run, [(cands.patterns[j], int(cands.freq[j])) for j in greedy.chosen])
    measured = store.measures(con, run)
    line("same summary measured by the SQL views: accuracy / RC", f"{measured['accuracy']:.4f} / "
         f"{measured['relative_coverage']:.4f}")

    print("2. knapsack, cost = 1 + number of items without '?', budget 100 (modified greedy)")
    cands.costs = store.pattern_costs(cands.patterns, "specific")
    knap = select.knapsack(cands, 100.0)
    line("time / accuracy / tuples / cost", f"{knap.seconds:.3f} s / {knap.accuracy:.4f} / {len(knap.chosen)} / "
         f"{cands.costs[knap.chosen].sum():.0f}")
    cands.costs = store.pattern_costs(cands.patterns, "unit")

    print(f"3. exact optimum by MILP (HiGHS) on the {args.milp_candidates:,} most frequent candidates, K = {args.k}")
    small = cands.subset(range(min(args.milp_candidates, cands.size)))
    g_small = select.greedy(small, args.k)
    opt = select.exact(small, k=args.k, time_limit=args.time_limit)
    line("greedy accuracy / time", f"{g_small.accuracy:.6f} / {g_small.seconds:.3f} s")
    line("MILP accuracy / time / status", f"{opt.accuracy:.6f} / {opt.seconds:.1f} s / "
         f"{'optimal' if opt.optimum_is_exact else 'stopped: ' + str(opt.extra['status'])}")
    bound = opt.optimum if opt.optimum is not None else opt.value
    line("greedy / optimum (gap)", f"{g_small.value / bound:.6f} ({1 - g_small.value / bound:.2e})")

    few = cands.subset(range(min(300, cands.size)))
    target = round(0.9 * select.greedy(few, args.k).accuracy, 2)
    print(f"4. Minimal Accuracy Summary on the 300 most frequent candidates, psi >= {target}")
    cov = select.cover(few, target)
    line("greedy cover: tuples / accuracy / Wolsey factor", f"{len(cov.chosen)} / {cov.accuracy:.4f} / "
         f"{cov.guarantee:.3f}")
    ocov = select.exact_cover(few, target, time_limit=args.time_limit)
    line("exact cover (MILP): tuples / time", f"{len(ocov.chosen)} / {ocov.seconds:.1f} s"
         + ("" if ocov.optimum_is_exact else " (stopped by the time limit; lower bound "
                 + ("unknown" if ocov.optimum is None else f"{ocov.optimum:.0f}") + ")"))

    print(f"5. integrated counting + selection vs counting all patterns first (K = {args.k}, all patterns)")
    t = time.perf_counter()
    full = store.candidates(con, run)
    count_all = time.perf_counter() - t
    flat = select.greedy(full, args.k)
    n_pairs = con.execute("select count(*) from summary_generalisation where run_id = ?", [run]).fetchall()[0][0]
    line("separate: patterns counted / (pattern, window) pairs", f"{full.size:,} / {n_pairs:,}")
    line("separate: counting + selection time", f"{count_all:.2f} s + {flat.seconds:.2f} s")
    sel, patterns, _, stats = integrated.integrated_greedy(con, run, args.k)
    line("integrated: patterns counted (of which empty) / pairs", f"{stats.patterns_counted:,} "
         f"({stats.zero_probes:,}) / {stats.pairs:,}")
    line("integrated: time (of which loading posting lists)", f"{stats.seconds:.2f} s "
         f"({stats.extra['load_seconds']:.2f} s)")
    same = patterns == [full.patterns[j] for j in flat.chosen]
    line("counting saved / same summary", f"{1 - stats.patterns_counted / full.size:.1%} of patterns, "
         f"{1 - stats.pairs / n_pairs:.1%} of pairs / {same}")
    if not same:
        raise SystemExit("integrated selection differs from the separate one")

    if args.priors:
        evaluate_priors(tmp, args.length, args.k)


def evaluate_priors(tmp: Path, length: int, k: int) -> None:
    """Train on HELIOS_base_2's windows (first full match), test on HELIOS_base_4's (the second)."""
    print(f"6. next-action priors from a K = {k} summary: train match 1 (HELIOS_base), test match 2 (HELIOS_base)")
    train_files = sorted(FULL.glob("20261212192240-*"))
    test_files = sorted(FULL.glob("20261212192335-*"))
    train, closure = team_windows(tmp / "train.duckdb", train_files, "HELIOS_base", length)
    test, test_closure = team_windows(tmp / "test.duckdb", test_files, "HELIOS_base", length)
    # the domain's taxonomy over both matches' symbols (the levels come from the domain file, not the counts),
    # so a symbol first logged in the test match still has its coarse classes
    import pandas as pd

    con = store.closure_connection(pd.concat([closure, test_closure]).drop_duplicates())
    run = store.new_run(con, train, length=length)
    cands = store.candidates(con, run, limit=100_000)
    chosen = select.greedy(cands, k)
    tuples = [(cands.patterns[j], int(cands.freq[j])) for j in chosen.chosen]
    prior = priors.NextActionPrior.from_connection(con, tuples)
    result = priors.evaluate(prior, train, test)
    line("held-out windows / covered by the summary", f"{result.n:,} / {result.covered:.1%}")
    line("top-1: summary prior / frequency baseline / full n-gram", f"{result.prior_top1:.4f} / "
         f"{result.baseline_top1:.4f} / {result.ngram_top1:.4f}")
    line("top-3: summary prior / frequency baseline / full n-gram", f"{result.prior_top3:.4f} / "
         f"{result.baseline_top3:.4f} / {result.ngram_top3:.4f}")


if __name__ == "__main__":
    main()
