-- action_target: one row per executed command of an action listed in the domain's [actions]: who, when (the show it was decided on and the show it was executed into) and its parameters raw, mirrored and cyclic.
-- build: table, incremental by log_id
{#- Shared by the *_dataset views. A command logged at (T, s) is decided on show (T, s) (the last show at or before
    it, executed_action.decided_*) and executed into the next show (exec_*). Parameters: a flag read from arg becomes
    1.0 / 0.0, an omitted parameter takes its domain default; angle parameters get _mirror, _sign, _sin and _cos
    (NULL for an action whose parameter is not an angle). #}
{%- set actions = domain.actions | dictsort %}
with

executed_action as (select * from {{ ref('executed_action') }}),
agent_state as (select * from {{ ref('agent_state') }}),

commands as (
    select
        e.log_id,
        e.decided_cycle as cycle,
        e.decided_stopped as stopped,
        e.side,
        e.unum,
        e.team,
        e.action,
        e.line_no,
        e.cmd_index,
        e.exec_cycle,
        e.exec_stopped,
        {%- for slot in ['p1', 'p2'] %}
        case e.action
            {%- for name, spec in actions %}
            {%- for p in spec.params if p.name == slot %}
            {%- if p.column == 'arg' %}
            when '{{ name }}' then case
                when lower(e.arg) in ({% for f in p.flag %}'{{ f | lower }}'{{ ', ' if not loop.last }}{% endfor %}) then 1.0
                else {{ p.get('default', 0.0) }}
            end
            {%- elif p.default is defined %}
            when '{{ name }}' then coalesce(e.{{ p.column }}, {{ p.default }})
            {%- else %}
            when '{{ name }}' then e.{{ p.column }}
            {%- endif %}
            {%- endfor %}
            {%- endfor %}
        end as {{ slot }},
        case e.action
            {%- for name, spec in actions %}
            {%- for p in spec.params if p.name == slot and p.angle %}
            when '{{ name }}' then true
            {%- endfor %}
            {%- endfor %}
            else false
        end as {{ slot }}_is_angle,
        {%- endfor %}
    from executed_action as e
    where e.executed
        and e.action in ({% for name, spec in actions %}'{{ name }}'{{ ', ' if not loop.last }}{% endfor %})
),

wrapped as (
    select
        *,
        case when p1_is_angle then p1 - 360.0 * floor((p1 + 180.0) / 360.0) end as p1_wrapped,
        case when p2_is_angle then p2 - 360.0 * floor((p2 + 180.0) / 360.0) end as p2_wrapped,
    from commands
),

final as (
    select
        w.log_id,
        w.cycle,
        w.stopped,
        w.side,
        w.unum,
        w.team,
        a.is_goalie,
        w.action,
        w.line_no,
        w.cmd_index,
        w.exec_cycle,
        w.exec_stopped,
        {%- for slot in ['p1', 'p2'] %}
        w.{{ slot }},
        -- mirror (thesis 4.3): [-180, 0) folds onto (0, 180]; the sign keeps the side, angle = sign * mirror
        abs(w.{{ slot }}_wrapped) as {{ slot }}_mirror,
        case when w.{{ slot }}_wrapped < 0 then -1 when w.{{ slot }}_wrapped >= 0 then 1 end as {{ slot }}_sign,
        sin(radians(w.{{ slot }}_wrapped)) as {{ slot }}_sin,
        cos(radians(w.{{ slot }}_wrapped)) as {{ slot }}_cos,
        {%- endfor %}
    from wrapped as w
    inner join agent_state as a using (log_id, cycle, stopped, side, unum)
)

select * from final
