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

import _thread
import signal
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
    """The first stopping signal a command received, if any."""

    signum: int | None = None


@contextmanager
def signals_stop_queries(stop: Stop) -> Iterator[None]:
    """Make Ctrl-C, SIGTERM and SIGHUP stop a running DuckDB query as well as Python code, and record which came.

    A Python signal handler runs only when the main thread is back in the interpreter, never while DuckDB
    computes. So the signals are blocked here and a watcher thread waits for them: on the first it interrupts every
    open connection (the query raises duckdb.InterruptException) and then the main thread (KeyboardInterrupt in
    Python code); later ones are dropped while the command unwinds. The command's transaction is rolled back when
    its connection closes, and the process then exits normally, so its spill folder is removed (pylogmine.spill).
    A signal whose handler is not the default one (SIGHUP ignored under nohup, a host's own handler) is left alone.
    """
    watched = {s for s in STOPS if signal.getsignal(s) is _DEFAULT_HANDLERS.get(s, signal.SIG_DFL)}
    if (threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask")
            or signal.SIGINT not in watched):
        yield  # not the console's main thread (a test runner's worker, a host that handles SIGINT itself)
        return
    from .. import db

    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            info = signal.sigtimedwait(watched, 0.1)
            if info is not None and stop.signum is None:
                stop.signum = info.si_signo
                db.interrupt_all()
                _thread.interrupt_main()

    before = signal.pthread_sigmask(signal.SIG_BLOCK, watched)
    watcher = threading.Thread(target=watch, name="pylogmine-signals", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        done.set()
        if stop.signum is not None:  # the watcher's interrupt of the main thread, if still on its way, and more
            for signum in watched:
                signal.signal(signum, signal.SIG_IGN)
        watcher.join()
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


class Commands(TyperGroup):
    """The command group: PylogmineError becomes one line and exit 1; a stopping signal one line and 128 + it."""

    def invoke(self, ctx: Any) -> Any:
        stop = Stop()
        try:
            with signals_stop_queries(stop):
                return super().invoke(ctx)
        except (KeyboardInterrupt, duckdb.InterruptException, PylogmineError) as error:
            if stop.signum is None and not isinstance(error, (KeyboardInterrupt, duckdb.InterruptException)):
                print_error(str(error))
                raise typer.Exit(code=1) from None
            # once a signal came, whatever unwinds the command (a view's error that wraps DuckDB's interrupt) is it
            signum = stop.signum or signal.SIGINT
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # the watcher's second interrupt, if still on its way
            detail = getattr(error, "detail", None)
            print_plain(STOPS[signum] + (f": {detail}" if detail else ""), stderr=True)
            raise typer.Exit(code=128 + signum) from None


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


@app.callback()
def options(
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

    read_only = not writes and db.exists() and not database.writable(db)
    ws = pylogmine.open(db, domain=domain, read_only=read_only)
    try:
        yield ws
    finally:
        ws.close()
