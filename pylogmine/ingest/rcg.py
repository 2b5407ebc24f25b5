"""The rcssserver game record (.rcg, text formats ULG4, ULG5 and ULG6) into staging tables.

Every line is matched by a full regular expression in DuckDB (RE2, linear time) before any value is
taken from it, so a malformed, truncated or foreign line is reported by number instead of being half
read; values are then cast, by token position, from the text exactly as the server printed them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import duckdb

from .checks import BOUNDS, PARAM_BOUND, Column, bad_values, first_reason_per_line, out_of_order, shown
from .source import LogFormatError, SourceText, report_bad_lines, stage, stage_lines

STAGE = stage("rcg")

NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
COUNTERS = [
    "kick", "dash", "turn", "catch", "move", "turn_neck", "change_view", "say", "tackle", "pointto",
    "attentionto", "change_focus",
]
KNOWN_PREFIXES = ("(show ", "(playmode ", "(team ", "(msg ", "(server_param ", "(player_param ", "(player_type ")
PARAM_LINE = r"\((server_param|player_param|player_type)((?: ?\([a-z_0-9]+ (?:\"[^\"]*\"|[^()\" ]+)\))*)\)"
PARAM_PAIR = r"\(([a-z_0-9]+) (\"[^\"]*\"|[^()\" ]+)\)"
PLAYER_TYPE_COLUMNS = [
    "player_speed_max", "stamina_inc_max", "player_decay", "inertia_moment", "dash_power_rate", "player_size",
    "kickable_margin", "kick_rand", "extra_stamina", "effort_max", "effort_min", "kick_power_rate",
    "foul_detect_probability", "catchable_area_l_stretch",
]
MAX_CYCLE_STEP = 100   # the most cycles one show may be ahead of the one before it


@dataclass
class RcgInfo:
    version: int
    server_param: dict[str, Any]
    player_param: dict[str, Any]
    team_l: str | None
    team_r: str | None
    final_team: dict[str, Any] | None
    first_cycle: int | None
    last_cycle: int | None
    show_count: int
    skipped: list[tuple[int, str]]
    kind: str = "rcg"

    @property
    def teams(self) -> list[str]:
        """The teams the last team line names, left first (none before the first team line)."""
        return [t for t in (self.team_l, self.team_r) if t is not None]

    def log_row(self, team_l: str | None, team_r: str | None) -> dict[str, Any]:
        """The log row's columns this file knows."""
        final = self.final_team or {}
        return {
            "rcg_version": self.version, "first_cycle": self.first_cycle, "last_cycle": self.last_cycle,
            "show_count": self.show_count, "server_param": compact_json(self.server_param),
            "player_param": compact_json(self.player_param),
            **{k: final.get(k) for k in ("score_l", "score_r", "pen_score_l", "pen_miss_l", "pen_score_r", "pen_miss_r")},
        }

    def write(self, con: duckdb.DuckDBPyConnection, log_id: str, team_l: str | None, team_r: str | None) -> None:
        insert_rcg(con, log_id, team_l, team_r)


def _version(source: SourceText) -> int:
    head = source.head[:16].split("\n", 1)[0].strip()
    if head in ("ULG4", "ULG5", "ULG6"):
        return int(head[3])
    if head.startswith("ULG"):
        raise LogFormatError(source.path, 1, f"unsupported version {head[:4]!r}: only the text formats ULG4, ULG5 and ULG6 are read")
    if head.startswith(("{", "[", "JSON")):
        raise LogFormatError(source.path, 1, "unsupported version: JSON game logs (rcssserver 18+) are not read; write ULG6 (game_log_version 6)")
    raise LogFormatError(source.path, 1, f"not an rcg game log: the first line is {head[:20]!r}, expected ULG4, ULG5 or ULG6")


def parse_rcg(con: duckdb.DuckDBPyConnection, source: SourceText, lenient: bool,
              schema: dict[str, list[Column]]) -> RcgInfo:
    """Check every line and stage typed rows (rcg_env, rcg_player, rcg_event, rcg_player_type).

    Runs on a cursor whose default database is the in-memory stage, so it can run beside the rcl's parse;
    `schema` is the raw tables' columns, which the staged values are checked against.
    """
    version = _version(source)
    skipped: list[tuple[int, str]] = []
    stage_lines(con, source, "rcg_line")

    kinds = " or ".join(f"starts_with(line, '{p}')" for p in KNOWN_PREFIXES)
    bad = con.execute(
        f"""
        select line_no, case
            when line = '' then 'empty line'
            when not ({kinds}) then 'unrecognised line: ' || left(line, 60)
            when starts_with(line, '(show ') and not regexp_full_match(line, $show) then
                case when not ends_with(line, ')') then 'truncated show line' else 'malformed show line' end
            when starts_with(line, '(playmode ') and not regexp_full_match(line, '\\(playmode \\d+ [a-z_]+\\)') then 'malformed playmode line'
            when starts_with(line, '(team ') and not regexp_full_match(line, '\\(team \\d+ \\S+ \\S+ \\d+ \\d+(?: \\d+ \\d+ \\d+ \\d+)?\\)') then 'malformed team line'
            when starts_with(line, '(msg ') and not regexp_full_match(line, '\\(msg \\d+ \\d+ ".*"\\)') then 'malformed msg line'
            when regexp_matches(line, '^\\((server_param|player_param|player_type) ') and not regexp_full_match(line, $param) then 'malformed parameter line'
        end as reason
        from rcg_line
        where line_no > 1 and reason is not null
        order by line_no
        """,
        {"show": show_line_re(version), "param": PARAM_LINE},
    ).fetchall()
    report_bad_lines(source, bad, lenient, skipped)
    # number the shows before any bad one is dropped (lenient mode), so (cycle, stopped) still matches the rcl
    con.execute(
        """
        create or replace table rcg_show_key as
        select line_no, cycle,
               (row_number() over (partition by cycle order by line_no) - 1)::integer as stopped,
               (row_number() over (order by line_no) - 1)::integer as show_no
        from (select line_no, try_cast(split_part(left(line, 24), ' ', 2) as double) as cycle
              from rcg_line where starts_with(line, '(show '))
        where cycle is not null
        """
    )
    if bad:
        con.execute("delete from rcg_line where line_no in (select unnest(?))", [[b[0] for b in bad]])

    params = _parse_params(con, source, lenient, skipped)
    _parse_events(con)
    _parse_shows(con)
    _parse_players(con, version)
    con.execute("drop table rcg_line")  # every line is parsed: its memory goes to the next steps (page faults are dear)
    check_rcg(con, source, lenient, skipped, schema)
    first, last, count = con.execute("select min(cycle)::integer, max(cycle)::integer, count(*) from rcg_env").fetchone()
    if count == 0:
        raise LogFormatError(source.path, None, "no show lines: a game record without shows holds no match")
    keys = ["team_l", "team_r", "score_l", "score_r", "pen_score_l", "pen_miss_l", "pen_score_r", "pen_miss_r"]
    teams = con.execute(
        f"select {', '.join(keys[:2])}, {', '.join(f'{k}::integer' for k in keys[2:])} "
        "from rcg_event where kind = 'team' order by line_no desc limit 1"
    ).fetchone()
    final_team = dict(zip(keys, teams)) if teams else None
    return RcgInfo(
        version=version,
        server_param=params.get("server_param", {}),
        player_param=params.get("player_param", {}),
        team_l=final_team["team_l"] if final_team else None,
        team_r=final_team["team_r"] if final_team else None,
        final_team=final_team,
        first_cycle=first,
        last_cycle=last,
        show_count=count,
        skipped=skipped,
    )


def compact_json(params: dict) -> str:
    """JSON as DuckDB writes it, so a JSONL round trip reproduces the stored text."""
    return json.dumps(params, separators=(",", ":"))


def _typed(value: str) -> Any:
    if value.startswith('"'):
        return value[1:-1]
    try:
        number = float(value)
    except ValueError:
        return value
    return int(number) if number.is_integer() and "." not in value and "e" not in value.lower() else number


def _param_problem(kind: str, record: dict[str, Any], type_id: Any) -> str | None:
    """Why a parameter line cannot be stored as JSON, or None: every number finite and of a sane size."""
    for name, value in record.items():
        if isinstance(value, (int, float)) and not (math.isfinite(value) and abs(value) <= PARAM_BOUND):
            return f"absurd {kind} value ({name} {value})"
    if kind == "player_type":
        if not isinstance(type_id, int) or not 0 <= type_id <= BOUNDS["id"][1]:
            return f"absurd player_type id ({type_id})"
    return None


def _parse_params(con: duckdb.DuckDBPyConnection, source: SourceText, lenient: bool,
                  skipped: list[tuple[int, str]]) -> dict[str, dict[str, Any]]:
    rows = con.execute(
        """
        select line_no, regexp_extract(line, '^\\(([a-z_]+)', 1) as kind,
               regexp_extract_all(line, $pair, 1) as names,
               regexp_extract_all(line, $pair, 2) as values
        from rcg_line
        where regexp_matches(line, '^\\((server_param|player_param|player_type) ')
        order by line_no
        """,
        {"pair": PARAM_PAIR},
    ).fetchall()
    out: dict[str, dict[str, Any]] = {}
    types = []
    bad = []
    for line_no, kind, names, values in rows:
        record = {n: _typed(v) for n, v in zip(names, values)}
        type_id = record.get("id", len(types))  # the n-th player_type line, when it names no id
        problem = _param_problem(kind, record, type_id)
        if problem is not None:
            bad.append((line_no, problem))
        elif kind == "player_type":
            types.append((type_id, record))
        else:
            out[kind] = record
    report_bad_lines(source, bad, lenient, skipped)
    con.execute(
        "create or replace table rcg_player_type as select * from (select 0 as id, ''::json as params) where false"
    )
    if types:
        con.execute(
            "create or replace table rcg_player_type as "
            "select cast(unnest(?) as integer) as id, cast(unnest(?) as json) as params",
            [[i for i, _ in types], [json.dumps(t, separators=(",", ":")) for _, t in types]],
        )
    return out


def _parse_events(con: duckdb.DuckDBPyConnection) -> None:
    con.execute(
        """
        create or replace table rcg_event as
        with
        playmode as (
            select line_no, cast(regexp_extract(line, '^\\(playmode (\\d+)', 1) as double) as cycle,
                   'playmode' as kind, regexp_extract(line, '^\\(playmode \\d+ ([a-z_]+)', 1) as playmode,
                   null::varchar as team_l, null::varchar as team_r, null::double as score_l, null::double as score_r,
                   null::double as pen_score_l, null::double as pen_miss_l, null::double as pen_score_r,
                   null::double as pen_miss_r, null::double as board, null::varchar as message
            from rcg_line where starts_with(line, '(playmode ')
        ),
        team as (
            select line_no, t.cycle::double, 'team', null, t.team_l, t.team_r, t.score_l::double, t.score_r::double,
                   nullif(t.psl, '')::double, nullif(t.pml, '')::double, nullif(t.psr, '')::double,
                   nullif(t.pmr, '')::double, null, null
            from (
                select line_no, regexp_extract(line, '^\\(team (\\d+) (\\S+) (\\S+) (\\d+) (\\d+)(?: (\\d+) (\\d+) (\\d+) (\\d+))?\\)$',
                    ['cycle', 'team_l', 'team_r', 'score_l', 'score_r', 'psl', 'pml', 'psr', 'pmr']) as t
                from rcg_line where starts_with(line, '(team ')
            )
        ),
        msg as (
            select line_no, m.cycle::double, 'msg', null, null, null, null, null, null, null, null, null,
                   m.board::double, m.message
            from (
                select line_no, regexp_extract(line, '^\\(msg (\\d+) (\\d+) "(.*)"\\)$', ['cycle', 'board', 'message']) as m
                from rcg_line where starts_with(line, '(msg ')
            )
        )
        select * from playmode union all select * from team union all select * from msg
        """
    )


def _player_re(version: int) -> str:
    """One player of a show line in this version's exact layout (counters, focus point, capacity)."""
    focus = rf" \(fp {NUM} {NUM}\)" if version == 6 else ""
    capacity = f" {NUM}" if version > 4 else ""
    counters = r"\d+(?: \d+){%d}" % ((12 if version == 6 else 11) - 1)
    return (
        rf"\(\([lr] \d+\) \d+ (?:0x[0-9a-fA-F]+|0)(?: {NUM}){{6}}(?: {NUM} {NUM})?"
        rf" \(v [hl] {NUM}\){focus} \(s {NUM} {NUM} {NUM}{capacity}\)"
        rf"(?: \(f [lr] \d+\))? \(c {counters}\)\)"
    )


def show_line_re(version: int) -> str:
    return rf"\(show \d+ \(\(b\)(?: {NUM}){{4}}\)(?: {_player_re(version)})*\)"


def _parse_shows(con: duckdb.DuckDBPyConnection) -> None:
    """The per-show staging table (small): cycle, stopped, ball, playmode and score in force."""
    con.execute(
        f"""
        create or replace table rcg_env as
        with
        shows as (
            select line_no, h.cycle::double as cycle, h.bx::double as ball_x, h.by::double as ball_y,
                   h.bvx::double as ball_vx, h.bvy::double as ball_vy
            from (
                select line_no, regexp_extract(line, '^\\(show (\\d+) \\(\\(b\\) ({NUM}) ({NUM}) ({NUM}) ({NUM})\\)',
                                               ['cycle', 'bx', 'by', 'bvx', 'bvy']) as h
                from rcg_line where starts_with(line, '(show ')
            )
        ),
        playmode as (select line_no, playmode from rcg_event where kind = 'playmode'),
        team as (select line_no, score_l, score_r from rcg_event where kind = 'team'),
        with_playmode as (
            select s.*, coalesce(p.playmode, 'before_kick_off') as playmode
            from shows as s asof left join playmode as p on s.line_no >= p.line_no
        ),
        with_score as (
            select s.*, coalesce(t.score_l, 0) as score_l, coalesce(t.score_r, 0) as score_r
            from with_playmode as s asof left join team as t on s.line_no >= t.line_no
        )
        select s.cycle, k.stopped, k.show_no,
               s.line_no::integer as line_no, s.playmode, s.ball_x, s.ball_y, s.ball_vx, s.ball_vy,
               s.score_l, s.score_r
        from with_score as s
        inner join rcg_show_key as k using (line_no)
        """
    )


def _player_columns(version: int) -> str:
    """Typed agent_state columns from `t`, one player's tokens with the parentheses removed.

    The line passed the version's full pattern already, so every token sits at a known place: two optional
    pointing numbers after the neck shift the rest by `k`, the focus point (ULG6) and capacity (ULG5+) by
    fixed amounts, the attention target `(f side unum)` is present or not, and the counters end the block.
    Positions are ~5x cheaper than a capturing regular expression on 150k blocks.
    """
    focus = 3 if version == 6 else 0
    after_s = 14 + focus                      # where 's' stands, before the k shift
    capacity = 1 if version > 4 else 0
    f_mark = after_s + 4 + capacity
    n_counters = 12 if version == 6 else 11
    counts = ", ".join(
        f"t[{i - n_counters}]::double as count_{name}" if i < n_counters else f"null::double as count_{name}"
        for i, name in enumerate(COUNTERS)
    )
    return f"""
        t[1] as side, t[2]::double as unum, t[3]::double as player_type, try_cast(t[4] as uinteger) as state,
        t[5]::double as x, t[6]::double as y, t[7]::double as vx, t[8]::double as vy,
        t[9]::double as body, t[10]::double as neck,
        case when k = 2 then t[11]::double end as point_x, case when k = 2 then t[12]::double end as point_y,
        t[12 + k] as view_quality, t[13 + k]::double as view_width,
        {"t[15 + k]::double" if focus else "null::double"} as focus_dist,
        {"t[16 + k]::double" if focus else "null::double"} as focus_dir,
        t[{after_s + 1} + k]::double as stamina, t[{after_s + 2} + k]::double as effort,
        t[{after_s + 3} + k]::double as recovery,
        {f"t[{after_s + 4} + k]::double" if capacity else "null::double"} as capacity,
        case when t[{f_mark} + k] = 'f' then t[{f_mark + 1} + k] end as attention_side,
        case when t[{f_mark} + k] = 'f' then t[{f_mark + 2} + k]::double end as attention_unum,
        {counts}"""


def _parse_players(con: duckdb.DuckDBPyConnection, version: int) -> None:
    # ' ((' starts every player and nothing inside one: after '(show N' and the ball come the players
    con.execute(
        f"""
        create or replace table rcg_player as
        with
        blocks as (
            select line_no, unnest(string_split(line, ' ((')[3:]) as block
            from rcg_line where starts_with(line, '(show ')
        ),
        tokens as (
            select line_no, string_split(replace(replace(block, '(', ''), ')', ''), ' ') as t from blocks
        ),
        shifted as (
            select line_no, t, case when t[11] = 'v' then 0 else 2 end as k from tokens
        ),
        players as (
            -- typed before the join, so the token lists do not go through it
            select line_no, {_player_columns(version)} from shifted
        )
        select line_no, e.cycle, e.stopped, p.* exclude (line_no)
        from players as p inner join rcg_env as e using (line_no)
        """
    )


def insert_rcg(con: duckdb.DuckDBPyConnection, log_id: str, team_l: str | None, team_r: str | None) -> None:
    """Write the staged shows, players, events and player types (inside the caller's transaction)."""
    typed = ", ".join(f"try_cast(params->>'{c}' as double) as {c}" for c in PLAYER_TYPE_COLUMNS)
    params = {"log_id": log_id}
    con.execute(f"insert into player_type select $log_id, id, {typed}, params from {STAGE}.rcg_player_type", params)
    con.execute(f"insert into env_state select $log_id, * from {STAGE}.rcg_env", params)
    con.execute(f"insert into team_event by name select $log_id as log_id, * from {STAGE}.rcg_event", params)
    con.execute(
        f"""
        insert into agent_state by name
        select $log_id as log_id, case side when 'l' then $team_l else $team_r end as team, * exclude (line_no)
        from {STAGE}.rcg_player
        """,
        {**params, "team_l": team_l or "", "team_r": team_r or ""},
    )


def check_rcg(con: duckdb.DuckDBPyConnection, source: SourceText, lenient: bool,
              skipped: list[tuple[int, str]], schema: dict[str, list[Column]]) -> None:
    """Values no server writes, and a clock that does not run as a server's does (checked on the staged rows);
    lenient mode drops those lines.

    The clock: show cycles never go back, step at most MAX_CYCLE_STEP at a time (a server that misses cycles
    skips one or two), and a cycle is shown again only while the clock is stopped (a playmode other than
    play_on in force): a show repeated during play_on would invent a stoppage.
    """
    bad = [*bad_values(con, "rcg_env", schema["env_state"]), *bad_values(con, "rcg_player", schema["agent_state"]),
           *bad_values(con, "rcg_event", schema["team_event"])]
    bad += out_of_order(con, "rcg_env", "cycle", lambda k: f"'cycle ' || {shown(k)}")
    bad += con.execute(
        f"""
        select line_no, reason from (
            select line_no, case
                when playmode = 'play_on' and row_number() over (partition by cycle order by line_no) > 1
                    then 'cycle ' || {shown('cycle')} || ' shown again during play_on (only a stopped clock repeats a cycle)'
                when cycle - lag(cycle) over (order by line_no) > {MAX_CYCLE_STEP}
                    then 'cycle jumps from ' || {shown('lag(cycle) over (order by line_no)')} || ' to ' || {shown('cycle')}
            end as reason
            from rcg_env
            union all
            select line_no, 'the same player twice in one show'
            from rcg_player group by line_no, side, unum having count(*) > 1
        )
        where reason is not null
        """
    ).fetchall()
    bad = first_reason_per_line(bad)
    report_bad_lines(source, bad, lenient, skipped)
    if bad:
        lines = {"lines": [b[0] for b in bad]}
        for table in ("rcg_player", "rcg_env", "rcg_event"):
            con.execute(f"delete from {table} where line_no in (select unnest($lines))", lines)
