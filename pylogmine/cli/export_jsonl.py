"""`pylogmine export-jsonl`: write matches in the domain-neutral line format (thesis Appendix A)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import app, fail, open_workspace, out_folder, print_plain


@app.command("export-jsonl")
def export_jsonl(
    db: Path = typer.Option(..., "--db", help="DuckDB database file"),
    out: Path = typer.Option(..., "--out", help="folder for the files, one <stem>.jsonl.gz per match"),
    match: Optional[list[str]] = typer.Option(None, "--match", help="log_id or stem of a match (default: all)"),
    plain: bool = typer.Option(False, "--plain", help="write .jsonl instead of .jsonl.gz"),
) -> None:
    """Write each match as one JSON object per line (TimeStamp, RecordType, fields)."""
    from rich.markup import escape

    from ..ingest.jsonl import export_jsonl as export
    from .progress import bars

    out_folder(out)
    with open_workspace(db, writes=False) as ws:
        logs = ws.con.execute("select log_id, stem from log order by stem").fetchall()
        if match:
            logs = [(i, s) for i, s in logs if i in match or s in match]
            if not logs:
                raise fail(f"no match {', '.join(match)} in {db}")
        with bars(transient=True) as progress:
            bar = progress.add_task("export-jsonl", total=len(logs))
            for log_id, stem in logs:
                path = out / f"{stem}.jsonl{'' if plain else '.gz'}"
                progress.update(bar, description=escape(f"writing {path.name}"))
                n = export(ws.con, log_id, path)
                progress.advance(bar)
                print_plain(f"{path}: {n:,} records")
