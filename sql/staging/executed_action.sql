-- executed_action: one row per player command in the rcl, with whether the server executed it.
-- A command logged at (cycle, stopped) is decided on the last show at or before it and executed in the
-- step into the next show, whose counter for that command rises. When a counter rises by n, the first
-- n commands of that kind logged in the interval are the executed ones. `executed` is NULL for
-- commands without a counter (init, ear, clang, ...), for matches without a game record, and for
-- commands logged after the last show (the match ended before they could run).
with

agent_action as not materialized (select * from {{ ref('agent_action') }}),
agent_state as not materialized (select * from {{ ref('agent_state') }}),
env_state as not materialized (select * from {{ ref('env_state') }}),

shows as (
    select
        log_id,
        show_no,
        cycle,
        stopped,
        cycle::bigint * 1000000 + stopped as show_key,
    from env_state
),

counter_rise as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        {% for c in ['kick', 'dash', 'turn', 'catch', 'move', 'turn_neck', 'change_view', 'say', 'tackle', 'pointto', 'attentionto', 'change_focus'] %}
        count_{{ c }} - coalesce(lag(count_{{ c }}) over w, 0) as rise_{{ c }},
        {% endfor %}
    from agent_state
    window w as (partition by log_id, side, unum order by cycle, stopped)
),

commands as (
    select
        a.*,
        a.cycle::bigint * 1000000 + a.stopped as command_key,
    from agent_action as a
    where a.sender = 'player'
),

-- the show each logged step decides on and the one it is executed into, once per step (a few thousand) rather
-- than once per command
steps as (
    select distinct log_id, command_key,
    from commands
),

step_shows as (
    select
        c.log_id,
        c.command_key,
        s.show_no as decided_show_no,
        s.cycle as decided_cycle,
        s.stopped as decided_stopped,
    from steps as c
    asof left join shows as s
        on c.log_id = s.log_id and c.command_key >= s.show_key
),

step_execution as (
    select
        d.*,
        n.cycle as exec_cycle,
        n.stopped as exec_stopped,
    from step_shows as d
    left join shows as n
        on n.log_id = d.log_id and n.show_no = coalesce(d.decided_show_no + 1, 0)
),

with_execution_show as (
    select
        c.*,
        d.decided_cycle,
        d.decided_stopped,
        d.exec_cycle,
        d.exec_stopped,
        row_number() over (
            partition by c.log_id, c.side, c.unum, d.decided_show_no, c.action
            order by c.line_no, c.cmd_index
        ) as nth_of_kind,
    from commands as c
    inner join step_execution as d
        on d.log_id = c.log_id and d.command_key = c.command_key
),

final as (
    select
        e.log_id,
        e.line_no,
        e.cmd_index,
        e.cycle,
        e.stopped,
        e.team,
        e.side,
        e.unum,
        e.action,
        e.p1,
        e.p2,
        e.arg,
        e.raw,
        e.decided_cycle,
        e.decided_stopped,
        e.exec_cycle,
        e.exec_stopped,
        case e.action
            {% for c in ['kick', 'dash', 'turn', 'catch', 'move', 'turn_neck', 'change_view', 'say', 'tackle', 'pointto', 'attentionto', 'change_focus'] %}
            when '{{ c }}' then e.nth_of_kind <= r.rise_{{ c }}
            {% endfor %}
        end as executed,
    from with_execution_show as e
    left join counter_rise as r
        on r.log_id = e.log_id
        and r.cycle = e.exec_cycle
        and r.stopped = e.exec_stopped
        and r.side = e.side
        and r.unum = e.unum
)

select * from final
