"""Progress reports from library code: the `progress(stage, done, total)` callable every long step takes.

The library draws nothing (it does not import rich): a command passes a callable that draws bars on a terminal,
a test one that records the calls. What every caller can rely on:

* `stage` names a step that really happens (a view computed for a match, a pattern length counted, a greedy
  pick); each stage is first reported at done 0 with its `total`, its `done` never goes down, never passes
  `total`, and ends at it;
* `done` is fractional while one long DuckDB query runs: DuckDB's own estimate of how much of the query is done
  (`watched`; coarse for some queries, and none for others), so a bar moves during a query of many seconds
  instead of jumping when it returns;
* `total` is None while a stage cannot know its size (a greedy cover stops when it reaches its target, patterns
  are counted on demand); it ends with what it counted as its total.

During a query the callable is called from a helper thread (the one watching the query), never from two threads
at once: the helper is stopped before the library reports again.
"""

from __future__ import annotations

import math
import threading
import time
from contextlib import contextmanager
from typing import Callable, Iterator, Optional

import duckdb

from . import db

#: (stage, done, total) -> None
Progress = Callable[[str, float, Optional[int]], None]

#: A build's own stages besides one per view computed: creating the relations, and the commits (one a match)
VIEWS = "views"
COMMIT = "commit"
#: A build inside another step (a count or a summary on views not built yet) reports as "build <stage>"
BUILD = "build "

#: How often a running query's share is read (seconds): often enough that a bar never stands still for long,
#: rare enough to cost nothing.
POLL_SECONDS = 0.5
#: A running query's share is reported at most up to this: the caller reports the whole step once it returned.
_RUNNING_AT_MOST = 0.99


def report(progress: Progress | None, stage: str, done: float, total: int | None) -> None:
    """Call `progress` when there is one."""
    if progress is not None:
        progress(stage, done, total)


def prefixed(progress: Progress | None, prefix: str) -> Progress | None:
    """The same listener hearing another step's stages under `prefix` (a count's "build action_symbol")."""
    if progress is None:
        return None
    listener = progress
    return lambda stage, done, total: listener(prefix + stage, done, total)


@contextmanager
def tracking(con: duckdb.DuckDBPyConnection, progress: Progress | None) -> Iterator[None]:
    """Let DuckDB measure the queries of the block (without printing its own bar: stdout may be JSON) when someone
    listens; `watched` reads the measure."""
    with db.settings(con, enable_progress_bar=progress is not None, enable_progress_bar_print=False):
        yield


@contextmanager
def _polling(poll: Callable[[], bool], name: str) -> Iterator[None]:
    """Call `poll` every POLL_SECONDS from a helper thread while the block runs, until it returns False; the
    helper has stopped when the block is left."""
    stop = threading.Event()

    def loop() -> None:
        while not stop.wait(POLL_SECONDS) and poll():
            pass

    helper = threading.Thread(target=loop, name=f"pylogmine-progress-{name}", daemon=True)
    helper.start()
    try:
        yield
    finally:
        stop.set()
        helper.join()


@contextmanager
def watched(con: duckdb.DuckDBPyConnection, progress: Progress | None, stage: str, done: float,
            total: int | None, share: float = 1.0) -> Iterator[None]:
    """While the block runs one query on `con`, report `stage` at `done` + `share` x (DuckDB's estimate of the
    query's part done), every POLL_SECONDS and only when it moved; inside `tracking`, or DuckDB measures nothing.

    The caller reports the step's end itself, after the block: the helper thread is stopped first."""
    if progress is None:
        yield
        return
    reached = [0.0]

    def poll() -> bool:
        try:
            percent = con.query_progress()
        except duckdb.Error:  # the connection closed or the query was interrupted meanwhile
            return False
        part = min(percent / 100.0, _RUNNING_AT_MOST)
        if part >= reached[0] + 0.01:
            reached[0] = part
            progress(stage, done + share * part, total)
        return True

    with _polling(poll, stage):
        yield


@contextmanager
def clocked(progress: Progress | None, stage: str, limit: float) -> Iterator[None]:
    """For a solver that says nothing until it returns but stops at a time limit: report the seconds it has run of
    `limit` while the block runs, and the whole limit once it returned."""
    total = max(1, math.ceil(limit))
    report(progress, stage, 0, total)
    if progress is None:
        yield
        return
    started = time.perf_counter()

    def poll() -> bool:
        progress(stage, min(time.perf_counter() - started, total * _RUNNING_AT_MOST), total)
        return True

    with _polling(poll, stage):
        yield
    progress(stage, total, total)


class Steps:
    """Stages counted in steps, reported as they advance; a step that is one query is `watched`.

    The library's usual shape: announce every stage with its total (the display shows what is coming), then
    advance them one step (or a share of a step) at a time. Without `con` (pure Python steps) nothing is watched."""

    def __init__(self, con: duckdb.DuckDBPyConnection | None, progress: Progress | None,
                 totals: dict[str, int | None]) -> None:
        self.con, self.progress = con, progress
        self.totals = dict(totals)
        self.done = dict.fromkeys(self.totals, 0.0)
        for stage, total in self.totals.items():
            report(progress, stage, 0, total)

    def advance(self, stage: str, share: float = 1.0) -> None:
        """`share` of a step of `stage` is done."""
        self.done[stage] += share
        report(self.progress, stage, self.done[stage], self.totals[stage])

    def finish(self, stage: str, counted: int | None = None) -> None:
        """The stage is over (it may end early: a pattern length with nothing left to count); a stage of unknown
        size ends at what it `counted`, which becomes its total."""
        total = self.totals[stage]
        if total is None:
            self.totals[stage] = total = int(counted if counted is not None else self.done[stage])
        self.done[stage] = float(total)
        report(self.progress, stage, self.done[stage], total)

    @contextmanager
    def step(self, stage: str, share: float = 1.0) -> Iterator[None]:
        """The block is `share` of a step of `stage`; while its query runs, DuckDB's estimate is reported."""
        if self.con is None:
            yield
        else:
            with watched(self.con, self.progress, stage, self.done[stage], self.totals[stage], share):
                yield
        self.advance(stage, share)

    def run(self, stage: str, sql: str, params: object = None, share: float = 1.0) -> duckdb.DuckDBPyConnection:
        """Run one query as `share` of a step of `stage` (see `step`)."""
        assert self.con is not None
        with self.step(stage, share):
            return self.con.execute(sql, params) if params is not None else self.con.execute(sql)
