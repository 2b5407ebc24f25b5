"""Every error pylogmine raises for a user's input derives from PylogmineError.

The command line catches this one class and prints its message as one line (exit 1); anything else is a bug
and keeps its traceback. Each subclass names what was wrong; the message names the file and line or entry.
The old bases (ValueError, RuntimeError) stay for code that caught those.
"""

from __future__ import annotations

from pathlib import Path


class PylogmineError(Exception):
    """A user's input, file or request that pylogmine refuses; the message is one line that says why."""


class LogFormatError(PylogmineError, ValueError):
    """A log file that cannot be loaded as it is; the message names the file and the line."""

    def __init__(self, path: Path | str, line: int | None, reason: str) -> None:
        self.path = Path(path)
        self.line = line
        self.reason = reason
        where = f"{self.path}:{line}" if line is not None else f"{self.path}"
        super().__init__(f"{where}: {reason}")


class IngestError(PylogmineError, ValueError):
    """A request that would load one match twice or contradict what is loaded."""


class DomainError(PylogmineError, ValueError):
    """A domain file that cannot be used; the message names the file and the entry."""


class InputError(PylogmineError, ValueError):
    """A sequence, taxonomy or pattern file that cannot be read; the message names the file and the line."""


class SchemaError(PylogmineError, RuntimeError):
    """The database was written by a newer pylogmine, or its schema history is inconsistent."""


class DatabaseError(PylogmineError, RuntimeError):
    """A database that cannot be opened as asked: not a DuckDB file, a URL, locked, or read-only for a write."""


class ViewError(PylogmineError, ValueError):
    """A view that cannot be rendered or created, or is not there; the message names the view."""


class OptionError(PylogmineError, ValueError):
    """Options or parameters that cannot be honoured together (a value out of range, an unknown choice)."""


class NotFoundError(PylogmineError, KeyError):
    """A name (view, action, team, model, run) that is not there; the message lists what is.

    A KeyError for callers that look names up, but printed as its message: KeyError's own str() quotes it.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class RunError(PylogmineError, RuntimeError):
    """A run that cannot finish as asked: no solution within its limits, a worker that could not start."""
