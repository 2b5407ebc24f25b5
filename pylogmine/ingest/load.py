"""Loading matches: pair files by stem, parse each into staging tables, then write one transaction.

Every format is an adapter: `parse(cursor, source, lenient, schema)` checks a file and stages its typed rows,
and the object it returns gives the log row's columns it knows (`log_row`) and writes its rows (`write`).
Everything else is here, once for every format: reading and hashing the files (a match's id is the hash of
their text, whatever a file claims), "already loaded", --replace, checking that an rcg and an rcl are of one
match, the log row, the transaction and the row counts. Parsing happens in an in-memory stage before
anything touches the real tables (the rcg and the rcl on two threads, each with its own cursor), so a bad
file leaves the database exactly as it was.
"""

from __future__ import annotations

import hashlib
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Protocol

import duckdb

from .. import db
from ..errors import IngestError, PylogmineError
from ..progress import Progress, Steps
from .checks import Column, read_schema
from .jsonl import parse_jsonl
from .rcg import parse_rcg
from .rcl import parse_rcl, teams_from_stem
from .source import (
    LogFormatError,
    SourceText,
    file_hash,
    file_kind,
    match_stem,
    read_file,
    read_source,
    stage,
)

TABLES = ["log", "player_type", "env_state", "agent_state", "agent_action", "referee_event", "team_event"]
#: A match's progress stages (each counts matches): its files read, parsed and checked, written (committed)
READ, PARSE, WRITE = "read match files", "parse and check", "write matches"
PHASES = (READ, PARSE, WRITE)



class Parsed(Protocol):
    """What an adapter's parse leaves: one file's rows staged and checked, waiting for the transaction."""

    kind: str
    skipped: list[tuple[int, str]]

    @property
    def teams(self) -> list[str]: ...

    def log_row(self, team_l: str | None, team_r: str | None) -> dict[str, Any]: ...

    def write(self, con: duckdb.DuckDBPyConnection, log_id: str, team_l: str | None, team_r: str | None) -> None: ...


Adapter = Callable[[duckdb.DuckDBPyConnection, SourceText, bool, dict[str, list[Column]]], Parsed]
ADAPTERS: dict[str, Adapter] = {"rcg": parse_rcg, "rcl": parse_rcl, "jsonl": parse_jsonl}


class IngestInterrupted(IngestError, KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) during an ingest: the match being loaded was rolled back; `detail` says what was and
    was not written, which the command line prints after the signal's word."""

    def __init__(self, detail: str) -> None:
        self.detail = detail
        super().__init__(f"interrupted: {detail}")


@dataclass
class IngestResult:
    """What happened to one match."""

    stem: str
    log_id: str
    status: str                       # 'loaded', 'replaced' or 'already loaded'
    files: list[str]
    missing: list[str]                # 'rcg' and/or 'rcl' when a match has only one of them
    rows: dict[str, int] = field(default_factory=dict)
    skipped_lines: list[tuple[str, int, str]] = field(default_factory=list)


def group_by_match(paths: list[Path]) -> dict[str, dict[str, Path]]:
    """Pair files of one match by their stem; two files of one kind for one stem is an error."""
    groups: dict[str, dict[str, Path]] = {}
    for path in paths:
        if path.is_dir():
            raise LogFormatError(path, None, "is a folder: pass the files (e.g. DIR/*.rcg.gz DIR/*.rcl.gz)")
        if not path.exists():
            raise LogFormatError(path, None, "no such file")
        kind = file_kind(path)
        group = groups.setdefault(match_stem(path), {})
        if kind in group:
            raise LogFormatError(path, None, f"a second {kind} file for match {match_stem(path)} (also {group[kind]})")
        group[kind] = path
    return groups


def ingest_paths(con: duckdb.DuckDBPyConnection, paths: list[Path], replace: bool = False,
                 lenient: bool = False, progress: Progress | None = None) -> list[IngestResult]:
    """Load every match of `paths`, one transaction each; a refusal says which matches were loaded before it.

    `progress(stage, done, total)` (pylogmine.progress) hears of READ, PARSE and WRITE, each counting matches (a
    match already loaded counts as done at once)."""
    groups = group_by_match(paths)
    for files in groups.values():
        if "jsonl" in files and len(files) > 1:
            raise LogFormatError(files["jsonl"], None, "a .jsonl match cannot be paired with rcg/rcl files")
    schema = read_schema(con, TABLES)
    results: list[IngestResult] = []
    steps = Steps(con, progress, dict.fromkeys(PHASES, len(groups)))
    with ThreadPoolExecutor(2) as pool:  # a match's two files are read, then parsed, side by side
        for stem, files in groups.items():
            try:
                results.append(ingest_match(con, pool, schema, stem, files, replace=replace, lenient=lenient,
                                            steps=steps))
            except KeyboardInterrupt:
                raise IngestInterrupted(f"nothing of match {stem} was written{_before(results)}") from None
            except PylogmineError as error:
                if not any(r.status != "already loaded" for r in results):
                    raise
                raise _with_note(error, _before(results)) from error
    return results


def _before(results: list[IngestResult]) -> str:
    done = [r.stem for r in results if r.status != "already loaded"]
    return f"; loaded before it: {', '.join(done)}" if done else ""


def _with_note(error: PylogmineError, note: str) -> PylogmineError:
    """The same refusal, saying what the command had loaded (committed) before it."""
    if isinstance(error, LogFormatError):
        return LogFormatError(error.path, error.line, error.reason + note)
    return type(error)(f"{error}{note}")


def _on_stage(con: duckdb.DuckDBPyConnection, kind: str, source: SourceText, lenient: bool,
              schema: dict[str, list[Column]], cursors: list[duckdb.DuckDBPyConnection]) -> Parsed:
    """Run a format's adapter on its own cursor, in its stage database (DuckDB runs cursors side by side)."""
    cursor = con.cursor()
    cursors.append(cursor)
    try:
        cursor.execute(f"use {stage(kind)}")
        return ADAPTERS[kind](cursor, source, lenient, schema)
    finally:
        cursor.close()


def _loaded_from(con: duckdb.DuckDBPyConnection, hashes: dict[str, str]) -> str | None:
    """The match loaded from exactly these files (by the hash of their bytes), if there is one."""
    row = con.execute(
        """
        select log_id from ingest_file
        group by log_id
        having count(*) = len($kinds)
           and count(*) filter (where list_contains($pairs, kind || ':' || file_hash)) = len($kinds)
        limit 1
        """,
        {"kinds": list(hashes), "pairs": [f"{k}:{h}" for k, h in hashes.items()]},
    ).fetchone()
    return row[0] if row else None


def match_id(sources: dict[str, SourceText]) -> str:
    """A match's id: the hash of its files' text (decompressed), so the same match from plain or gzip files, or
    from a copy under another name, is the same match, and a file cannot claim to be another."""
    return hashlib.blake2b("|".join(f"{k}:{s.digest}" for k, s in sorted(sources.items())).encode(),
                           digest_size=8).hexdigest()


def ingest_match(con: duckdb.DuckDBPyConnection, pool: ThreadPoolExecutor, schema: dict[str, list[Column]],
                 stem: str, files: dict[str, Path], replace: bool = False, lenient: bool = False,
                 steps: Steps | None = None) -> IngestResult:
    """Load one match (an rcg, an rcl, both, or a JSONL file) in one transaction, using the pool's two threads;
    a step of each of `steps`' PHASES."""
    steps = steps or Steps(con, None, dict.fromkeys(PHASES, 1))
    kinds = sorted(files)
    stored = dict(zip(kinds, pool.map(lambda k: read_file(files[k]), kinds)))
    hashes = dict(zip(kinds, pool.map(lambda k: file_hash(stored[k]), kinds)))  # zlib, blake2b free the GIL
    missing = [k for k in ("rcg", "rcl") if k not in files and "jsonl" not in files]
    known = _loaded_from(con, hashes)
    if known is not None and not replace:  # the very files loaded before: no need to read their text
        _skip(steps)
        return IngestResult(stem, known, "already loaded", [str(p) for p in files.values()], missing)
    sources = dict(zip(kinds, pool.map(lambda k: read_source(files[k], lenient, stored.pop(k)), kinds)))
    steps.advance(READ)
    log_id = match_id(sources)
    result = IngestResult(stem, log_id, "loaded", [str(p) for p in files.values()], missing)
    if con.execute("select count(*) from log where log_id = ?", [log_id]).fetchone()[0]:
        if not replace:
            result.status = "already loaded"
            _skip(steps, READ)
            return result
        result.status = "replaced"
    # the same match loaded before from other files (say its rcl alone): one match, one log row
    others = [row[0] for row in con.execute(
        "select log_id from log where stem = ? and log_id <> ? order by log_id", [stem, log_id]).fetchall()]
    if others and not replace:
        raise IngestError(f"match {stem} is already loaded as log {', '.join(others)} from other files; "
                          "use --replace to load it from these")
    old_ids = ([log_id] if result.status == "replaced" else []) + others
    if others:
        result.status = "replaced"
    # rows carry their own order (line_no, cycle, stopped): let DuckDB insert them in parallel
    with db.settings(con, preserve_insertion_order=False):
        for kind in kinds:
            con.execute(f"attach ':memory:' as {stage(kind)}")
        try:
            parsed = _parse_and_write(con, pool, schema, log_id, stem, files, sources, hashes, lenient, old_ids,
                                      steps)
        finally:
            for kind in kinds:
                con.execute(f"detach {stage(kind)}")
    for kind, info in parsed.items():
        skipped = [*sources[kind].skipped, *info.skipped]
        result.skipped_lines.extend((str(files[kind]), line, reason) for line, reason in skipped)
    for table in TABLES:
        result.rows[table] = con.execute(f"select count(*) from {table} where log_id = ?", [log_id]).fetchone()[0]
    return result


def _skip(steps: Steps, *done: str) -> None:
    """A match found already loaded: what is left of its phases is done at once."""
    for phase in PHASES:
        if phase not in done:
            steps.advance(phase)


def _settle(jobs: dict[str, Future], cursors: list[duckdb.DuckDBPyConnection]) -> None:
    """After a failure: stop the parses still running and wait for them, so their stages can be detached."""
    for cursor in cursors:
        try:
            cursor.interrupt()
        except duckdb.Error:  # closed already
            pass
    for job in jobs.values():
        try:
            job.result()
        except BaseException:  # noqa: BLE001 - the first failure is the one reported
            pass


def _parse_and_write(con: duckdb.DuckDBPyConnection, pool: ThreadPoolExecutor, schema: dict[str, list[Column]],
                     log_id: str, stem: str, files: dict[str, Path], sources: dict[str, SourceText],
                     hashes: dict[str, str], lenient: bool, old_ids: list[str], steps: Steps) -> dict[str, Parsed]:
    """Parse on the pool's two threads while this one writes what is ready, all in one transaction: the
    rcg's rows are written while the rcl is parsed (the rcg's team line names the teams).

    While two files are parsed, each query gets half of DuckDB's threads: two queries on all of them would
    fight over the cores (~5% more CPU on two); the writes get them all back.
    """
    kinds = sorted(files)  # rcg before rcl
    cursors: list[duckdb.DuckDBPyConnection] = []
    threads = con.execute("select current_setting('threads')").fetchone()[0]
    jobs: dict[str, Future] = {}
    try:
        # a lone file (a JSONL match) keeps all the threads
        with db.settings(con, threads=max(1, threads // len(kinds))):
            jobs.update({k: pool.submit(_on_stage, con, k, sources[k], lenient, schema, cursors) for k in kinds})
            first = jobs[kinds[0]].result()
        con.execute("begin transaction")
        try:
            for old in old_ids:
                for table in [*TABLES, "ingest_file"]:
                    con.execute(f"delete from {table} where log_id = ?", [old])
            written = set()
            if first.kind == "rcg" and len(first.teams) == 2:
                first.write(con, log_id, *first.teams)
                written.add(first.kind)
            parsed = {k: job.result() for k, job in jobs.items()}
            steps.advance(PARSE)
            check_pair(files, sources, parsed)
            team_l, team_r = _teams(stem, parsed)
            _insert_log(con, log_id, stem, files, parsed, team_l, team_r)
            con.executemany("insert into ingest_file values (?, ?, ?)", [[log_id, k, h] for k, h in hashes.items()])
            for kind, info in parsed.items():
                if kind not in written:
                    info.write(con, log_id, team_l, team_r)
            steps.run(WRITE, "commit")
        except BaseException:  # an interrupt too: nothing of the match stays
            con.execute("rollback")
            raise
    except BaseException:
        _settle(jobs, cursors)
        raise
    return parsed


def check_pair(files: dict[str, Path], sources: dict[str, SourceText], parsed: dict[str, Parsed]) -> None:
    """An rcg and an rcl of one stem must be of one match: the rcl's teams are the rcg's, and (unless lenient
    mode cut either file) both end at the same cycle and the rcl's referee counts the rcg's goals."""
    rcg, rcl = parsed.get("rcg"), parsed.get("rcl")
    if rcg is None or rcl is None:
        return
    record = f"the game record {files['rcg'].name}"
    if len(rcg.teams) == 2:
        stranger = [t for t in rcl.teams if t not in rcg.teams]
        if stranger:
            raise LogFormatError(files["rcl"], None, f"commands of team {stranger[0]}, but {record} is a match of "
                                 f"{rcg.teams[0]} and {rcg.teams[1]}: the two files are of different matches")
    if any(s.skipped for s in sources.values()) or rcg.skipped or rcl.skipped:
        return
    if rcg.last_cycle is not None and rcl.last_cycle is not None and abs(rcg.last_cycle - rcl.last_cycle) > 1:
        raise LogFormatError(files["rcl"], None, f"it ends at cycle {rcl.last_cycle}, but {record} ends at "
                             f"{rcg.last_cycle}: the two files are of different matches")
    final = rcg.final_team
    if final is not None and (final["score_l"], final["score_r"]) != rcl.goals:
        raise LogFormatError(files["rcl"], None, f"its referee counts {rcl.goals[0]}-{rcl.goals[1]} goals, but "
                             f"{record} ends {final['score_l']}-{final['score_r']}: the two files are of different matches")


def _teams(stem: str, parsed: dict[str, Parsed]) -> tuple[str | None, str | None]:
    rcg, rcl, jsonl = parsed.get("rcg"), parsed.get("rcl"), parsed.get("jsonl")
    if jsonl is not None:
        log = jsonl.log_row(None, None)
        return log.get("team_l"), log.get("team_r")
    if rcg is not None and len(rcg.teams) == 2:
        return rcg.teams[0], rcg.teams[1]
    left, right = teams_from_stem(stem)
    if rcl is not None and rcl.teams:
        known = set(rcl.teams)
        if left in known or right in known:
            return left, right
        return rcl.teams[0], rcl.teams[1] if len(rcl.teams) > 1 else right
    return left, right


def _insert_log(con: duckdb.DuckDBPyConnection, log_id: str, stem: str, files: dict[str, Path],
                parsed: dict[str, Parsed], team_l: str | None, team_r: str | None) -> None:
    """The match's log row: what each file knows, the cycles spanning them all."""
    row: dict[str, Any] = {}
    cycles = []
    for info in parsed.values():
        part = info.log_row(team_l, team_r)
        cycles += [part.pop(k) for k in ("first_cycle", "last_cycle") if k in part]
        row.update(part)
    cycles = [c for c in cycles if c is not None]
    row.update({"log_id": log_id, "stem": stem, "team_l": team_l, "team_r": team_r,
                "first_cycle": min(cycles) if cycles else None, "last_cycle": max(cycles) if cycles else None})
    for kind, path in files.items():
        row[f"{kind}_file"] = str(path)
    names = list(row)
    con.execute(f"insert into log ({', '.join(names)}, ingested_at) values ({', '.join('?' for _ in names)}, "
                "current_timestamp)", [row[n] for n in names])
