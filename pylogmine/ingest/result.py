"""What every log format loads into (the raw tables, in the order a match is deleted and counted) and what one
ingest reports per match. Its own module so each format's loader and the pairing in `load` share it without
importing each other."""

from __future__ import annotations

from dataclasses import dataclass, field

TABLES = ["log", "player_type", "env_state", "agent_state", "agent_action", "referee_event", "team_event"]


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
