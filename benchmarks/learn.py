"""Learning-flow figures: speed of the fast flow and of the full sweep, and the real-data check.

    python benchmarks/learn.py fast    # kick, fast models, Fig. 6-1's feature sets, the two full matches (3 teams)
    python benchmarks/learn.py sweep   # kick, the >= 30-estimator sweep on S, the two full matches, timed per model
    python benchmarks/learn.py check   # kick, full + league matches, per team best fast model: S, S+order, S+B,
                                       # S+order+B, S+B+FF-Perfect, S+B+oracle (the agent's S_t / B_t vs omniscient)

Databases are built once (ingest + views) under --cache (default: the system temp folder) and reused. Loading the
dataset views (perception and beliefs computed on the fly) is also timed on its own: the flow loads them again, and
its time in all includes that. CPU time counts the flow's worker processes too.
"""

from __future__ import annotations

import sys


import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path

import duckdb
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pylogmine
from pylogmine.domain import load_domain
from pylogmine.learn import evaluate_groups, load_config
from pylogmine.learn.pool import WorkerPool
from pylogmine.learn.data import groups, load_dataset
from pylogmine.learn.flow import LearnResult, best_by_team, run_learning

DATA = ROOT.parent / "shared" / "data" / "robocup"
FULL = sorted((DATA / "full").glob("*.rcg.gz"))
LEAGUE = sorted((DATA / "league").glob("*.rcg.gz"))


def database(name: str, rcgs: list[Path], cache: Path) -> Path:
    """Ingest the matches (rcg + rcl) and create the views, once; later runs reuse the file."""
    path = cache / f"{name}.duckdb"
    if path.exists():
        return path
    cache.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    tmp = path.with_suffix(".tmp")
    tmp.unlink(missing_ok=True)
    with pylogmine.open(tmp) as ws:
        files = [p for rcg in rcgs for p in (rcg, rcg.with_name(rcg.name.replace(".rcg.gz", ".rcl.gz")))]
        ws.ingest(files)
        ws.build_views()
    tmp.rename(path)
    print(f"built {path} ({len(rcgs)} matches) in {time.perf_counter() - started:.1f} s")
    return path


def cpu_seconds() -> float:
    """User + system CPU of this process and of its finished children (the flow's worker processes)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def fast(cache: Path, feature_sets: list[str] | None, workers: int | None) -> None:
    db = database("full2", FULL, cache)
    domain = load_domain()
    with duckdb.connect(str(db)) as con:
        started = time.perf_counter()
        config = load_config(domain)
        load_dataset(con, config.action("kick"), config)  # warm: the view's cost, reported apart
        loaded = time.perf_counter() - started
        print(f"load average before: {os.getloadavg()[0]:.2f}")
        started, cpu = time.perf_counter(), cpu_seconds()
        result = run_learning(con, domain, ["kick"], feature_sets=feature_sets, models="fast", workers=workers)
        total, cpu = time.perf_counter() - started, cpu_seconds() - cpu
    fits = pd.DataFrame(result.timings)
    print(f"kick dataset view (2 full matches): {loaded:.1f} s to load")
    print(f"fast flow, kick, {fits['team'].nunique()} teams, {len(result.records)} records "
          f"({len(set(fits['feature_set']))} feature sets x 3 models): {total:.1f} s in all, including the load,"
          f" clustering (10 algorithms per team), the execution states; {cpu:.0f} s of CPU; model fits "
          f"{fits['seconds'].sum():.1f} s summed over the workers; load average after {os.getloadavg()[0]:.2f}")
    print(best_by_team(result.records).pivot_table(index="feature_set", columns="team", values="r2").round(3))


def sweep(cache: Path, budget: float | None, matches: int) -> None:
    db = database("full2", FULL, cache) if matches >= 2 else database("full1", FULL[:1], cache)
    domain = load_domain()
    config = load_config(domain)
    spec = config.action("kick")
    with duckdb.connect(str(db), read_only=True) as con:
        frame = load_dataset(con, spec, config)
    result = LearnResult(meta={})
    started = time.perf_counter()
    with WorkerPool(config.workers, budget if budget is not None else config.sweep_time_budget) as pool:
        evaluate_groups(groups(frame), spec, config, ["S"], "all", pool=pool, result=result)
    total = time.perf_counter() - started
    fits = pd.DataFrame(result.timings)
    records = pd.DataFrame(result.records)
    print(f"full sweep, kick on S, {matches} full match(es), {records['model'].nunique()} estimators x "
          f"{records['team'].nunique()} teams: "
          f"{total:.1f} s ({pool.workers} workers, budget {pool.budget} s per fit)")
    table = (records.assign(seconds=fits["seconds"].to_numpy())
             .pivot_table(index="model", values=["r2", "seconds"], aggfunc={"r2": "median", "seconds": "sum"})
             .sort_values("r2", ascending=False))
    with pd.option_context("display.max_rows", 200):
        print(table.round(3))
    bad = records[records["status"] != "ok"]
    for row in bad.itertuples():
        print(f"  {row.team} {row.model}: {row.status}: {row.error}")


def check(cache: Path) -> None:
    """Per team, best fast model, on the agent's own S_t / B_t (world model): does distance order help (thesis:
    ~0.4 -> just under 0.6), do beliefs and the Perfect goal feature help, and how far the omniscient S+B+oracle
    (the true state, as the views gave before the world model) is above the honest S+B."""
    db = database("full_league", FULL + LEAGUE, cache)
    domain = load_domain()
    config = load_config(domain)
    spec = config.action("kick")
    sets = ["S", "S+order", "S+B", "S+order+B", "S+B+FF-Perfect", "S+B+oracle"]
    with duckdb.connect(str(db), read_only=True) as con:
        started = time.perf_counter()
        frame = load_dataset(con, spec, config, oracle=True)
        print(f"kick dataset, {len(FULL + LEAGUE)} matches: {len(frame)} kicks in {time.perf_counter() - started:.1f} s")
    started = time.perf_counter()
    result = evaluate_groups(groups(frame), spec, config, sets, "fast")
    print(f"  {len(result.records)} fits of {len(groups(frame))} teams in {time.perf_counter() - started:.0f} s")
    best = best_by_team(result.records).pivot_table(index="team", columns="feature_set", values="r2")[sets]
    best["n"] = [len(g.frame) for g in groups(frame)]
    best["order gain"] = best["S+order"] - best["S"]
    best["B gain"] = best["S+B"] - best["S"]
    best["FF-Perfect gain"] = best["S+B+FF-Perfect"] - best["S+B"]
    best["oracle gain"] = best["S+B+oracle"] - best["S+B"]
    print("kick R^2 on the 25 % test split, best of HistGradientBoosting / ExtraTrees / RandomForest per team:")
    with pd.option_context("display.width", 200):
        print(best.round(3).to_string())
    print(f"distance order above recency order (>= +0.03) for {(best['order gain'] >= 0.03).sum()} of {len(best)} "
          f"teams; FF-Perfect clearly above S+B (>= +0.03) for {(best['FF-Perfect gain'] >= 0.03).sum()}; "
          f"omniscience above S+B (>= +0.03) for {(best['oracle gain'] >= 0.03).sum()}")
    out = cache / "check_results.json"
    out.write_text(json.dumps(result.to_json(), indent=1, sort_keys=True))
    print(f"records: {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=["fast", "sweep", "check"])
    parser.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "pylogmine-bench")
    parser.add_argument("--feature-sets", help="fast: comma-separated (default: the domain's Fig. 6-1 list)")
    parser.add_argument("--budget", type=float, help="sweep: seconds per fit (default: the domain's)")
    parser.add_argument("--matches", type=int, default=2, choices=[1, 2], help="sweep: one or both full matches")
    parser.add_argument("--workers", type=int, help="fast: worker processes (default: one per core; 0: in-process)")
    args = parser.parse_args()
    if args.what == "fast":
        fast(args.cache, args.feature_sets.split(",") if args.feature_sets else None, args.workers)
    elif args.what == "sweep":
        sweep(args.cache, args.budget, args.matches)
    else:
        check(args.cache)


if __name__ == "__main__":
    main()
