-- see_event: one row per observer (a connected player: side, unum) and simulation step (cycle, stopped: a show, or a before-kick-off step the rcl witnesses) at which the server sent it a visual message, with the view in force and how many visuals the step carried.
-- build: table, incremental by log_id
{#- The server's rule (rcssserver Player::change_view, Player::synch_see, VisualSenderPlayerV1::sendVisual): each
    player has a send counter that starts at 0 when it connects. At every call the counter goes up by one; when it
    reaches the send interval a visual goes out and the counter restarts at 0. A view change sets the interval and
    leaves the counter alone.
    - synch_see mode (clients of protocol >= see.synch_min_protocol from their init, older ones from the step after
      their (synch_see) command): one call per simulation step, interval see.synch_interval by view width.
    - the asynchronous sensor: one call per tick of the 37.5 ms clock (send_step / 4), interval see.async_interval
      by width, halved in low quality. The clock's phase is not in the logs. Convention: the server's 300 ms loop
      starts with the server, so server step n (the before-kick-off stoppage counter, then one per show) sees
      see.async_ticks[(n - 1) % 3] ticks (3, 2, 3: the ticks at 120, 150, 190 ms after step 1 at 100 ms, and so on),
      and every tick of a step counts with the view of that step's show.
    Steps: every show of the rcg plus the before-kick-off steps (0, 1..S) up to the last one the rcl logs at cycle 0
    (the rcg writes no show before kick-off, but the server steps and sends). A player's counter counts from the
    step after the one its (init ...) was logged at (the server handles the init after that step's visual), or,
    without an rcl, from its first show. A command logged at a step (change_view, synch_see) takes effect from the
    next step; the rcg's (v QUALITY WIDTH) of a show is the view in force when that show's visual is sent, and the
    rcl's change_view gives it where there is no show. In synch_see mode a change to low quality is refused.
    The counter is a scan over each player's steps; the per-step update is a map of the 8 counter values (encoded
    as 8 digits of 3 bits) and the scan composes those maps by blocks of four (lag by 1, 2, 3 steps, then by 4, 8,
    12, ...: three lags of one window sort a pass), so it is ceil(see.doubling_levels / 2) window passes for any
    match of fewer than 2^doubling_levels steps (four blocks a pass took fewer CPU seconds than two or eight). #}
{%- set p = domain.perception %}
{%- set see = p.see %}
{%- set levels = see.doubling_levels %}
{#- each pass composes `radix` blocks (one window sort for their radix - 1 lags), so ceil(levels / log2(radix))
    passes cover radix^passes >= 2^levels steps #}
{%- set radix_bits = 2 %}
{%- set radix = 2 ** radix_bits %}
{%- set passes = (levels + radix_bits - 1) // radix_bits %}
{%- macro tick(c) -%}
(case when {{ c }} + 1 >= send_interval then 0 else {{ c }} + 1 end)
{%- endmacro %}
{%- macro ticks(c, n) -%}
{%- if n == 1 %}{{ tick(c) }}{% else %}{{ tick(ticks(c, n - 1)) }}{% endif -%}
{%- endmacro %}
{%- macro digit(m, s) -%}
(({{ m }} >> (3 * {{ s }})) & 7)
{%- endmacro %}
{#- where counter value s goes in the blocks before this one: the maps e_n (the earliest), ..., e_k applied in
    turn (composed(1, n, s): all n of them) -#}
{%- macro composed(k, n, s) -%}
{%- if k == n %}{{ digit('e' ~ n, s) }}{% else %}{{ digit('e' ~ k, composed(k + 1, n, s)) }}{% endif -%}
{%- endmacro %}
with

log as not materialized (select * from {{ ref('log') }}),
env_state as not materialized (select * from {{ ref('env_state') }}),
agent_state as not materialized (select * from {{ ref('agent_state') }}),
agent_action as not materialized (select * from {{ ref('agent_action') }}),

-- the before-kick-off stoppage counter at kick-off: the server's step count then
pre_kickoff as (
    select log_id, max(stopped) as last_stopped
    from agent_action
    where cycle = 0
    group by log_id
),

witnessed as (
    select log_id, cycle, stopped from env_state
    union
    select log_id, cycle, stopped from agent_action
    union
    select log_id, 0 as cycle, unnest(range(1, last_stopped + 1)) as stopped from pre_kickoff
),

-- (0, 0) is the server's start state: no step has happened yet
steps as (
    select
        log_id,
        cycle,
        stopped,
        cast(cycle as bigint) * 1000000 + stopped as step_key,
        row_number() over (partition by log_id order by cycle, stopped) as step_no,
    from witnessed
    where cycle > 0 or stopped > 0
),

commands as (
    select
        log_id,
        side,
        unum,
        action,
        raw,
        line_no,
        cmd_index,
        cast(cycle as bigint) * 1000000 + stopped as step_key,
    from agent_action
    where sender = 'player' and side is not null and action in ('init', 'synch_see', 'change_view')
),

-- each command with the step it takes effect from: the first step after the one it was logged at
effective as (
    select c.*, s.step_no as from_step
    from commands as c
    asof inner join steps as s
        on s.log_id = c.log_id
        and s.step_key > c.step_key
),

-- each player's init and (synch_see): the step they count from, and where they stand in the log (line, command)
connected as (
    select log_id, side, unum, min(from_step) filter (where action = 'init') as init_step,
        min(from_step) filter (where action = 'synch_see') as synch_see_step,
        min(line_no * 100 + cmd_index) filter (where action = 'init') as init_order,
        min(line_no * 100 + cmd_index) filter (where action = 'synch_see') as synch_see_order,
    from effective
    group by log_id, side, unum
),

shown as (
    select a.log_id, a.side, a.unum, min(s.step_no) as first_show_step,
    from agent_state as a
    inner join steps as s using (log_id, cycle, stopped)
    where a.is_alive
    group by a.log_id, a.side, a.unum
),

players as (
    select
        log_id,
        side,
        unum,
        coalesce(c.init_step, w.first_show_step) as first_step,
        coalesce(case side when 'l' then l.protocol_l else l.protocol_r end, {{ p.default_protocol }}) as protocol,
        case
            when coalesce(case side when 'l' then l.protocol_l else l.protocol_r end, {{ p.default_protocol }})
                >= {{ see.synch_min_protocol }}
                then coalesce(c.init_step, w.first_show_step)
            else c.synch_see_step
        end as synch_from,
        -- the command from which the server is in synch_see mode (a later change_view to low quality is refused)
        case
            when coalesce(case side when 'l' then l.protocol_l else l.protocol_r end, {{ p.default_protocol }})
                >= {{ see.synch_min_protocol }}
                then c.init_order
            else c.synch_see_order
        end as synch_order,
    from shown as w
    full outer join connected as c using (log_id, side, unum)
    inner join log as l using (log_id)
),

-- the view each change_view asks for, from the next step; in synch_see mode the server refuses low quality
asked as (
    select
        e.log_id,
        e.side,
        e.unum,
        e.from_step,
        arg_max(
            regexp_extract(e.raw, '^\(change_view\s+([a-z]+)', 1),
            e.line_no * 100 + e.cmd_index
        ) as asked_mode,
        arg_max(
            case when regexp_extract(e.raw, '^\(change_view\s+[a-z]+\s+([a-z]+)', 1) = 'low' then 'l' else 'h' end,
            e.line_no * 100 + e.cmd_index
        ) as asked_quality,
    from effective as e
    inner join players as p using (log_id, side, unum)
    where e.action = 'change_view'
        and regexp_extract(e.raw, '^\(change_view\s+([a-z]+)', 1) in ('narrow', 'normal', 'wide')
        and not (
            e.line_no * 100 + e.cmd_index > coalesce(p.synch_order, 9223372036854775807)
            and regexp_extract(e.raw, '^\(change_view\s+[a-z]+\s+([a-z]+)', 1) = 'low'
        )
    group by e.log_id, e.side, e.unum, e.from_step
),

grid as (
    select
        p.log_id,
        p.side,
        p.unum,
        s.cycle,
        s.stopped,
        s.step_no,
        s.step_no - p.first_step + 1 as counted,
        coalesce(s.step_no >= p.synch_from, false) as synch,
        case
            {%- for mode, widths in p.view_width | dictsort %}
            {%- for name, width in widths | dictsort %}
            when a.view_width = {{ width }} then '{{ name }}'
            {%- endfor %}
            {%- endfor %}
        end as shown_mode,
        cast(a.view_quality as varchar) as shown_quality,
        v.asked_mode,
        v.asked_quality,
    from players as p
    inner join steps as s
        on s.log_id = p.log_id
        and s.step_no >= p.first_step
    left join agent_state as a
        on a.log_id = p.log_id
        and a.cycle = s.cycle
        and a.stopped = s.stopped
        and a.side = p.side
        and a.unum = p.unum
    left join asked as v
        on v.log_id = p.log_id
        and v.side = p.side
        and v.unum = p.unum
        and v.from_step = s.step_no
),

viewed as (
    select
        *,
        coalesce(
            shown_mode,
            last_value(asked_mode ignore nulls) over w,
            'normal'
        ) as view_mode,
        coalesce(
            shown_quality,
            last_value(asked_quality ignore nulls) over w,
            'h'
        ) as view_quality,
    from grid
    window w as (partition by log_id, side, unum order by step_no rows between unbounded preceding and current row)
),

intervals as (
    select
        *,
        case
            when synch then case view_mode
                {%- for name, n in see.synch_interval | dictsort %}
                when '{{ name }}' then {{ n }}
                {%- endfor %}
            end
            else case view_mode
                {%- for name, n in see.async_interval | dictsort %}
                when '{{ name }}' then {{ n }}
                {%- endfor %}
            end // case when view_quality = 'l' then 2 else 1 end
        end as send_interval,
        case
            when synch then 1
            else [{{ see.async_ticks | join(", ") }}][(step_no - 1) % 3 + 1]
        end as calls,
    from viewed
),

-- the step's update of the counter as a map of the 8 counter values, digit c (3 bits) = the value after the step
mapped as (
    select
        *,
        (
            {%- for c in range(8) %}
            (cast(case calls
                when 1 then {{ ticks(c, 1) }}
                when 2 then {{ ticks(c, 2) }}
                else {{ ticks(c, 3) }}
            end as bigint) << {{ 3 * c }}){% if not loop.last %} +{% endif %}
            {%- endfor %}
        ) as m,
    from intervals
),

-- the maps alone, for the scan's passes (each window pass reads these narrow rows only)
maps_0 as (
    select log_id, side, unum, step_no, m,
    from mapped
),
{%- for j in range(passes) %}

-- the composed map of the last {{ radix }}^{{ j + 1 }} steps: this block's map after the {{ radix - 1 }} blocks of
-- {{ radix }}^{{ j }} steps before it (e1 the latest; NULL before the player's first step), one sort for them all
lagged_{{ j }} as (
    select
        *,
        {%- for n in range(1, radix) %}
        lag(m, {{ n * radix ** j }}) over w as e{{ n }},
        {%- endfor %}
    from maps_{{ j }}
    window w as (partition by log_id, side, unum order by step_no)
),

maps_{{ j + 1 }} as (
    select
        * exclude ({% for n in range(1, radix) %}e{{ n }}, {% endfor %}m),
        case
            when e1 is null then m
            {%- for n in range(1, radix) %}
            {% if n < radix - 1 %}when e{{ n + 1 }} is null then{% else %}else{% endif %}
            {%- for s in range(8) %}
                ({{ digit('m', composed(1, n, s)) }} << {{ 3 * s }}){% if not loop.last %} +{% endif %}
            {%- endfor %}
            {%- endfor %}
        end as m,
    from lagged_{{ j }}
),
{%- endfor %}

-- the counter before each step: after the composed map of every step before it
before as (
    select
        log_id,
        side,
        unum,
        step_no,
        coalesce(lag(m & 7) over (partition by log_id, side, unum order by step_no), 0) as before,
    from maps_{{ passes }}
),

counters as (
    select i.*, b.before,
    from intervals as i
    inner join before as b using (log_id, side, unum, step_no)
),

sent as (
    select
        *,
        cast({{ tick('before') }} = 0 as integer)
        + case when calls >= 2 then cast({{ ticks('before', 2) }} = 0 as integer) else 0 end
        + case when calls >= 3 then cast({{ ticks('before', 3) }} = 0 as integer) else 0 end as visuals,
    from counters
),

final as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        step_no,
        case when synch then 'synch' else 'async' end as sensor,
        view_mode,
        view_quality,
        send_interval,
        visuals,
    from sent
    where visuals > 0
        and (counted <= {{ 2 ** levels }} or error('see_event: more than {{ 2 ** levels }} steps for one player; raise perception.see.doubling_levels'))
)

select * from final
