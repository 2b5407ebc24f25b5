-- action_symbol: one row per executed body command (and turn_neck) of a player, in log order within its play segment, with its symbol and every parameter's label at every level of its scale.
-- The commands, their parameters and the levels are the domain file's [symbols] and [taxonomy.scales] (thesis 7.1: kick#70#30 is a kick at power 70 to 30 degrees).
-- A play segment ends at every referee line of the rcl (each playmode change writes one), so no sequence runs across a stoppage; a log without referee lines uses the rcg's playmode changes.
-- Commands the server did not execute are left out; when the match has no rcg (executed is NULL) every logged command is kept.
-- A command that lacks a parameter without a default has no symbol and is left out.
{%- set s = domain.symbols_sql %}
{%- macro value_of(slot) -%}
    case action
        {%- for a in s.actions if a.params | length > slot %}
        when {{ a.literal }} then {{ a.params[slot].value }}
        {%- endfor %}
    end
{%- endmacro %}
{%- macro levels_of(slot) -%}
    case action
        {%- for a in s.actions if a.params | length > slot %}
        when {{ a.literal }} then [{{ a.params[slot].levels | join(', ') }}]
        {%- endfor %}
    end
{%- endmacro %}
with

executed_action as (select * from {{ ref('executed_action') }}),
referee_event as (select * from {{ ref('referee_event') }}),
team_event as (select * from {{ ref('team_event') }}),

command as (
    select
        log_id,
        line_no,
        cmd_index,
        cycle,
        stopped,
        team,
        side,
        unum,
        action,
        p1,
        p2,
        case action
            {%- for a in s.actions %}
            when {{ a.literal }} then {{ a.params | length }}
            {%- endfor %}
        end as n_params,
    from executed_action
    where action in ({{ s.actions | map(attribute='literal') | join(', ') }})
        and coalesce(executed, true)
),

-- commands and referee lines in rcl line order: a command's segment is the number of referee lines before it
referee_stream as (
    select
        log_id,
        line_no,
        -1 as cmd_index,
        false as is_command,
    from referee_event
    union all
    select
        log_id,
        line_no,
        cmd_index,
        true as is_command,
    from command
),

referee_segment as (
    select
        log_id,
        line_no,
        cmd_index,
        is_command,
        sum(case when is_command then 0 else 1 end) over (
            partition by log_id order by line_no, cmd_index rows between unbounded preceding and current row
        ) as segment_no,
    from referee_stream
),

-- the same over the rcg's playmode changes, by cycle (a change at cycle c holds for the commands of cycle c)
playmode_stream as (
    select
        log_id,
        cycle,
        line_no,
        -1 as cmd_index,
        false as is_command,
    from team_event
    where kind = 'playmode'
    union all
    select
        log_id,
        cycle,
        line_no,
        cmd_index,
        true as is_command,
    from command
),

playmode_segment as (
    select
        log_id,
        line_no,
        cmd_index,
        is_command,
        sum(case when is_command then 0 else 1 end) over (
            partition by log_id order by cycle, is_command, line_no, cmd_index
            rows between unbounded preceding and current row
        ) as segment_no,
    from playmode_stream
),

log_with_referee as (
    select distinct log_id from referee_event
),

segmented as (
    select
        c.*,
        case when h.log_id is not null then r.segment_no else p.segment_no end as segment_id,
    from command as c
    inner join referee_segment as r
        on r.log_id = c.log_id and r.line_no = c.line_no and r.cmd_index = c.cmd_index and r.is_command
    inner join playmode_segment as p
        on p.log_id = c.log_id and p.line_no = c.line_no and p.cmd_index = c.cmd_index and p.is_command
    left join log_with_referee as h on h.log_id = c.log_id
),

first_value as (
    select
        *,
        {% if s.n_slots > 0 %}{{ value_of(0) }}{% else %}null::double{% endif %} as v,
    from segmented
),

first_labelled as (
    select
        * exclude (v),
        v as v1,
        {% if s.n_slots > 0 %}{{ levels_of(0) }}{% else %}null::varchar[]{% endif %} as p1_levels,
    from first_value
),

second_value as (
    select
        *,
        {% if s.n_slots > 1 %}{{ value_of(1) }}{% else %}null::double{% endif %} as v,
    from first_labelled
),

second_labelled as (
    select
        * exclude (v),
        v as v2,
        {% if s.n_slots > 1 %}{{ levels_of(1) }}{% else %}null::varchar[]{% endif %} as p2_levels,
    from second_value
),

complete as (
    select *
    from second_labelled
    where (n_params < 1 or v1 is not null)
        and (n_params < 2 or v2 is not null)
),

final as (
    select
        log_id,
        team,
        side,
        unum,
        segment_id,
        row_number() over (
            partition by log_id, side, unum, segment_id order by line_no, cmd_index
        ) as seq_no,
        count(*) over (partition by log_id, side, unum, segment_id) as sequence_length,
        line_no,
        cmd_index,
        cycle,
        stopped,
        action,
        p1,
        p2,
        action
            || coalesce({{ s.separator }} || p1_levels[1], '')
            || coalesce({{ s.separator }} || p2_levels[1], '') as symbol,
        p1_levels,
        p2_levels,
    from complete
)

select * from final
