"""`pylogmine score-summary` and `pylogmine summarize`: measure a summary, or choose the best one (thesis ch. 8-10)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from .app import app, choices, fail, print_plain
from .progress import stage_bars

Method = choices("Method", ("greedy", "knapsack", "exact"))
Cost = choices("Cost", ("unit", "length", "specific"))


def _print(payload: dict, as_json: bool) -> None:
    """The measures as JSON (--json), or one `name value` line each, as plain text (no markup)."""
    if as_json:
        print(json.dumps(payload, indent=2))
        return
    width = max(len(key) for key in payload)
    for key, value in payload.items():
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        print(f"{key:<{width}}  {shown}")


JSON_HELP = "print the measures as one JSON object"


@app.command("score-summary")
def score_summary(
    summary: Path = typer.Option(..., "--summary", help="summary file: `items separated by spaces<TAB>count` per line"),
    sequences: Path = typer.Option(..., "--sequences", help="dataset D: one element (sequence) per line"),
    taxonomy: Path = typer.Option(..., "--taxonomy", help="taxonomy: `child parent` per line"),
    length: Optional[int] = typer.Option(
        None, "--length", min=1, help="elements of D are the windows of this many consecutive items of each line"
    ),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Print compactness, coverage, relative coverage and accuracy (eq. 8.1-8.9) of a summary."""
    from ..summary import api

    try:
        measures = api.score_files(summary, sequences, taxonomy, length)
    except OSError as error:
        raise fail(f"{error.filename or summary}: {error.strerror or error}")
    _print(measures, as_json)


@app.command("summarize")
def summarize(
    sequences: Optional[Path] = typer.Option(None, "--sequences", help="dataset D: one element per line"),
    taxonomy: Optional[Path] = typer.Option(None, "--taxonomy", help="taxonomy: `child parent` per line"),
    k: Optional[int] = typer.Option(None, "--k", min=1, help="at most this many tuples (top-K summary)"),
    method: Method = typer.Option("greedy", "--method", help="how the summary is chosen"),
    min_accuracy: Optional[float] = typer.Option(
        None, "--min-accuracy", min=0.0, max=1.0, help="instead of --k: the smallest summary with this accuracy"
    ),
    out: Optional[Path] = typer.Option(None, "--summary",
                                       help="write the summary to this file: `pattern<TAB>Freq` per line"),
    length: Optional[int] = typer.Option(
        None, "--length", min=1, help="elements of D are windows of this many consecutive items (required with --db)"
    ),
    db: Optional[Path] = typer.Option(None, "--db", help="a pylogmine database: summarise a team's own windows"),
    team: Optional[str] = typer.Option(None, "--team", help="with --db: the team name (or side l / r)"),
    log: Optional[str] = typer.Option(None, "--log", help="with --db: the log id (default: the only one)"),
    cost: Cost = typer.Option("unit", "--cost", help="knapsack cost of a tuple"),
    budget: Optional[float] = typer.Option(None, "--budget", help="knapsack budget (default: --k)"),
    candidates: Optional[int] = typer.Option(
        None, "--candidates", min=1, help="only the N most frequent generalised patterns are candidates"
    ),
    min_freq: int = typer.Option(1, "--min-freq", min=1, help="candidates need Freq(s, D) at least this"),
    compare_exact: bool = typer.Option(
        False, "--compare-exact", "--optimality-gap", help="also solve the exact MILP on the same candidates and report the gap to it"
    ),
    time_limit: float = typer.Option(60.0, "--time-limit", help="seconds for the MILP"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Choose a summary of D (top-K, knapsack, exact, or minimal for an accuracy), write it and print its measures."""
    from ..summary import api

    if min_accuracy is not None and (k is not None or budget is not None):
        raise fail("--min-accuracy chooses the smallest summary: give it without --k or --budget")
    if min_accuracy is None and k is None and budget is None:
        raise fail("give --k (or --budget) for a top-K summary, or --min-accuracy for the smallest one")
    api.check_options(k=k, budget=budget, min_accuracy=min_accuracy, time_limit=time_limit)
    options = dict(k=k, method=method.value, min_accuracy=min_accuracy, budget=budget, cost=cost.value,
                   candidates=candidates, min_freq=min_freq, gap=compare_exact, time_limit=time_limit)
    if db is not None and (length is None or team is None):
        raise fail("--db needs --team and --length")
    if db is None and (sequences is None or taxonomy is None):
        raise fail("give --sequences and --taxonomy, or --db with --team and --length")
    if db is not None:
        from ..summary import windows

        if not db.exists():
            raise fail(f"{db}: no such database")
        with stage_bars() as on_progress:
            result = windows.summarize_team(db, team=team, length=length, log_id=log, progress=on_progress, **options)
        if result.run_id is None:
            print_plain(f"{db} is read-only: the summary is not stored in it", stderr=True)
    else:
        assert sequences is not None and taxonomy is not None
        try:
            with stage_bars() as on_progress:
                result = api.summarize_files(sequences, taxonomy, length=length, progress=on_progress, **options)
        except OSError as error:
            raise fail(f"{error.filename or sequences}: {error.strerror or error}")
    if out is not None:
        from ..summary import store

        try:
            store.write_summary(out, result.summary)
        except OSError as error:
            raise fail(f"{out}: {error.strerror or error}")
    _print(result.report(), as_json)
