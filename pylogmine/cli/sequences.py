"""`pylogmine mine` and `pylogmine export-sequences`: generalised sequence counting (thesis ch. 7-8.1)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import app, fail, print_plain
from .progress import stage_bars


@app.command()
def mine(
    sequences: Optional[Path] = typer.Option(None, "--sequences", help="file mode: .seq(.gz), one sequence a line"),
    taxonomy: Optional[Path] = typer.Option(None, "--taxonomy", help="file mode: .tax(.gz), `child parent` lines"),
    db: Optional[Path] = typer.Option(None, "--db", help="database mode: count the database's action_symbol sequences"),
    team: Optional[str] = typer.Option(None, "--team", help="database mode: only this team's players"),
    min_support: int = typer.Option(..., "--min-support", help="sigma: sequences (or windows) a pattern needs"),
    gap: int = typer.Option(0, "--gap", help="gamma: most items skipped between two pattern items"),
    max_len: int = typer.Option(3, "--max-len", help="lambda: longest pattern (patterns have 2 or more items)"),
    occurrences: bool = typer.Option(
        False, "--occurrences", help="count windows of consecutive items (the thesis' Freq) instead of sequences"
    ),
    closed: bool = typer.Option(
        False, "--closed", help="drop a pattern when a child on one position has the same support"
    ),
    out: Optional[Path] = typer.Option(None, "--patterns",
                                       help="write `items<TAB>support` lines to this file (.gz to compress)"),
    threads: Optional[int] = typer.Option(None, "--threads", min=1, help="DuckDB threads (default: all cores)"),
    as_json: bool = typer.Option(False, "--json", help="print the run's sizes as one JSON object on stdout"),
) -> None:
    """Count every frequent generalised pattern of length 2..max-len, DESQ-exact, in DuckDB."""
    from ..sequences.counting import MiningParams

    params = MiningParams(min_support, gap, max_len, occurrences=occurrences, closed=closed)
    params.check()
    file_mode = sequences is not None or taxonomy is not None
    if file_mode == (db is not None):
        raise fail("give either --sequences and --taxonomy (file mode) or --db (database mode)")
    try:
        if file_mode:
            if sequences is None or taxonomy is None:
                raise fail("file mode needs both --sequences and --taxonomy")
            if out is None:
                raise fail("file mode needs --patterns FILE")
            if team is not None:
                raise fail("--team selects players of a database; file mode has none")
            from ..sequences.from_files import mine_files

            with stage_bars() as on_progress:
                result = mine_files(sequences, taxonomy, params, threads=threads, progress=on_progress)
            result.write(out)
            stats = result.stats
            where = str(out)
        else:
            from ..sequences.from_database import mine_database

            assert db is not None
            if not db.exists():
                raise fail(f"{db}: no such database")
            with stage_bars() as on_progress:
                run = mine_database(db, params, team=team, threads=threads, progress=on_progress)
            stats = run.stats
            where = f"{db}: table pattern, run_id {run.run_id}" if run.run_id is not None else \
                f"{db} is read-only: not stored"
            if out is not None:
                run.write(out)
                where += f", and {out}"
    except OSError as error:
        raise fail(f"{error.filename or out}: {error.strerror or error}")
    if as_json:
        import json

        print(json.dumps({
            "sequences": stats.n_sequences, "items": stats.n_items, "taxonomy_nodes": stats.n_nodes,
            "patterns": stats.n_patterns,
            "patterns_by_length": {str(k): n for k, n in sorted(stats.patterns_by_length.items())},
            "seconds": round(stats.seconds, 3), "output": where,
            "run_id": None if file_mode else run.run_id,
        }, indent=2))
        return
    lengths = ", ".join(f"length {k}: {n:,}" for k, n in sorted(stats.patterns_by_length.items()))
    print_plain(f"{stats.n_sequences:,} sequences, {stats.n_items:,} items, {stats.n_nodes:,} taxonomy nodes; "
                f"{stats.n_patterns:,} patterns ({lengths}) in {stats.seconds:.2f} s -> {where}", stderr=True)


@app.command("export-sequences")
def export_sequences(
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    out: Path = typer.Option(..., "--prefix", help="writes PREFIX.seq and PREFIX.tax"),
    team: Optional[str] = typer.Option(None, "--team", help="only this team's players"),
) -> None:
    """Write the action_symbol sequences and their taxonomy in the LASH/DESQ input format."""
    from ..sequences.from_database import export_database

    if not db.exists():
        raise fail(f"{db}: no such database")
    try:
        written = export_database(db, out, team=team)
    except OSError as error:
        raise fail(f"{error.filename or out}: {error.strerror or error}")
    print_plain(f"{written.seq_path}: {written.n_sequences:,} sequences, {written.n_items:,} items; "
                f"{written.tax_path}: {written.n_edges:,} edges")
