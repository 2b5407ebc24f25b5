"""`pylogmine score-summary` and `pylogmine summarize`: measure a summary, or choose the best one (thesis ch. 8-10)."""

from __future__ import annotations

import json
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

import typer

from .app import app, fail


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


@contextmanager
def interruptible() -> Iterator[None]:
    """Ctrl-C ends the command at once with one line and exit 130: DuckDB stops its query within a fraction of a
    second (raising "Query interrupted"), Python code raises KeyboardInterrupt; the private databases and their
    spill folders go with the process, and a database command's run is rolled back by its own handler."""
    try:
        yield
    except KeyboardInterrupt:
        raise _interrupted()
    except RuntimeError as error:
        if "interrupted" in str(error).lower():
            raise _interrupted()
        raise


def _interrupted() -> typer.Exit:
    fail("interrupted (Ctrl-C); nothing was written")
    return typer.Exit(code=130)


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
        with interruptible():
            measures = api.score_files(summary, sequences, taxonomy, length)
    except (OSError, ValueError) as error:
        raise fail(str(error))
    _print(measures, as_json)


@app.command("summarize")
def summarize(
    sequences: Optional[Path] = typer.Option(None, "--sequences", help="dataset D: one element per line"),
    taxonomy: Optional[Path] = typer.Option(None, "--taxonomy", help="taxonomy: `child parent` per line"),
    k: Optional[int] = typer.Option(None, "--k", min=1, help="at most this many tuples (top-K summary)"),
    method: str = typer.Option("greedy", "--method", help="greedy | knapsack | exact"),
    min_accuracy: Optional[float] = typer.Option(
        None, "--min-accuracy", min=0.0, max=1.0, help="instead of --k: the smallest summary with this accuracy"
    ),
    out: Optional[Path] = typer.Option(None, "--out", help="write the summary here: `pattern<TAB>Freq` per line"),
    length: Optional[int] = typer.Option(
        None, "--length", min=1, help="elements of D are windows of this many consecutive items (required with --db)"
    ),
    db: Optional[Path] = typer.Option(None, "--db", help="a pylogmine database: summarise a team's own windows"),
    team: Optional[str] = typer.Option(None, "--team", help="with --db: the team name (or side l / r)"),
    log: Optional[str] = typer.Option(None, "--log", help="with --db: the log id (default: the only one)"),
    cost: str = typer.Option("unit", "--cost", help="knapsack cost of a tuple: unit | length | specific"),
    budget: Optional[float] = typer.Option(None, "--budget", help="knapsack budget (default: --k)"),
    candidates: Optional[int] = typer.Option(
        None, "--candidates", min=1, help="only the N most frequent generalised patterns are candidates"
    ),
    min_freq: int = typer.Option(1, "--min-freq", min=1, help="candidates need Freq(s, D) at least this"),
    compare_exact: bool = typer.Option(
        False, "--compare-exact", help="also solve the exact MILP on the same candidates and report the gap to it"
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
    try:
        api.check_options(k=k, budget=budget, min_accuracy=min_accuracy, time_limit=time_limit)
    except ValueError as error:
        raise fail(str(error))
    options = dict(k=k, method=method, min_accuracy=min_accuracy, budget=budget, cost=cost,
                   candidates=candidates, min_freq=min_freq, gap=compare_exact, time_limit=time_limit)
    if db is not None and (length is None or team is None):
        raise fail("--db needs --team and --length")
    if db is None and (sequences is None or taxonomy is None):
        raise fail("give --sequences and --taxonomy, or --db with --team and --length")
    try:
        with interruptible():
            if db is not None:
                from ..summary import windows

                if not db.exists():
                    raise FileNotFoundError(f"{db}: no such database")
                result = windows.summarize_team(db, team=team, length=length, log_id=log, **options)
            else:
                assert sequences is not None and taxonomy is not None
                result = api.summarize_files(sequences, taxonomy, length=length, **options)
    except typer.Exit:
        raise
    except (OSError, ValueError, RuntimeError) as error:
        raise fail(str(error))
    if out is not None:
        from ..summary import store

        try:
            store.write_summary(out, result.summary)
        except OSError as error:
            raise fail(f"{out}: {error.strerror or error}")
    _print(result.report(), as_json)
