"""What the CLI and the Workspace call: score a summary, choose one, on files or on a match's own windows.

Every function returns plain data (dicts, DataFrames); the SQL views do the measuring and the counting,
:mod:`pylogmine.summary.select` the choosing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import duckdb
import pandas as pd

from ..errors import InputError, OptionError
from ..progress import Progress, Steps, tracking
from . import integrated, select, store

METHODS = ("greedy", "knapsack", "exact")
#: Progress stages: putting D into DuckDB (file mode), and storing and measuring the chosen summary
LOAD = "load D"
MEASURE = "measure the summary"


@dataclass
class SummaryResult:
    """A chosen summary (one row per tuple) with its measures and what the selection knows about itself; run_id is
    None for a summary not stored (of a read-only database)."""

    run_id: int | None
    summary: pd.DataFrame
    measures: dict[str, Any]
    selection: select.Selection

    def report(self) -> dict[str, Any]:
        """The JSON ``pylogmine summarize`` prints."""
        sel = self.selection
        out: dict[str, Any] = dict(self.measures)
        out.update({"run_id": self.run_id, "method": sel.method, "seconds": round(sel.seconds, 4)})
        if sel.guarantee is not None:
            out["guarantee"] = sel.guarantee
        if sel.optimum is not None:
            key = "optimum_size" if sel.method.endswith("cover") else "optimum_accuracy"
            out[key] = sel.optimum if key == "optimum_size" else sel.optimum / sel.n
            out["optimum_is_exact"] = sel.optimum_is_exact
            if sel.ratio is not None and key == "optimum_accuracy":
                out["ratio_to_optimum"] = sel.ratio
                out["gap"] = 1.0 - sel.ratio
        for key in ("reached", "target", "status", "candidates"):
            if key in sel.extra:
                out[key] = sel.extra[key]
        return out


def file_run(sequences: str | Path, taxonomy: str | Path, length: int | None = None,
             summary_items: tuple[str, ...] = (),
             progress: Progress | None = None) -> tuple[duckdb.DuckDBPyConnection, int]:
    """An in-memory database holding D (the lines of ``sequences``, or their windows of ``length``).

    `progress` hears of reading the sequences (pylogmine.sequences.formats.READ_SEQUENCES) and LOAD (2 steps:
    the taxonomy's closure, D)."""
    seqs = store.read_sequences(sequences, progress)
    if length is None:
        lengths = {s.count(" ") + 1 for s in seqs}
        if len(lengths) > 1:
            raise InputError(
                f"{sequences}: the lines have {min(lengths):,} to {max(lengths):,} items, but a summary stands for "
                "elements of one length (its measures would count every other element as uncovered): give --length L "
                "to summarise every window of L consecutive items"
            )
    elements = store.windows(seqs, length)
    if not elements:
        raise InputError(f"{sequences}: no line has {length} or more items, so D has no window of {length}")
    items = {i for s in seqs for i in s.split(" ")} | set(summary_items)
    steps = Steps(None, progress, {LOAD: 2})
    con = store.file_connection(store.read_taxonomy(taxonomy), items)
    steps.advance(LOAD)
    run_id = store.new_run(con, elements, source=str(sequences), length=length)
    steps.advance(LOAD)
    return con, run_id


def score_files(summary: str | Path, sequences: str | Path, taxonomy: str | Path,
                length: int | None = None) -> dict[str, Any]:
    """Compactness, coverage, relative coverage, accuracy, k and n of a summary file over a dataset file."""
    tuples = store.read_summary(summary)
    con, run_id = file_run(sequences, taxonomy, length, tuple(i for p, _ in tuples for i in p.split(" ")))
    store.check_work(con, run_id, generalisations=False)
    store.put_summary(con, run_id, tuples)
    return store.measures(con, run_id)


def check_options(k: int | None = None, budget: float | None = None, min_accuracy: float | None = None,
                  time_limit: float | None = None) -> None:
    """Refuse settings that would silently mean something else (a negative budget: an empty summary; NaN: none)."""
    if k is not None and k < 1:
        raise InputError(f"--k must be at least 1, got {k}")
    if budget is not None and not (math.isfinite(budget) and budget > 0):
        raise InputError(f"--budget must be a positive number, got {budget}")
    if min_accuracy is not None and not (0 < min_accuracy <= 1):
        raise InputError(f"--min-accuracy must be in (0, 1], got {min_accuracy}")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"--time-limit must be a positive number of seconds, got {time_limit}")


def choose(
    cands: select.Candidates,
    k: int | None = None,
    method: str = "greedy",
    min_accuracy: float | None = None,
    budget: float | None = None,
    enumeration: int | str = "auto",
    gap: bool = False,
    time_limit: float = 60.0,
    progress: Progress | None = None,
) -> select.Selection:
    """Run one selection method; with ``gap`` also solve the MILP on the same candidates and attach it.
    `progress` hears of select.CHOOSE and, for the MILP, select.EXACT."""
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r}: {', '.join(METHODS)}")
    check_options(k=k, budget=budget, min_accuracy=min_accuracy, time_limit=time_limit)
    if min_accuracy is not None:
        if method == "exact":
            return select.exact_cover(cands, min_accuracy, time_limit=time_limit, progress=progress)
        sel = select.cover(cands, min_accuracy, progress)
        if gap:
            opt = select.exact_cover(cands, min_accuracy, time_limit=time_limit, progress=progress)
            sel.optimum, sel.optimum_is_exact = float(len(opt.chosen)), opt.optimum_is_exact
        return sel
    if k is None and budget is None:
        raise OptionError("give k (a number of tuples), a budget, or min_accuracy")
    if method == "exact":
        if budget is None:
            return select.exact(cands, k=k, time_limit=time_limit, progress=progress)
        return select.exact(cands, budget=budget, time_limit=time_limit, progress=progress)
    if method == "greedy":
        sel = select.greedy(cands, int(k if k is not None else budget), progress)
        exact_args: dict[str, Any] = {"k": int(k if k is not None else budget)}
    else:
        capacity = float(budget if budget is not None else k)
        sel = select.knapsack(cands, capacity, enumeration, progress)
        exact_args = {"budget": capacity}
    if gap:
        opt = select.exact(cands, time_limit=time_limit, progress=progress, **exact_args)
        sel.optimum, sel.optimum_is_exact = opt.optimum, opt.optimum_is_exact
    return sel


def summarize_run(
    con: duckdb.DuckDBPyConnection,
    run_id: int,
    k: int | None = None,
    method: str = "greedy",
    min_accuracy: float | None = None,
    budget: float | None = None,
    cost: str = "unit",
    candidates: int | None = None,
    min_freq: int = 1,
    enumeration: int | str = "auto",
    gap: bool = False,
    time_limit: float = 60.0,
    progress: Progress | None = None,
) -> SummaryResult:
    """Choose a summary of a run's dataset, store it in summary_tuple / summary_run, and measure it in SQL.

    Plain top-K greedy over every pattern (no candidate limit, no gap, unit cost, one element length)
    goes through integrated counting: the same summary, without counting the patterns it cannot choose.

    `progress(stage, done, total)` (pylogmine.progress) hears of store.CHECK, then the integrated count's stages
    (integrated.POSTINGS, integrated.ROOTS) or store.CANDIDATES, then select.CHOOSE (and select.EXACT for the
    MILP), then MEASURE (storing the tuples, measuring them)."""
    check_options(k=k, budget=budget, min_accuracy=min_accuracy, time_limit=time_limit)
    with tracking(con, progress):
        one_length = con.execute("select count(distinct length) from internal.summary_ground_count where run_id = ?",
                                 [run_id]).fetchall()[0][0] == 1
        integrated_path = (method == "greedy" and k is not None and min_accuracy is None and budget is None
                           and candidates is None and not gap and cost == "unit" and one_length)
        store.check_work(con, run_id, generalisations=not integrated_path, progress=progress)
        if integrated_path:
            sel, patterns, freqs, stats = integrated.integrated_greedy(con, run_id, k, min_freq=min_freq,
                                                                       progress=progress)
            sel.extra["candidates"] = f"all generalised patterns; {stats.patterns_counted} counted"
            frame = pd.DataFrame({"rank": range(1, len(patterns) + 1), "pattern": patterns, "freq": freqs,
                                  "gain": [g / sel.n for g in sel.gains], "cost": 1.0})
        else:
            cands = store.candidates(con, run_id, limit=candidates, min_freq=min_freq, cost=cost, progress=progress)
            sel = choose(cands, k=k, method=method, min_accuracy=min_accuracy, budget=budget,
                         enumeration=enumeration, gap=gap, time_limit=time_limit, progress=progress)
            sel.extra["candidates"] = cands.size
            frame = sel.frame(cands)
        steps = Steps(con, progress, {MEASURE: 2})
        with steps.step(MEASURE):
            store.put_summary(con, run_id, zip(frame["pattern"], frame["freq"]), gains=frame["gain"])
        with steps.step(MEASURE):
            measured = store.measures(con, run_id)
    con.execute(
        "update summary_run set method = ?, k = ?, budget = ?, min_accuracy = ?, accuracy = ?, "
        "optimum_bound = ? where run_id = ?",
        [sel.method, k, budget, min_accuracy, measured["accuracy"],
         None if sel.optimum is None or min_accuracy is not None else sel.optimum / sel.n, run_id],
    )
    return SummaryResult(run_id, frame, measured, sel)


def summarize_files(sequences: str | Path, taxonomy: str | Path, length: int | None = None,
                    progress: Progress | None = None, **options: Any) -> SummaryResult:
    """:func:`summarize_run` on a LASH/DESQ dataset file (its lines, or their windows of ``length``); `progress`
    hears of :func:`file_run`'s stages, then of :func:`summarize_run`'s."""
    con, run_id = file_run(sequences, taxonomy, length, progress=progress)
    return summarize_run(con, run_id, progress=progress, **options)
