"""`pylogmine score-summary` and `pylogmine summarize`: measure a summary, or choose the best one (thesis ch. 8-10)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from .app import app, choices, fail

Method = choices("Method", ("greedy", "knapsack", "exact"))
Cost = choices("Cost", ("unit", "length", "specific"))


def _print(payload: dict) -> None:
    """The measures as JSON on stdout, printed as they are (a pattern may hold any characters)."""
    print(json.dumps(payload, indent=2))


@app.command("score-summary")
def score_summary(
    summary: Path = typer.Option(..., "--summary", help="summary file: `items separated by spaces<TAB>count` per line"),
    sequences: Path = typer.Option(..., "--sequences", help="dataset D: one element (sequence) per line"),
    taxonomy: Path = typer.Option(..., "--taxonomy", help="taxonomy: `child parent` per line"),
    length: Optional[int] = typer.Option(
        None, "--length", min=1, help="elements of D are the windows of this many consecutive items of each line"
    ),
) -> None:
    """Print compactness, coverage, relative coverage and accuracy (eq. 8.1-8.9) of a summary as JSON."""
    from ..summary import api

    try:
        _print(api.score_files(summary, sequences, taxonomy, length))
    except OSError as error:
        raise fail(f"{error.filename or summary}: {error.strerror or error}")


@app.command("summarize")
def summarize(
    sequences: Optional[Path] = typer.Option(None, "--sequences", help="dataset D: one element per line"),
    taxonomy: Optional[Path] = typer.Option(None, "--taxonomy", help="taxonomy: `child parent` per line"),
    k: Optional[int] = typer.Option(None, "--k", min=1, help="at most this many tuples (top-K summary)"),
    method: Method = typer.Option("greedy", "--method", help="how the summary is chosen"),
    min_accuracy: Optional[float] = typer.Option(
        None, "--min-accuracy", min=0.0, max=1.0, help="instead of --k: the smallest summary with this accuracy"
    ),
    out: Optional[Path] = typer.Option(None, "--summary", "--out",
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
    gap: bool = typer.Option(False, "--optimality-gap", "--gap",
                             help="also solve the exact MILP on the same candidates and report the gap"),
    time_limit: float = typer.Option(60.0, "--time-limit", help="seconds for the MILP"),
) -> None:
    """Choose a summary of D (top-K, knapsack, exact, or minimal for an accuracy), write it and print its measures."""
    from ..summary import api

    if min_accuracy is not None and (k is not None or budget is not None):
        raise fail("--min-accuracy chooses the smallest summary: give it without --k or --budget")
    if min_accuracy is None and k is None and budget is None:
        raise fail("give --k (or --budget) for a top-K summary, or --min-accuracy for the smallest one")
    options = dict(k=k, method=method.value, min_accuracy=min_accuracy, budget=budget, cost=cost.value,
                   candidates=candidates, min_freq=min_freq, gap=gap, time_limit=time_limit)
    if db is not None:
        if length is None or team is None:
            raise fail("--db needs --team and --length")
        from ..summary import windows

        if not db.exists():
            raise fail(f"{db}: no such database")
        result = windows.summarize_team(db, team=team, length=length, log_id=log, **options)
    else:
        if sequences is None or taxonomy is None:
            raise fail("give --sequences and --taxonomy, or --db with --team and --length")
        try:
            result = api.summarize_files(sequences, taxonomy, length=length, **options)
        except OSError as error:
            raise fail(f"{error.filename or sequences}: {error.strerror or error}")
    if out is not None:
        from ..summary import store

        store.write_summary(out, result.summary)
    _print(result.report())
