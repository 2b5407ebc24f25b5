"""Loading matches: pair files by stem, parse each into staging tables, then write one transaction.

Parsing, checking and typing happen in an in-memory stage before anything touches the real tables (the
rcg and the rcl on two threads, each with its own cursor), and the inserts of one match run in a single
transaction, so a bad file leaves the database exactly as it was.
"""

from __future__ import annotations

import hashlib
import json
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Callable, TypeVar

import duckdb

from .. import db
from ..errors import IngestError
from .jsonl import ingest_jsonl
from .rcg import RcgInfo, insert_rcg, parse_rcg
from .rcl import RclInfo, insert_rcl, parse_rcl, teams_from_stem
from .result import TABLES, IngestResult
from .source import (
    LogFormatError,
    SourceText,
    file_kind,
    match_stem,
    read_source,
    stage,
)

T = TypeVar("T")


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
                 lenient: bool = False) -> list[IngestResult]:
    results = []
    with ThreadPoolExecutor(2) as pool:  # a match's two files are read, then parsed, side by side
        for stem, files in group_by_match(paths).items():
            if "jsonl" in files:
                if len(files) > 1:
                    raise LogFormatError(files["jsonl"], None, "a .jsonl match cannot be paired with rcg/rcl files")

                results.append(ingest_jsonl(con, stem, files["jsonl"], replace=replace))
            else:
                results.append(ingest_match(con, pool, stem, files, replace=replace, lenient=lenient))
    return results


def _on_stage(con: duckdb.DuckDBPyConnection, name: str, parse: Callable[..., T], *args: Any) -> T:
    """Run a parser on its own cursor, in the stage database `name` (DuckDB runs cursors side by side)."""
    cursor = con.cursor()
    try:
        cursor.execute(f"use {stage(name)}")
        return parse(cursor, *args)
    finally:
        cursor.close()


def ingest_match(con: duckdb.DuckDBPyConnection, pool: ThreadPoolExecutor, stem: str, files: dict[str, Path],
                 replace: bool = False, lenient: bool = False) -> IngestResult:
    """Load one match (an rcg, an rcl, or both) in one transaction, using the pool's two threads."""
    kinds = sorted(files)
    sources = dict(zip(kinds, pool.map(lambda k: read_source(files[k], lenient), kinds)))  # zlib, blake2b free the GIL
    log_id = hashlib.blake2b("|".join(f"{k}:{s.digest}" for k, s in sorted(sources.items())).encode(),
                             digest_size=8).hexdigest()
    result = IngestResult(stem, log_id, "loaded", [str(p) for p in files.values()],
                          [k for k in ("rcg", "rcl") if k not in files])
    if con.execute("select count(*) from log where log_id = ?", [log_id]).fetchone()[0]:
        if not replace:
            result.status = "already loaded"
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
            infos = _parse_and_write(con, pool, log_id, stem, files, sources, lenient, old_ids)
        finally:
            for kind in kinds:
                con.execute(f"detach {stage(kind)}")
    for kind, info in infos.items():
        skipped = [*sources[kind].skipped, *info.skipped]
        result.skipped_lines.extend((str(files[kind]), line, reason) for line, reason in skipped)
    for table in TABLES:
        result.rows[table] = con.execute(f"select count(*) from {table} where log_id = ?", [log_id]).fetchone()[0]
    return result


def _parse_and_write(con: duckdb.DuckDBPyConnection, pool: ThreadPoolExecutor, log_id: str, stem: str,
                     files: dict[str, Path], sources: dict[str, SourceText], lenient: bool,
                     old_ids: list[str]) -> dict[str, RcgInfo | RclInfo]:
    """Parse on the pool's two threads while this one writes what is ready, all in one transaction: the
    rcg's rows are written while the rcl is parsed (the rcg's team line names the teams).

    While both files are parsed, each query gets half of DuckDB's threads: two queries on all of them would
    fight over the cores (~5% more CPU on two); the writes get them all back.
    """
    threads = con.execute("select current_setting('threads')").fetchone()[0]
    with db.settings(con, threads=max(1, threads // 2)):
        rcg_job = pool.submit(_on_stage, con, "rcg", parse_rcg, sources["rcg"], lenient) if "rcg" in files else None
        rcl_job = pool.submit(_on_stage, con, "rcl", parse_rcl, sources["rcl"], lenient) if "rcl" in files else None
        rcg = rcg_job.result() if rcg_job else None
    con.execute("begin transaction")
    try:
        for old in old_ids:
            for table in TABLES:
                con.execute(f"delete from {table} where log_id = ?", [old])
        early = rcg is not None and rcg.team_l is not None
        if early:
            insert_rcg(con, log_id, rcg.team_l, rcg.team_r)
        rcl = rcl_job.result() if rcl_job else None
        team_l, team_r = _insert_log(con, log_id, stem, files, rcg, rcl)
        if rcg is not None and not early:
            insert_rcg(con, log_id, team_l, team_r)
        if rcl is not None:
            insert_rcl(con, log_id, team_l, team_r)
        con.execute("commit")
    except BaseException:  # an interrupt too: nothing of the match stays
        con.execute("rollback")
        raise
    return {k: v for k, v in (("rcg", rcg), ("rcl", rcl)) if v is not None}


def _teams(stem: str, rcg: RcgInfo | None, rcl: RclInfo | None) -> tuple[str | None, str | None]:
    if rcg is not None and rcg.team_l is not None:
        return rcg.team_l, rcg.team_r
    left, right = teams_from_stem(stem)
    if rcl is not None and rcl.teams:
        known = set(rcl.teams)
        if left in known or right in known:
            return left, right
        return rcl.teams[0], rcl.teams[1] if len(rcl.teams) > 1 else right
    return left, right


def _insert_log(con: duckdb.DuckDBPyConnection, log_id: str, stem: str, files: dict[str, Path],
                rcg: RcgInfo | None, rcl: RclInfo | None) -> tuple[str | None, str | None]:
    team_l, team_r = _teams(stem, rcg, rcl)
    final = (rcg.final_team if rcg else None) or {}
    protocol = rcl.protocol if rcl else {}
    spans = [(rcg.first_cycle, rcg.last_cycle)] if rcg else []
    spans += [(rcl.first_cycle, rcl.last_cycle)] if rcl else []
    cycles = [c for span in spans for c in span if c is not None]
    con.execute(
        """
        insert into log values (?, ?, ?, ?, null, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, current_timestamp)
        """,
        [
            log_id, stem, str(files["rcg"]) if "rcg" in files else None, str(files["rcl"]) if "rcl" in files else None,
            rcg.version if rcg else None, protocol.get(team_l), protocol.get(team_r), team_l, team_r,
            final.get("score_l"), final.get("score_r"), final.get("pen_score_l"), final.get("pen_miss_l"),
            final.get("pen_score_r"), final.get("pen_miss_r"),
            min(cycles) if cycles else None, max(cycles) if cycles else None,
            rcg.show_count if rcg else None, rcl.line_count if rcl else None,
            _compact(rcg.server_param) if rcg else None, _compact(rcg.player_param) if rcg else None,
        ],
    )
    return team_l, team_r


def _compact(params: dict) -> str:
    """JSON as DuckDB writes it, so a JSONL round trip reproduces the stored text."""
    return json.dumps(params, separators=(",", ":"))
