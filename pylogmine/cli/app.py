"""The typer application every command module registers on."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Iterator

import typer
from rich.console import Console

if TYPE_CHECKING:
    from ..workspace import Workspace

app = typer.Typer(
    name="pylogmine",
    help="Model agent behaviour from action logs, SQL-first on DuckDB.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()
err_console = Console(stderr=True)


def fail(message: str) -> "typer.Exit":
    """Print an error the way every command does and return the exit to raise."""
    err_console.print(f"[bold red]error:[/] {message}", highlight=False, soft_wrap=True)
    return typer.Exit(code=1)


@contextmanager
def open_workspace(db: Path, must_exist: bool = True, domain: Path | None = None) -> Iterator["Workspace"]:
    """A workspace on a database file, or a clean error (missing file, newer schema, not a DuckDB file)."""
    import duckdb

    import pylogmine

    from ..db import SchemaError

    if must_exist and not db.exists():
        raise fail(f"{db}: no such database")
    errors: tuple[type[Exception], ...] = (SchemaError, duckdb.Error)
    if domain is not None:  # only a chosen domain file is read at open (and needs sqlglot to be checked)
        from ..domain import DomainError

        errors += (DomainError,)
    try:
        ws = pylogmine.open(db, domain=domain)
    except errors as error:
        raise fail(f"{db}: {error}")
    try:
        yield ws
    finally:
        ws.close()
