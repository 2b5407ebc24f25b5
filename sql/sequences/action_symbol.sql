-- action_symbol: one row per executed body command (and turn_neck) of a player, in log order within its play segment, with its symbol and every parameter's label at every level of its scale.
-- build: table, incremental by log_id
-- The commands, their parameters and the levels are the domain file's [symbols] and [taxonomy.scales] (thesis 7.1: kick#70#30 is a kick at power 70 to 30 degrees).
-- A parameter's value is first binned at its scale's finest level (b: clamped or wrapped, floored at the resolution and at every
-- coarser boundary); level 1 is the class of that bin, every later level a function of the label below, so the levels nest.
-- A play segment ends at every referee line of the rcl (each playmode change writes one), so no sequence runs across a stoppage; a log without referee lines uses the rcg's playmode changes.
-- Commands the server did not execute are left out, and so are commands whose execution the rcg cannot show (executed
-- is NULL in a match with an rcg: those logged after its last show, with no next show to carry them). Only a match
-- without a game record (no rcg, no shows: executed is NULL for every command) keeps every logged command.
-- A command that lacks a parameter without a default has no symbol and is left out.
{%- set s = domain.symbols_sql %}
{%- import 'macros/symbols.sql' as symbols %}
{%- macro bin_of(slot) -%}
    case action
        {%- for a in s.actions if a.params | length > slot %}
        when {{ a.literal }} then {{ a.params[slot].bin }}
        {%- endfor %}
    end
{%- endmacro %}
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

command_logged as (
    select
        *,
        count(executed) over (partition by log_id) as known_executions,
    from executed_action
    where action in ({{ s.actions | map(attribute='literal') | join(', ') }})
),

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
    from command_logged
    where executed or (executed is null and known_executions = 0)  -- NULL counts as executed only without an rcg
),

-- commands, referee lines and rcg playmode changes in one stream per log; a command's segment is the number of
-- referee lines before it in the rcl, or (for a log without referee lines) of playmode changes up to its cycle
boundary_stream as (
    select
        log_id,
        cycle,
        line_no,
        -1 as cmd_index,
        1 as is_referee,
        0 as is_playmode,
        false as is_command,
    from referee_event
    union all
    select
        log_id,
        cycle,
        line_no,
        -1 as cmd_index,
        0 as is_referee,
        1 as is_playmode,
        false as is_command,
    from team_event
    where kind = 'playmode'
    union all
    select
        log_id,
        cycle,
        line_no,
        cmd_index,
        0 as is_referee,
        0 as is_playmode,
        true as is_command,
    from command
),

segment_count as (
    select
        log_id,
        line_no,
        cmd_index,
        sum(is_referee) over (
            partition by log_id order by line_no, cmd_index rows between unbounded preceding and current row
        ) as referee_segment,
        sum(is_playmode) over (
            partition by log_id order by cycle, is_command, line_no, cmd_index
            rows between unbounded preceding and current row
        ) as playmode_segment,
    from boundary_stream
),

log_with_referee as (
    select distinct log_id from referee_event
),

segmented as (
    select
        c.*,
        case when h.log_id is not null then n.referee_segment else n.playmode_segment end as segment_id,
    from command as c
    inner join segment_count as n  -- boundaries have cmd_index -1, so only the command's own row matches
        on n.log_id = c.log_id and n.line_no = c.line_no and n.cmd_index = c.cmd_index
    left join log_with_referee as h on h.log_id = c.log_id
),

-- the complete commands (every parameter without a default given), numbered in their sequence before any label
-- is made: the window then sorts numbers, not lists of labels
valued as (
    select
        *,
        {% if s.n_slots > 0 %}{{ value_of(0) }}{% else %}null::double{% endif %} as v1,
        {% if s.n_slots > 1 %}{{ value_of(1) }}{% else %}null::double{% endif %} as v2,
    from segmented
),

sequenced as (
    select
        *,
        row_number() over (
            partition by log_id, side, unum, segment_id order by line_no, cmd_index
        ) as seq_no,
        count(*) over (partition by log_id, side, unum, segment_id) as sequence_length,
    from valued
    where (n_params < 1 or v1 is not null)
        and (n_params < 2 or v2 is not null)
),

first_value as (
    select
        *,
        v1 as v,
    from sequenced
),

first_binned as (
    select
        *,
        {% if s.n_slots > 0 %}{{ bin_of(0) }}{% else %}null::double{% endif %} as b,
    from first_value
),

first_labelled as (
    select
        * exclude (v, b),
        {% if s.n_slots > 0 %}{{ levels_of(0) }}{% else %}null::varchar[]{% endif %} as p1_levels,
    from first_binned
),

second_value as (
    select
        *,
        v2 as v,
    from first_labelled
),

second_binned as (
    select
        *,
        {% if s.n_slots > 1 %}{{ bin_of(1) }}{% else %}null::double{% endif %} as b,
    from second_value
),

second_labelled as (
    select
        * exclude (v, b),
        {% if s.n_slots > 1 %}{{ levels_of(1) }}{% else %}null::varchar[]{% endif %} as p2_levels,
    from second_binned
),

final as (
    select
        log_id,
        team,
        side,
        unum,
        segment_id,
        seq_no,
        sequence_length,
        line_no,
        cmd_index,
        cycle,
        stopped,
        action,
        p1,
        p2,
        {{ symbols.symbol(s.separator, 1, 1) }} as symbol,
        p1_levels,
        p2_levels,
    from second_labelled
)

select * from final
