"""The rcssserver command log (.rcl) into staging tables: every command of every line, typed.

A line holds several commands; `say` text and coach messages carry spaces, quotes and parentheses, so
commands are cut by a regular expression that respects quotes and three levels of nesting, and a line
whose commands do not cover it exactly is re-cut by a balanced-parenthesis scanner in Python (deep
coach messages are rare) or reported by number.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import duckdb

from .checks import Column, bad_values, first_reason_per_line, out_of_order, shown
from .source import SourceText, report_bad_lines, stage, stage_lines

STAGE = stage("rcl")

_ATOM = r'[^()"]|"[^"]*"'
CMD_RE = rf'\((?:{_ATOM}|\((?:{_ATOM}|\((?:{_ATOM}|\((?:{_ATOM})*\))*\))*\))*\)'
NUMERIC_ACTIONS = {"dash": 1, "kick": 2, "turn": 1, "turn_neck": 1, "tackle": 1, "catch": 1, "move": 2}
# how many numbers each may take at most, and the words it may take after them (tackle's foul flag)
MAX_NUMBERS = {"dash": 2, "kick": 2, "turn": 1, "turn_neck": 1, "tackle": 1, "catch": 1, "move": 2}
FLAGS = {"tackle": ("on", "off", "true", "false")}
CLOCK = 2 ** 20  # more than the largest `stopped` the value rules allow


@dataclass
class RclInfo:
    line_count: int
    teams: list[str]                 # in the order their first player said init
    protocol: dict[str, float]       # team -> client protocol version
    first_cycle: int | None
    last_cycle: int | None
    skipped: list[tuple[int, str]]
    goals: tuple[int, int] = (0, 0)  # goal_l_N and goal_r_N referee lines: the score an rcg must agree with
    kind: str = "rcl"

    def log_row(self, team_l: str | None, team_r: str | None) -> dict[str, Any]:
        """The log row's columns this file knows."""
        return {"protocol_l": self.protocol.get(team_l), "protocol_r": self.protocol.get(team_r),
                "first_cycle": self.first_cycle, "last_cycle": self.last_cycle, "rcl_line_count": self.line_count}

    def write(self, con: duckdb.DuckDBPyConnection, log_id: str, team_l: str | None, team_r: str | None) -> None:
        insert_rcl(con, log_id, team_l, team_r)


def _scan_commands(body: str) -> list[str] | None:
    """Cut a run of parenthesised commands at depth 0, ignoring parentheses inside quotes."""
    commands, depth, start, quoted = [], 0, None, False
    for i, ch in enumerate(body):
        if quoted:
            quoted = ch != '"'
        elif ch == '"':
            quoted = True
        elif ch == "(":
            if depth == 0:
                start = i
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth < 0:
                return None
            if depth == 0:
                commands.append(body[start : i + 1])
        elif depth == 0 and not ch.isspace():
            return None
    return commands if depth == 0 and not quoted else None


RECV_NAME = r"(?:Coach|.+_(?:\d+|Coach))"
LINE_RE = rf"\d+,\d+\t(?:Recv {RECV_NAME}: (?:{CMD_RE}\s*)+|\(referee [A-Za-z0-9_]+\))"
PREFIX_RE = re.compile(r"^(\d+),(\d+)\t(?:Recv (.+?): (.*)|\(referee ([A-Za-z0-9_]+)\))$", re.S)


def _diagnose(line: str) -> tuple[str | None, list[str] | None]:
    """For a line the fast pattern refused: its commands if only nesting was too deep, else the reason."""
    if line == "":
        return "empty line", None
    match = PREFIX_RE.match(line)
    if not match:
        if re.match(r"^\d+,\d+\t", line) and not line.endswith(")"):
            return "truncated line", None
        return "not an rcl line (expected CYCLE,STOPPED<TAB>...): " + line[:60], None
    cycle, stopped, name, body, _ = match.groups()
    if int(cycle) > 1_000_000 or int(stopped) > 1_000_000:
        return "absurd cycle", None
    if name is None:
        return None, []
    if not re.fullmatch(RECV_NAME, name):
        return f"player name without _UNUM or _Coach: {name}", None
    commands = _scan_commands(body)
    if not commands:
        reason = "truncated command line" if body.count("(") > body.count(")") else "malformed commands"
        return f"{reason}: {body[:60]}", None
    return None, commands


def parse_rcl(con: duckdb.DuckDBPyConnection, source: SourceText, lenient: bool,
              schema: dict[str, list[Column]]) -> RclInfo:
    """Check every line and stage every command, typed, in rcl_command (and rcl_referee the referee's).

    Runs on a cursor whose default database is the in-memory stage, so it can run beside the rcg's parse;
    `schema` is the raw tables' columns, which the staged values are checked against.
    """
    skipped: list[tuple[int, str]] = []
    stage_lines(con, source, "rcl_line")
    refused = con.execute(
        "select line_no, line from rcl_line where not regexp_full_match(line, $re) order by line_no", {"re": LINE_RE}
    ).fetchall()
    bad, deep = [], []
    for line_no, line in refused:
        reason, commands = _diagnose(line)
        if reason is not None:
            bad.append((line_no, reason))
        elif commands:
            deep.append((line_no, commands))
    report_bad_lines(source, bad, lenient, skipped)
    if bad:
        con.execute("delete from rcl_line where line_no in (select unnest(?))", [[b[0] for b in bad]])
    con.execute("create or replace table rcl_deep (line_no integer, commands varchar[])")
    if deep:
        con.execute("insert into rcl_deep select unnest(?), unnest(?)", [[d[0] for d in deep], [d[1] for d in deep]])
    inits = con.execute(
        r"""
        select regexp_extract(line, '\tRecv (.+)_\d+: ', 1) as team, min(line_no) as first_line,
               arg_min(try_cast(regexp_extract(line, '\(init [^()]*\(version ([0-9.]+)\)', 1) as double), line_no)
        from rcl_line
        where contains(line, '(init ') and regexp_matches(line, '\tRecv .+_\d+: \(init ')
        group by team order by first_line
        """
    ).fetchall()
    count = con.execute("select count(*) from rcl_line").fetchone()[0] + len(bad)  # the skipped lines included
    con.execute(
        """
        create or replace table rcl_clock as
        select line_no, split_part(line, ',', 1)::double as cycle,
               split_part(split_part(line, chr(9), 1), ',', 2)::double as stopped
        from rcl_line
        """
    )
    _parse_commands(con)
    _parse_referee(con)
    con.execute("drop table rcl_line")  # every line is parsed: its memory goes to the next steps (page faults are dear)
    check_rcl(con, source, lenient, skipped, schema)
    first, last = con.execute("select min(cycle)::integer, max(cycle)::integer from rcl_clock").fetchone()
    goals = con.execute("select count(*) filter (where playmode = 'goal_l'), count(*) filter (where playmode = 'goal_r') "
                        "from rcl_referee").fetchone()
    return RclInfo(
        line_count=count,
        teams=[t for t, _, _ in inits],
        protocol={t: p for t, _, p in inits if p is not None},
        first_cycle=first,
        last_cycle=last,
        skipped=skipped,
        goals=tuple(goals),
    )


def _parse_commands(con: duckdb.DuckDBPyConnection) -> None:
    con.execute(
        r"""
        create or replace table rcl_command as
        with
        recv as (
            -- who sent the line, once per line rather than per command; names are TEAM_UNUM, TEAM_Coach or
            -- Coach (checked by LINE_RE), and team names may hold '_': the team is what precedes the last one
            select line_no, cycle, stopped, sender, team,
                   case when sender = 'player' then right(name, strpos(reverse(name), '_') - 1)::double end as unum,
                   cmds
            from (
                select line_no,
                       split_part(line, ',', 1)::double as cycle,
                       split_part(split_part(line, chr(9), 1), ',', 2)::double as stopped,
                       split_part(split_part(line, ': ', 1), 'Recv ', 2) as name,
                       substr(line, strpos(line, ': ') + 2) as cmds,
                       case when name = 'Coach' then 'trainer'
                            when ends_with(name, '_Coach') then 'coach' else 'player' end as sender,
                       case when name <> 'Coach' then left(name, len(name) - strpos(reverse(name), '_')) end as team
                from rcl_line
                where not contains(line, chr(9) || '(referee ')
            )
        ),
        cut as (
            -- most lines are (a x)(b y)(done): one '(' per command, no quotes, nothing between commands, so a
            -- plain split cuts them; quoted text and nesting take the pattern, deeper nesting the Python scanner
            select r.* exclude (cmds),
                   case
                       when d.commands is not null then list_transform(d.commands, lambda c: c[2:-2])
                       when not contains(r.cmds, '"') and ends_with(r.cmds, ')')
                           and len(r.cmds) - len(replace(r.cmds, '(', '')) = len(string_split(r.cmds[2:-2], ')('))
                           then string_split(r.cmds[2:-2], ')(')
                       else list_transform(regexp_extract_all(r.cmds, $cmd), lambda c: c[2:-2])
                   end as commands
            from recv as r left join rcl_deep as d using (line_no)
        ),
        commands as (
            select * exclude (commands), unnest(commands) as inner_command,
                   generate_subscripts(commands, 1) - 1 as cmd_index
            from cut
        ),
        parts as (
            -- nearly every command has one space between its words, and then the words after its name are
            -- its arguments; otherwise (and for say, whose text is taken whole) the rest is trimmed first
            select *,
                   string_split(inner_command, ' ') as words,
                   words[1] as action,
                   case when action = 'say' then trim(substr(inner_command, len(action) + 2)) end as said,
                   case when not contains(inner_command, '  ') and not ends_with(inner_command, ' ') then words[2:]
                        else string_split(trim(substr(inner_command, len(action) + 2)), ' ') end as t
            from commands
        )
        select line_no, cmd_index::integer as cmd_index, cycle, stopped, sender, team, unum, action,
               try_cast(t[1] as double) as p1,
               case when p1 is not null then try_cast(t[2] as double) end as p2,
               case
                   when starts_with(said, '"') and ends_with(said, '"') then said[2:-2]
                   when len(t) <= (case when p1 is null then 0 when p2 is null then 1 else 2 end) then null
                   else nullif(array_to_string(t[(case when p1 is null then 0 when p2 is null then 1 else 2 end) + 1:], ' '), '')
               end as arg,
               '(' || inner_command || ')' as raw
        from parts
        """,
        {"cmd": CMD_RE},
    )


def _parse_referee(con: duckdb.DuckDBPyConnection) -> None:
    con.execute(
        r"""
        create or replace table rcl_referee as
        select line_no, split_part(line, ',', 1)::double as cycle,
               split_part(split_part(line, ',', 2), chr(9), 1)::double as stopped,
               event, regexp_replace(event, '_\d+$', '') as playmode
        from (
            select *, regexp_extract(line, '\t\(referee ([A-Za-z0-9_]+)\)$', 1) as event
            from rcl_line where contains(line, chr(9) || '(referee ')
        )
        where event <> ''
        """
    )


def insert_rcl(con: duckdb.DuckDBPyConnection, log_id: str, team_l: str | None, team_r: str | None) -> None:
    """Write the staged commands and referee lines (inside the caller's transaction)."""
    con.execute(
        f"""
        insert into agent_action by name
        select $log_id as log_id, case team when $team_l then 'l' when $team_r then 'r' end as side, *
        from {STAGE}.rcl_command
        """,
        {"log_id": log_id, "team_l": team_l or "", "team_r": team_r or ""},
    )
    con.execute(f"insert into referee_event select $log_id, * from {STAGE}.rcl_referee", {"log_id": log_id})


def check_rcl(con: duckdb.DuckDBPyConnection, source: SourceText, lenient: bool,
              skipped: list[tuple[int, str]], schema: dict[str, list[Column]]) -> None:
    """Values no client can have meant, and a clock that runs backwards (checked on the staged rows);
    lenient mode drops those lines.

    The clock (cycle, stopped) of the lines never goes back: the server writes commands as it receives them.
    A numeric command takes at most its numbers (and tackle its foul flag): `(turn 10 20 30 40)` is refused,
    not stored as turn 10 with the rest as text.
    """
    needs = " ".join(
        f"when action = '{a}' and ({' or '.join(f'p{i + 1} is null' for i in range(n))}) "
        f"then '{a} needs {n} numeric parameter{'s' if n > 1 else ''}: ' || raw"
        for a, n in NUMERIC_ACTIONS.items()
    )
    extra = " ".join(
        f"when action = '{a}' and ({'p2 is not null or ' if n == 1 else ''}arg is not null"
        f"{' and arg not in (' + ', '.join(repr(f) for f in FLAGS[a]) + ')' if a in FLAGS else ''}) "
        f"then '{a} takes at most {n} number{'s' if n > 1 else ''}"
        f"{' and ' + '/'.join(FLAGS[a]) if a in FLAGS else ''}: ' || raw"
        for a, n in MAX_NUMBERS.items()
    )
    bad = [*bad_values(con, "rcl_clock", schema["agent_action"]),
           *bad_values(con, "rcl_command", schema["agent_action"], context="raw"),
           *bad_values(con, "rcl_referee", schema["referee_event"])]
    bad += out_of_order(con, "rcl_clock", f"cycle * {CLOCK} + stopped",  # (cycle, stopped) as one number
                        lambda k: f"'cycle ' || {shown(f'floor({k} / {CLOCK})')} || ',' || {shown(f'({k} % {CLOCK})')}")
    bad += con.execute(
        f"""
        select line_no, reason from (
            select line_no, case
                when not regexp_full_match(action, '[A-Za-z_][A-Za-z0-9_]*') then 'command without a name: ' || raw
                {needs}
                {extra}
            end as reason
            from rcl_command
        ) where reason is not null
        """
    ).fetchall()
    bad = first_reason_per_line(bad)
    report_bad_lines(source, bad, lenient, skipped)
    if bad:
        lines = {"lines": [b[0] for b in bad]}
        for table in ("rcl_command", "rcl_referee", "rcl_clock"):
            con.execute(f"delete from {table} where line_no in (select unnest($lines))", lines)


STEM = re.compile(r"^(?:\d{14}-)?(?P<left>.+?)(?:_(?P<sl>\d+))?-vs-(?P<right>.+?)(?:_(?P<sr>\d+))?$")


def teams_from_stem(stem: str) -> tuple[str | None, str | None]:
    """Team names from a file name like 20180504161434-MT2018_2-vs-YuShan2018_0."""
    match = STEM.match(stem)
    if not match:
        return None, None
    return match.group("left"), match.group("right")
