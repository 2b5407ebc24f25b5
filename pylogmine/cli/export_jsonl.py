"""`pylogmine export-jsonl`: write matches in the domain-neutral line format (thesis Appendix A)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import app, console, fail, open_workspace


@app.command("export-jsonl")
def export_jsonl(
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    out: Path = typer.Option(..., "--out", help="folder for the files, one <stem>.jsonl.gz per match"),
    match: Optional[list[str]] = typer.Option(None, "--match", help="log_id or stem of a match (default: all)"),
    plain: bool = typer.Option(False, "--plain", help="write .jsonl instead of .jsonl.gz"),
) -> None:
    """Write each match as one JSON object per line (TimeStamp, RecordType, fields)."""
    from ..ingest.jsonl import export_jsonl as export

    with open_workspace(db) as ws:
        logs = ws.con.execute("select log_id, stem from log order by stem").fetchall()
        if match:
            logs = [(i, s) for i, s in logs if i in match or s in match]
            if not logs:
                raise fail(f"no match {', '.join(match)} in {db}")
        for log_id, stem in logs:
            path = out / f"{stem}.jsonl{'' if plain else '.gz'}"
            n = export(ws.con, log_id, path)
            console.print(f"{path}: {n:,} records", highlight=False)
