"""A workspace: one DuckDB database of matches plus the views rendered from one domain file.

It is the Python face of the project; everything it does is also reachable as SQL on the same file.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable

import duckdb

from . import db

if TYPE_CHECKING:
    import pandas as pd

    from .ingest import IngestResult


class Workspace:
    """Matches in a DuckDB file (or in memory), with the domain's views on top."""

    def __init__(self, path: str | Path | None = None, domain: str | Path | None = None,
                 read_only: bool = False) -> None:
        self.path = Path(path) if path is not None else None
        self.con: duckdb.DuckDBPyConnection = db.connect(self.path, read_only=read_only)
        self._domain_file = domain
        self._domain: dict[str, Any] | None = None
        if domain is not None:  # a file the user chose: refuse a bad one now, not at its first use
            self._domain = self.domain

    @property
    def domain(self) -> dict[str, Any]:
        """The checked domain file, read at first use: ingest needs none, and checking every expression
        with sqlglot costs a tenth of a second of every command. Without one named, the domain the database was
        last built from (pylogmine.domain.stored), else the shipped default."""
        if self._domain is None:
            from .domain.stored import database_domain

            self._domain = database_domain(self.con, self._domain_file)
        return self._domain

    # -- SQL -------------------------------------------------------------------------------------
    def sql(self, query: str, params: Iterable[Any] | None = None) -> "pd.DataFrame":
        """Run a query and return its rows as a DataFrame."""
        return self.con.execute(query, list(params) if params is not None else None).df()

    def table(self, name: str) -> "pd.DataFrame":
        """A whole table or view as a DataFrame (``schema.name`` for one outside the main schema); a view of sql/
        is built (or refreshed) first, so it is never stale."""
        from . import views

        if name in views.catalog(self.domain):
            self.build([name])
            return self.con.execute(f"select * from {views.qualified(name)}").df()
        return self.con.execute(f"select * from {db.identifier(name, 'table')}").df()

    def build(self, names: Iterable[str] | None = None, progress: Any = None,
              log_ids: Iterable[str] | None = None) -> Any:
        """Create what is missing or stale of the domain's views (default: all) and build their tables match by
        match (pylogmine.build); returns a BuildReport."""
        from .build import build

        return build(self.con, self.domain, names, progress=progress, log_ids=log_ids)

    def build_views(self, names: Iterable[str] | None = None, progress: Any = None) -> list[str]:
        """Build the domain's views (default: all); return their names in creation order."""
        return self.build(names, progress=progress).names

    # -- ingest ----------------------------------------------------------------------------------
    def ingest(self, paths: Iterable[str | Path] | str | Path, replace: bool = False,
               lenient: bool = False, progress: Any = None) -> list["IngestResult"]:
        """Load match files (.rcg/.rcl/.jsonl, plain or .gz), one transaction per match; `progress(stage, done,
        total)` hears of the matches read, parsed and written (pylogmine.ingest.load.PHASES)."""
        from .ingest import ingest_paths

        if isinstance(paths, (str, Path)):
            paths = [paths]
        return ingest_paths(self.con, [Path(p) for p in paths], replace=replace, lenient=lenient, progress=progress)

    # -- sequence counting -----------------------------------------------------------------------
    def mine(self, min_support: int, gap: int = 0, max_len: int = 3, team: str | None = None,
             occurrences: bool = False, closed: bool = False, progress: Any = None) -> "pd.DataFrame":
        """Count the generalised patterns of the action_symbol sequences (thesis ch. 7-8.1; pylogmine.sequences).

        The run is stored in the tables pattern_run and pattern (not on a read-only workspace); the frame is its
        patterns, most frequent first. `progress(stage, done, total)` hears of each stage (pylogmine.progress;
        mine_connection lists them).
        """
        from .sequences.counting import MiningParams
        from .sequences.from_database import mine_connection

        params = MiningParams(min_support, gap, max_len, occurrences=occurrences, closed=closed)
        return mine_connection(self.con, self.domain, params, team=team, progress=progress).patterns

    # -- summaries -------------------------------------------------------------------------------
    def summarize(self, team: str, length: int, k: int | None = None, progress: Any = None,
                  **options: Any) -> "pd.DataFrame":
        """Choose a summary of a team's action windows (thesis ch. 8-10; pylogmine.summary).

        Stored in summary_run / summary_element / summary_tuple (``select * from summary_measure``; not on a
        read-only workspace, where ``frame.attrs["run_id"]`` is None); the frame is the summary, one row per tuple
        in the order chosen, with its measures in ``frame.attrs``. `progress(stage, done, total)` hears of each
        stage (pylogmine.progress; summarize_connection lists them).
        """
        from .summary.windows import summarize_connection

        result = summarize_connection(self.con, self.domain, team, length, k=k, progress=progress, **options)
        frame = result.summary
        frame.attrs.update(result.report())
        return frame

    def next_action_priors(self, run_id: int) -> "pd.DataFrame":
        """P(next symbol | previous symbols) implied by a stored summary, one row per (prefix, next)."""
        from .summary.priors import priors_for_run

        return priors_for_run(self.con, run_id)

    # -- learning (Part I) -------------------------------------------------------------------------
    def learn(self, actions: Iterable[str] = ("kick",), **options: Any) -> Any:
        """Run the learning flow on this database's dataset views (pylogmine.learn.run_learning); returns a
        LearnResult (`.records`, `.frame()`, `.write(dir)`); pylogmine.report.write_report makes the HTML."""
        from .learn.flow import run_learning

        return run_learning(self.con, self.domain, actions, **options)

    def close(self) -> None:
        self.con.close()

    def __enter__(self) -> "Workspace":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open(path: str | Path | None = None, domain: str | Path | None = None,  # noqa: A001
         read_only: bool = False) -> Workspace:
    """Open a workspace on a .duckdb file (created if missing), or in memory when no path is given; read_only
    opens an existing file without writing to it (another process may hold it, or the file is not writable)."""
    return Workspace(path, domain, read_only)

