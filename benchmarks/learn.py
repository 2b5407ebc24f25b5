"""Learning-flow figures: speed of the fast flow and of the full sweep, and the real-data check.

    python benchmarks/learn.py fast    # kick, fast models, Fig. 6-1's feature sets, the two full matches (3 teams)
    python benchmarks/learn.py sweep   # kick, the >= 30-estimator sweep on S, the two full matches, timed per model
    python benchmarks/learn.py load    # the flow's load of the kick rows of the two full matches (target <= 1 s)
    python benchmarks/learn.py check   # kick, full + league matches, per team best fast model: S, S+order, S+B,
                                       # S+order+B, S+B+FF-Perfect, S+B+oracle (the agent's S_t / B_t vs omniscient)

Databases are built once (ingest + views) under --cache (default: the system temp folder) and reused. Loading the
dataset views (perception and beliefs computed on the fly) is also timed on its own: the flow loads them again, and
its time in all includes that. CPU time counts the flow's worker processes too. The figures go to
benchmarks/results/learn_<mode>.json with the tables the README's are made from: fast keeps `timing` (the flow's
wall and CPU seconds beside its floor, the fits' seconds summed / the workers + the load, and wall / floor against
the 1.15 target) and `r2` (best fast model per team and feature set); sweep keeps `models` (per estimator: teams,
median R^2, seconds, the fits that did not end ok); check keeps `r2` and `clear`.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import duckdb
import pandas as pd
from harness import ROBOCUP, Run, parser

import pylogmine
from pylogmine.db import release_memory
from pylogmine.domain import load_domain
from pylogmine.learn import evaluate_groups, load_config
from pylogmine.learn.config import ActionSpec, LearnConfig
from pylogmine.learn.data import StagedDataset, groups, load_dataset
from pylogmine.learn.flow import LearnResult, best_by_team, run_learning
from pylogmine.learn.pool import WorkerPool

FULL = sorted((ROBOCUP / "full").glob("*.rcg.gz"))
LEAGUE = sorted((ROBOCUP / "league").glob("*.rcg.gz"))
CHECK_SETS = ["S", "S+order", "S+B", "S+order+B", "S+B+FF-Perfect", "S+B+oracle"]
#: the check's differences: (column, the set, the set it is compared with)
CHECK_GAINS = [("order gain", "S+order", "S"), ("order+B gain", "S+order+B", "S+B"), ("B gain", "S+B", "S"),
               ("FF-Perfect gain", "S+B+FF-Perfect", "S+B"), ("oracle gain", "S+B+oracle", "S+B")]
#: the load of the kick rows of the two full matches, in seconds
LOAD_TARGET_S = 1.0
#: a difference at least this large counts as "above" (the forests' noise between runs is ~0.02)
CLEAR = 0.03


def database(run: Run, name: str, rcgs: list[Path], cache: Path) -> Path:
    """Ingest the matches (rcg + rcl) and build them, once; later runs reuse the file, migrated to this checkout's
    schema and rebuilt where its relations are stale (the flows connect to it without pylogmine.open)."""
    path = cache / f"{name}.duckdb"
    if path.exists():
        print(f"reusing {path} ({len(rcgs)} matches)")
        with pylogmine.open(path) as ws:
            ws.build_views()
        return path
    cache.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.unlink(missing_ok=True)
    with run.measure(f"build {path.name}: ingest + views of {len(rcgs)} matches"), pylogmine.open(tmp) as ws:
        ws.ingest([p for rcg in rcgs for p in (rcg, rcg.with_name(rcg.name.replace(".rcg.gz", ".rcl.gz")))])
        ws.build_views()
    tmp.rename(path)
    return path


def keep_frame(run: Run, name: str, frame: pd.DataFrame, index: str, number: str = ".3f",
               formats: dict[str, str] | None = None) -> None:
    """A DataFrame as a results table: its index as the first (text) column, every other column in its format in
    `formats` (a text column: ''), else as the number `number`."""
    formats = {str(c): (formats or {}).get(str(c), number) for c in frame.columns}
    rows = [[key, *(_value(v, formats[str(c)]) for c, v in zip(frame.columns, values))]
            for key, values in zip(frame.index.astype(str), frame.to_numpy())]
    run.table(name, [(index, ""), *formats.items()], rows)


def _value(value: Any, spec: str) -> Any:
    """A table cell: text as it is, a number as a float (an int for a ',' column), a missing one as None."""
    if spec == "":
        return str(value)
    if pd.isna(value):
        return None
    return int(value) if spec == "," else float(value)


def failures(records: list[dict]) -> None:
    for r in records:
        if r.get("status") != "ok":
            print(f"  {r['team']} {r['feature_set']} {r['model']}: {r['status']}: {r.get('error')}")


#: the fast flow's wall time over its floor that the project aims at: the pool keeps every worker busy from the
#: end of the load to the last fit, so what is left is the hand-overs, this process's own work and idle workers
FLOOR_TARGET = 1.15


def flow_floor(fit_seconds: float, workers: int, load_seconds: float) -> float:
    """The least wall time the flow could take: its fits' seconds shared by the workers (one process fits in this
    one when there are none), after loading the dataset, which the fits wait for."""
    return fit_seconds / max(workers, 1) + load_seconds


def timing_row(feature_sets: int, grid_fits: int, fits: int, workers: int, wall: float, cpu: float,
               grid_seconds: float, fit_seconds: float, load_seconds: float) -> list[Any]:
    """The fast flow's `timing` table row: the flow's wall and CPU seconds beside its floor and the ratio.

    The floor is made of every fit the flow makes (the pool's jobs: the grid's model fits, the execution states'
    partial policies, the AUTO goal classifiers, the clustering algorithms), so the ratio is what scheduling
    costs; the ratio over the grid's fits alone is shown beside it (it also counts the other fits as cost)."""
    floor = flow_floor(fit_seconds, workers, load_seconds)
    ratio = wall / floor
    return [feature_sets, grid_fits, fits, workers, wall, cpu, load_seconds, grid_seconds, fit_seconds, floor,
            ratio, wall / flow_floor(grid_seconds, workers, load_seconds), f"<= {FLOOR_TARGET}",
            ratio <= FLOOR_TARGET]


TIMING_COLUMNS = [("feature sets", ","), ("grid fits", ","), ("fits", ","), ("workers", ","), ("wall s", ".1f"),
                  ("CPU s", ".1f"), ("load s", ".1f"), ("grid fits s", ".1f"), ("fits s summed", ".1f"),
                  ("floor s", ".1f"), ("wall / floor", ".2f"), ("wall / grid floor", ".2f"), ("target", ""),
                  ("met", "")]


def fast(run: Run, cache: Path, feature_sets: list[str] | None, workers: int | None) -> None:
    db = database(run, "full2", FULL, cache)
    domain = load_domain()
    with duckdb.connect(str(db)) as con:
        config = load_config(domain, workers=workers)
        with run.measure("kick dataset view (2 full matches), loaded") as load:
            load_dataset(con, config.action("kick"), config)  # warm: the view's cost, reported apart
        with run.measure("fast flow, kick (the load, clustering, execution states included)") as step:
            result = run_learning(con, domain, ["kick"], feature_sets=feature_sets, models="fast", workers=workers)
            fits = pd.DataFrame(result.timings)
            sets = list(dict.fromkeys(fits["feature_set"]))
            step.extra.update(teams=int(fits["team"].nunique()), records=len(result.records), feature_sets=len(sets))
    jobs = result.jobs.values()
    row = timing_row(len(sets), len(fits), sum(int(j["jobs"]) for j in jobs), WorkerPool(config.workers).workers,
                     step.wall, step.cpu, float(fits["seconds"].sum()), sum(j["seconds"] for j in jobs), load.wall)
    run.table("timing", TIMING_COLUMNS, [row])
    print(f"fast flow: {step.wall:.1f} s wall, {step.cpu:.1f} s CPU; floor {row[9]:.1f} s ({row[8]:.1f} s of "
          f"{row[2]} fits / {row[3]} workers + the {load.wall:.1f} s load); wall / floor {row[10]:.2f} (target <= "
          f"{FLOOR_TARGET}: {'met' if row[13] else 'NOT met'}); over the {row[1]} grid fits alone ({row[7]:.1f} s) "
          f"{row[11]:.2f}")
    print("fits per job function:", ", ".join(f"{name} {j['jobs']} ({j['seconds']:.1f} s)"
                                              for name, j in result.jobs.items()))
    best = (best_by_team(result.records).pivot_table(index="feature_set", columns="team", values="r2")
            .reindex(index=sets))
    print(best.round(3))
    keep_frame(run, "r2", best, "feature set")
    failures(result.records)


def load(run: Run, cache: Path) -> None:
    """The learning flow's load of the kick rows of the two full matches (a built database), best of three."""
    db = database(run, "full2", FULL, cache)
    config = load_config(load_domain())
    with duckdb.connect(str(db), read_only=True) as con:
        for attempt in range(3):
            with run.measure(f"kick rows of 2 full matches, loaded ({attempt + 1} of 3)") as step:
                frame = load_dataset(con, config.action("kick"), config)
                step.extra.update(kicks=len(frame), columns=frame.shape[1])
    best = min((s for s in run.steps if s.label.startswith("kick rows")), key=lambda s: s.wall)
    print(f"load: {best.wall:.2f} s wall, {best.cpu:.2f} s CPU (target <= {LOAD_TARGET_S} s: "
          f"{'met' if best.wall <= LOAD_TARGET_S else 'NOT met'})")


def sweep(run: Run, cache: Path, budget: float | None, matches: int) -> None:
    db = database(run, "full2", FULL, cache) if matches >= 2 else database(run, "full1", FULL[:1], cache)
    domain = load_domain()
    config = load_config(domain)
    spec = config.action("kick")
    with duckdb.connect(str(db), read_only=True) as con, run.measure(f"kick dataset, {matches} full match(es)"):
        frame = load_dataset(con, spec, config)
    result = LearnResult(meta={})
    with WorkerPool(config.workers, budget if budget is not None else config.sweep_time_budget) as pool:
        with run.measure("full sweep, kick on S", workers=pool.workers, budget_s=pool.budget) as step:
            evaluate_groups(groups(frame), spec, config, ["S"], "all", pool=pool, result=result)
            records = pd.DataFrame(result.records)
            step.extra.update(estimators=int(records["model"].nunique()), teams=int(records["team"].nunique()))
    table = model_table(records, pd.DataFrame(result.timings))
    with pd.option_context("display.max_rows", 200, "display.width", 200):
        print(table.round(3).to_string())
    keep_frame(run, "models", table, "model", formats=MODEL_FORMATS)
    failures(result.records)


#: the sweep's table: each column's format
MODEL_FORMATS = {"teams": ",", "median r2": ".3g", "seconds summed": ".1f", "not ok": ""}


def model_table(records: pd.DataFrame, fits: pd.DataFrame) -> pd.DataFrame:
    """Per estimator, best median R^2 first: the teams it was fitted for, the median of their test R^2 (fits that
    failed or ran out of time have none), its fits' seconds summed, and how many fits ended other than ok."""
    table = pd.DataFrame({
        "teams": records.groupby("model")["team"].nunique(),
        "median r2": records.groupby("model")["r2"].median() if "r2" in records else float("nan"),
        "seconds summed": fits.groupby("model")["seconds"].sum(),
        "not ok": records[records["status"] != "ok"].groupby("model")["status"]
        .agg(lambda s: ", ".join(f"{status} x{n}" for status, n in s.value_counts().sort_index().items())),
    })
    table["not ok"] = table["not ok"].fillna("")
    return table.sort_values(["median r2", "seconds summed"], ascending=[False, True], na_position="last")


def check(run: Run, cache: Path) -> None:
    """Per team, best fast model, on the agent's own S_t / B_t (world model): does distance order help (thesis:
    ~0.4 -> just under 0.6), do beliefs and the Perfect goal feature help, and how far the omniscient S+B+oracle
    (the true state, as the views gave before the world model) is above the honest S+B.

    The rows are staged as the learning flow stages them (data.StagedDataset: a match per query into a temp
    table, then one team at a time), so the load holds one match's chain and the fits one team's rows; the
    records are those of fitting every team at once (each fit is seeded, records come in team order)."""
    db = database(run, "full_league", FULL + LEAGUE, cache)
    domain = load_domain()
    config = load_config(domain)
    spec = config.action("kick")
    with duckdb.connect(str(db), read_only=True) as con:
        with run.measure(f"kick dataset with the oracle columns, {len(FULL + LEAGUE)} matches, "
                         "staged a match per query") as step:
            staged = StagedDataset(con, domain, spec, config, oracle=True)
            teams = list(staged.roles())
            step.extra.update(teams=len(teams), **staged_size(con, staged))
        release_memory(con)  # what the chains left in DuckDB's cache, before the fits (as the flow does)
        with staged, run.measure(f"fits: {len(CHECK_SETS)} feature sets x the fast models, a team at a time") as step:
            result, kicks = check_fits(staged, teams, spec, config)
            step.extra.update(fits=len(result.records), teams=len(kicks), kicks=sum(kicks.values()))
    kicks = pd.Series(kicks)
    best = (best_by_team(result.records).pivot_table(index="team", columns="feature_set", values="r2")
            .reindex(index=list(kicks.index), columns=CHECK_SETS))
    for column, this, other in CHECK_GAINS:
        best[column] = best[this] - best[other]
    print("kick R^2 on the 25 % test split, best of HistGradientBoosting / ExtraTrees / RandomForest per team:")
    with pd.option_context("display.width", 250):
        print(best.assign(kicks=kicks).round(3).to_string())
    failures(result.records)
    counts = {column: int((best[column] >= CLEAR).sum()) for column, _, _ in CHECK_GAINS}
    print(f"of {len(best)} teams, by at least +{CLEAR}: distance order above recency order for "
          f"{counts['order gain']} (S) and {counts['order+B gain']} (S+B); B above S for {counts['B gain']}; "
          f"FF-Perfect above S+B for {counts['FF-Perfect gain']}; omniscience above S+B for {counts['oracle gain']}")
    run.table("r2", [("team", ""), ("kicks", ","), *((s, ".3f") for s in CHECK_SETS),
                     *((c, "+.3f") for c, _, _ in CHECK_GAINS)],
              [[team, int(kicks[team]), *(None if pd.isna(v) else float(v) for v in row)]
               for team, row in zip(best.index, best.to_numpy())])
    run.table("clear", [("difference", ""), (f"teams >= +{CLEAR}", ",")],
              [[f"{this} - {other}", counts[column]] for column, this, other in CHECK_GAINS])
    out = cache / "check_results.json"
    out.write_text(json.dumps(result.to_json(), indent=1, sort_keys=True))
    print(f"records: {out}")


def check_fits(staged: StagedDataset, teams: list[str], spec: ActionSpec, config: LearnConfig,
               models: str | list[str] = "fast") -> tuple[LearnResult, dict[str, int]]:
    """The check's fits: each team's outfield rows read from the staged dataset and scored on CHECK_SETS, one team
    at a time in one worker pool; the records (in team order) and each team's kicks, as `evaluate_groups` gives on
    every team's rows at once."""
    result, kicks = LearnResult(meta={}), {}
    with WorkerPool(config.workers) as pool:
        for team in teams:
            for group in groups(staged.team(team)):
                kicks[group.team] = len(group.frame)
                evaluate_groups([group], spec, config, CHECK_SETS, models, pool=pool, result=result)
    return result, kicks


def staged_size(con: duckdb.DuckDBPyConnection, staged: StagedDataset) -> dict[str, int]:
    """The staged rows (before the per-team sample) and their columns."""
    rows = con.execute(f"select count(*) from temp.{staged.table}").fetchone()[0]
    columns = con.execute(f"select count(*) from (describe temp.{staged.table})").fetchone()[0]
    return {"rows": int(rows), "columns": int(columns)}


def main() -> None:
    p = parser(__doc__, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("what", choices=["fast", "sweep", "check", "load"])
    p.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "pylogmine-bench")
    p.add_argument("--feature-sets", help="fast: comma-separated (default: the domain's Fig. 6-1 list)")
    p.add_argument("--budget", type=float, help="sweep: seconds per fit (default: the domain's)")
    p.add_argument("--matches", type=int, default=2, choices=[1, 2], help="sweep: one or both full matches")
    p.add_argument("--workers", type=int, help="fast: worker processes (default: one per core; 0: in-process)")
    args = p.parse_args()
    run = Run(f"learn_{args.what}")
    if args.what == "fast":
        fast(run, args.cache, args.feature_sets.split(",") if args.feature_sets else None, args.workers)
    elif args.what == "sweep":
        sweep(run, args.cache, args.budget, args.matches)
    elif args.what == "load":
        load(run, args.cache)
    else:
        check(run, args.cache)
    run.save(args.json, args.results)


if __name__ == "__main__":
    main()
