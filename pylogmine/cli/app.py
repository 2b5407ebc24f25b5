"""The typer application every command module registers on, and the one place errors reach the user.

A command raises PylogmineError (or returns `fail(...)` to raise) for anything the user can fix; the group below
prints its message as one line on stderr and exits 1. Usage errors (unknown option, bad value, a choice not in
the list) are click's and exit 2. Ctrl-C prints "interrupted" and exits 130, SIGTERM "terminated" and 143, SIGHUP
"hung up" and 129: the work of the command is in an open transaction that DuckDB rolls back when the connection
closes, so the database is as it was, and the process's spill folder goes at its exit. Anything else is a bug and
keeps its traceback.

User text (team names, paths, query results, messages that quote them) is printed as plain text, never as Rich
markup: a team named `[/]` must print as `[/]`.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Iterator, Optional

import duckdb
import typer
from rich.console import Console
from rich.text import Text
from typer.core import TyperGroup

from ..errors import DatabaseError, PylogmineError

if TYPE_CHECKING:
    from ..workspace import Workspace

console = Console()
err_console = Console(stderr=True)


def one_line(message: str) -> str:
    """A message on one line: DuckDB and sqlglot put context on further lines."""
    return " ".join(part.strip() for part in str(message).splitlines() if part.strip())


def print_error(message: str) -> None:
    """`error: <message>` on stderr, the message as plain text."""
    line = Text("error: ", style="bold red")
    line.append(one_line(message))
    err_console.print(line, highlight=False, soft_wrap=True)


def print_plain(text: str, stderr: bool = False, style: str | None = None) -> None:
    """One line of user text (paths, names, results), printed as it is."""
    (err_console if stderr else console).print(Text(text, style=style or ""), highlight=False, soft_wrap=True)


#: the signals that end a command cleanly, with what it prints; it exits 128 + the signal's number
STOPS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}
if hasattr(signal, "SIGHUP"):  # not on Windows
    STOPS[signal.SIGHUP] = "hung up"
_DEFAULT_HANDLERS = {signal.SIGINT: signal.default_int_handler}


@dataclass
class Stop:
    """The first stopping signal a command received, if any; whether (and where: frame, instruction) the handler
    raised KeyboardInterrupt in the main thread."""

    signum: int | None = None
    raised: bool = False
    where: tuple[Any, int] | None = None

    def still_in_the_call(self) -> bool:
        """Whether the main thread is still in the call it was in when the handler raised: DuckDB runs the
        handler from inside a query (it checks for signals) and may carry on with the KeyboardInterrupt dropped."""
        current = sys._current_frames().get(threading.main_thread().ident)  # CPython: the thread's running frame
        return (self.where is not None and current is self.where[0]
                and current.f_lasti == self.where[1])


@contextmanager
def signals_stop_queries(stop: Stop) -> Iterator[None]:
    """Make Ctrl-C, SIGTERM and SIGHUP stop a running DuckDB query as well as Python code, and record which came.

    A Python signal handler runs only when the main thread is back in the interpreter, never while DuckDB
    computes. So each signal also writes its number to a pipe (signal.set_wakeup_fd) that a watcher thread reads:
    on the first it interrupts every open connection (the query raises duckdb.InterruptException), and again every
    50 ms until the main thread has left the call it was in when the handler raised KeyboardInterrupt (a query
    clears an interrupt that comes as it starts, and DuckDB may drop the KeyboardInterrupt of a handler it ran
    itself); later signals are dropped while the command unwinds. No signal is blocked: worker
    processes would inherit the mask, and multiprocessing unblocks SIGINT and SIGTERM in the main thread when it
    starts its resource tracker. The command's transaction is rolled back when its connection closes and the
    process exits normally, so its spill folder is removed (pylogmine.spill). A signal whose handler is not the
    default one (SIGHUP ignored under nohup, a host's own handler) is left alone.
    """
    watched = {s for s in STOPS if signal.getsignal(s) is _DEFAULT_HANDLERS.get(s, signal.SIG_DFL)}
    if (threading.current_thread() is not threading.main_thread() or os.name != "posix"
            or signal.SIGINT not in watched):
        yield  # not the console's main thread (a test runner's worker, a host that handles SIGINT itself)
        return
    from .. import db

    def on_signal(signum: int, frame: Any) -> None:
        if stop.raised:
            return  # the command is already unwinding
        stop.signum, stop.raised = stop.signum or signum, True
        stop.where = (frame, frame.f_lasti) if frame is not None else None
        raise KeyboardInterrupt

    over = threading.Event()

    def watch() -> None:
        while (byte := os.read(reader, 1)) not in (b"", b"\0"):  # \0: the block is over
            stop.signum = stop.signum or byte[0]
            while not over.is_set() and (not stop.raised or stop.still_in_the_call()):
                db.interrupt_all()
                over.wait(0.05)

    reader, writer = os.pipe()
    os.set_blocking(writer, False)  # the C-level handler must never block
    before = {signum: signal.signal(signum, on_signal) for signum in watched}
    old_fd = signal.set_wakeup_fd(writer, warn_on_full_buffer=False)
    watcher = threading.Thread(target=watch, name="pylogmine-signals", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        for signum, handler in before.items():  # after a stop, more of them must not cut the unwinding short
            signal.signal(signum, signal.SIG_IGN if stop.signum is not None else handler)
        signal.set_wakeup_fd(old_fd)
        over.set()
        os.write(writer, b"\0")
        watcher.join()
        os.close(reader)
        os.close(writer)


class Commands(TyperGroup):
    """The command group: PylogmineError becomes one line and exit 1; a stopping signal one line and 128 + it."""

    def invoke(self, ctx: Any) -> Any:
        stop = Stop()
        try:
            with signals_stop_queries(stop):
                return super().invoke(ctx)
        except (KeyboardInterrupt, duckdb.InterruptException) as error:
            raise _stopped(stop, error) from None
        except typer.Exit:
            raise
        except Exception as error:
            # once a signal came, whatever unwinds the command is it: a view's error that wraps DuckDB's interrupt,
            # or the RuntimeError("Query interrupted") DuckDB raises when the handler it ran raised
            if stop.signum is not None:
                raise _stopped(stop, error) from None
            if isinstance(error, PylogmineError):
                print_error(str(error))
                raise typer.Exit(code=1) from None
            raise


def _stopped(stop: Stop, error: BaseException) -> typer.Exit:
    """Say which signal ended the command (and what an interrupted ingest had written); exit 128 + its number."""
    signum = stop.signum or signal.SIGINT
    detail = getattr(error, "detail", None)
    print_plain(STOPS[signum] + (f": {detail}" if detail else ""), stderr=True)
    return typer.Exit(code=128 + signum)


app = typer.Typer(
    name="pylogmine",
    cls=Commands,
    help="Model agent behaviour from action logs, SQL-first on DuckDB.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        from ..version import __version__

        print_plain(f"pylogmine {__version__}")
        raise typer.Exit()


#: the commands whose DuckDB connections read and write nothing but their database (and the spill folder): they
#: run without DuckDB's external access. ingest and demo read logs, export-parquet and spark write Parquet, sql runs
#: the user's own SQL, which may read a file.
DATABASE_ONLY = {"info", "build", "features", "render", "mine", "export-sequences", "summarize", "score-summary",
                 "learn", "export-jsonl"}


@app.callback()
def options(
    ctx: typer.Context,
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="print the version and exit"),
    memory_limit: Optional[str] = typer.Option(
        None, "--memory-limit", envvar="PYLOGMINE_MEMORY_LIMIT",
        help="DuckDB memory cap of every connection, e.g. 4GB (default: half the machine's memory, at most 8GB); "
             "past it DuckDB spills to the system temp directory"),
) -> None:
    """Model agent behaviour from action logs, SQL-first on DuckDB."""
    from .. import db

    try:
        db.set_memory_limit(memory_limit)
    except PylogmineError as error:
        raise typer.BadParameter(str(error), param_hint="--memory-limit") from None
    if ctx.invoked_subcommand in DATABASE_ONLY:
        db.set_external_access(False)
        ctx.call_on_close(lambda: db.set_external_access(True))  # a caller's own connections afterwards: as before


#: the largest seed an option takes: numpy and scikit-learn seeds are 32-bit
SEED = 2**32 - 1


def choices(name: str, values: Iterable[str]) -> Any:
    """An Enum of an option's allowed values: click then refuses any other with exit 2 and lists these."""
    return Enum(name, {value: value for value in values}, type=str)


def out_folder(out: Path) -> Path:
    """`--out` is a folder in every command: refuse an existing file before any work."""
    if out.exists() and not out.is_dir():
        raise fail(f"{out}: is a file; --out names a folder (created if missing)")
    return out


def fail(message: str) -> PylogmineError:
    """The error a command raises for a user's mistake: `raise fail("...")`; printed once, as one line."""
    return PylogmineError(message)


def check_database(db: Path) -> None:
    """Refuse a --db that is not a local DuckDB file (or a new one), before anything is read or created."""
    from .. import db as database

    if str(db) == ":memory:":
        raise DatabaseError("--db :memory: would vanish when the command ends: give a .duckdb file")
    database.check_location(db)


@contextmanager
def open_workspace(db: Path, must_exist: bool = True, domain: Path | None = None,
                   writes: bool = True) -> Iterator["Workspace"]:
    """A workspace on a database file, or a one-line error (missing, not a DuckDB file, newer schema, a URL).

    A command that only reads (`writes=False`) opens a file it may not write read-only, so reads work on it.
    """
    import pylogmine

    check_database(db)
    if must_exist and not db.exists():
        raise fail(f"{db}: no such database")
    from .. import db as database

    ws = pylogmine.open(db, domain=domain, read_only=not writes and database.reads_only(db))
    try:
        yield ws
    finally:
        ws.close()
