"""The rcssserver command log (.rcl) into staging tables: every command of every line, typed.

A line holds several commands; `say` text and coach messages carry spaces, quotes and parentheses, so
commands are cut by a regular expression that respects quotes and three levels of nesting, and a line
whose commands do not cover it exactly is re-cut by a balanced-parenthesis scanner in Python (deep
coach messages are rare) or reported by number.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import duckdb

from .source import LogFormatError, SourceText, report_bad_lines

_ATOM = r'[^()"]|"[^"]*"'
CMD_RE = rf'\((?:{_ATOM}|\((?:{_ATOM}|\((?:{_ATOM}|\((?:{_ATOM})*\))*\))*\))*\)'
NUMERIC_ACTIONS = {"dash": 1, "kick": 2, "turn": 1, "turn_neck": 1, "tackle": 1, "catch": 1, "move": 2}
ABSURD = 1e6


@dataclass
class RclInfo:
    line_count: int
    teams: list[str]                 # in the order their first player said init
    protocol: dict[str, float]       # team -> client protocol version
    first_cycle: int | None
    last_cycle: int | None
    skipped: list[tuple[int, str]]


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


def parse_rcl(con: duckdb.DuckDBPyConnection, source: SourceText, lenient: bool = False) -> RclInfo:
    """Parse into temp tables _rcl_action and _rcl_referee (log_id, side left out)."""
    skipped: list[tuple[int, str]] = []
    con.execute(
        """
        create or replace temp table _rcl_line as
        with split as (select string_split(?, chr(10)) as lines),
        numbered as (select unnest(range(1, len(lines) + 1)) as line_no, unnest(lines) as line from split)
        select line_no::integer as line_no,
               regexp_extract(line, '^(\\d+),(\\d+)\\t(.*)$', ['cycle', 'stopped', 'body']) as f,
               line
        from numbered
        """,
        [source.text],
    )
    n_lines = con.execute("select max(line_no) from _rcl_line").fetchone()[0]
    con.execute("delete from _rcl_line where line_no = ? and line = ''", [n_lines])
    con.execute(
        f"""
        create or replace temp table _rcl_cmd_line as
        with recv as (
            select line_no, f.cycle::bigint as cycle, f.stopped::bigint as stopped,
                   regexp_extract(f.body, '^Recv (.+?): (.*)$', ['name', 'cmds']) as r,
                   regexp_extract(f.body, '^\\(referee ([A-Za-z0-9_]+)\\)$', 1) as referee
            from _rcl_line
            where f.cycle <> ''
        )
        select line_no, cycle, stopped, r, referee,
               regexp_extract_all(r.cmds, $cmd) as commands,
               list_sum(list_transform(commands, lambda c: len(c))) = len(r.cmds) as covered
        from recv
        """,
        {"cmd": CMD_RE},
    )
    bad = con.execute(
        """
        select line_no, reason from (
            select line_no,
                   case when line = '' then 'empty line'
                        when not ends_with(line, ')') and regexp_matches(line, '^\\d+,\\d+\\t') then 'truncated line'
                        else 'not an rcl line (expected CYCLE,STOPPED<TAB>...): ' || left(line, 60) end as reason
            from _rcl_line where f.cycle = ''
            union all
            select line_no, case
                when cycle > 1000000 or stopped > 1000000 then 'absurd cycle'
                when r.name = '' and referee = '' then 'neither a Recv nor a referee line'
                when r.name <> '' and r.name <> 'Coach' and not regexp_full_match(r.name, '.+_(\\d+|Coach)')
                    then 'player name without _UNUM or _Coach: ' || r.name
            end
            from _rcl_cmd_line
        ) where reason is not null order by line_no
        """
    ).fetchall()
    uncovered = con.execute(
        "select line_no, r.cmds from _rcl_cmd_line where r.name <> '' and not coalesce(covered, false) order by line_no"
    ).fetchall()
    rescued_lines, rescued_cmds = [], []
    for line_no, body in uncovered:
        commands = _scan_commands(body)
        if commands is None or not commands:
            stripped = body.rstrip()
            reason = "truncated command line" if stripped.count("(") > stripped.count(")") else "malformed commands"
            bad.append((line_no, f"{reason}: {body[:60]}"))
        else:
            rescued_lines.append(line_no)
            rescued_cmds.append(commands)
    if rescued_lines:
        con.execute(
            """
            update _rcl_cmd_line as t set commands = s.commands, covered = true
            from (select unnest(?) as line_no, unnest(?) as commands) as s
            where t.line_no = s.line_no
            """,
            [rescued_lines, rescued_cmds],
        )
    bad.sort()
    report_bad_lines(source, bad, lenient, skipped)

    con.execute(
        """
        create or replace temp table _rcl_cmd as
        with commands as (
            select line_no, cycle, stopped, r.name as name,
                   unnest(commands) as raw, generate_subscripts(commands, 1) - 1 as cmd_index
            from _rcl_cmd_line
            where r.name <> '' and covered
        ),
        parts as (
            select *,
                   rtrim(split_part(raw[2:], ' ', 1), ')') as action,
                   trim(raw[len(action) + 2:-2]) as inner_text
            from commands
        ),
        tokens as (
            select *, string_split(inner_text, ' ') as t from parts
        )
        select line_no::integer as line_no, cmd_index::integer as cmd_index,
               cycle::integer as cycle, stopped::integer as stopped,
               case when name = 'Coach' then 'trainer'
                    when ends_with(name, '_Coach') then 'coach' else 'player' end as sender,
               case when name = 'Coach' then null else regexp_extract(name, '^(.+)_[^_]+$', 1) end as team,
               case when name = 'Coach' or ends_with(name, '_Coach') then null
                    else regexp_extract(name, '_(\\d+)$', 1)::integer end as unum,
               action,
               try_cast(t[1] as double) as p1,
               case when p1 is not null then try_cast(t[2] as double) end as p2,
               case
                   when action = 'say' and starts_with(inner_text, '"') and ends_with(inner_text, '"')
                       then inner_text[2:-2]
                   else nullif(array_to_string(t[(case when p1 is null then 0 when p2 is null then 1 else 2 end) + 1:], ' '), '')
               end as arg,
               raw
        from tokens
        """
    )
    checks = " ".join(
        f"when action = '{a}' and ({' or '.join(f'p{i + 1} is null' for i in range(n))}) "
        f"then '{a} needs {n} numeric parameter{'s' if n > 1 else ''}: ' || raw"
        for a, n in NUMERIC_ACTIONS.items()
    )
    bad = con.execute(
        f"""
        select line_no, reason from (
            select line_no, case
                when not regexp_full_match(action, '[A-Za-z_][A-Za-z0-9_]*') then 'command without a name: ' || raw
                when isnan(p1) or isnan(p2) or isinf(p1) or isinf(p2) then 'NaN or infinite parameter: ' || raw
                when abs(p1) > {ABSURD} or abs(p2) > {ABSURD} then 'absurd parameter: ' || raw
                {checks}
            end as reason
            from _rcl_cmd
        ) where reason is not null order by line_no
        """
    ).fetchall()
    report_bad_lines(source, bad, lenient, skipped)
    if bad:
        con.execute("delete from _rcl_cmd where line_no in (select unnest(?))", [[b[0] for b in bad]])

    con.execute(
        """
        create or replace temp table _rcl_referee as
        select line_no::integer as line_no, cycle::integer as cycle, stopped::integer as stopped,
               referee as event, regexp_replace(referee, '_\\d+$', '') as playmode
        from _rcl_cmd_line where referee <> ''
        """
    )
    inits = con.execute(
        """
        select team, min(line_no) as first_line,
               arg_min(try_cast(regexp_extract(arg, '\\(version ([0-9.]+)\\)', 1) as double), line_no) as protocol
        from _rcl_cmd where action = 'init' and sender = 'player'
        group by team order by first_line
        """
    ).fetchall()
    first, last, count = con.execute(
        "select min(cycle), max(cycle), (select count(*) from _rcl_line) from _rcl_cmd_line"
    ).fetchone()
    return RclInfo(
        line_count=count,
        teams=[t for t, _, _ in inits],
        protocol={t: p for t, _, p in inits if p is not None},
        first_cycle=first,
        last_cycle=last,
        skipped=skipped,
    )




STEM = re.compile(r"^(?:\d{14}-)?(?P<left>.+?)(?:_(?P<sl>\d+))?-vs-(?P<right>.+?)(?:_(?P<sr>\d+))?$")


def teams_from_stem(stem: str) -> tuple[str | None, str | None]:
    """Team names from a file name like 20180504161434-MT2018_2-vs-YuShan2018_0."""
    match = STEM.match(stem)
    if not match:
        return None, None
    return match.group("left"), match.group("right")
