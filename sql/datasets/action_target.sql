-- action_target: one row per executed command of a learned action (an [actions.<name>] table with a learning table): who, when (the show it was decided on and the show it was executed into) and its parameters raw, mirrored and cyclic.
-- build: table, incremental by log_id
{#- Shared by the *_dataset views. A command logged at (T, s) is decided on show (T, s) (the last show at or before
    it, executed_action.decided_*) and executed into the next show (exec_*). Parameters: a flag read from arg becomes
    1.0 / 0.0, an omitted parameter takes its domain default; angle parameters get _mirror, _sign, _sin and _cos
    (NULL for an action whose parameter is not an angle). #}
{%- import 'macros/angles.sql' as angles %}
{%- set actions = domain.actions | dictsort | selectattr('1.learning', 'defined') | list %}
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
        {%- for slot in ['p1', 'p2'] %}
        case when {{ slot }}_is_angle then {% call angles.wrap180() %}{{ slot }}{% endcall %} end as {{ slot }}_wrapped,
        {%- endfor %}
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
        {% call angles.mirror(slot) %}w.{{ slot }}_wrapped{% endcall %},
        {% call angles.sin_cos(slot) %}w.{{ slot }}_wrapped{% endcall %},
        {%- endfor %}
    from wrapped as w
    inner join agent_state as a using (log_id, cycle, stopped, side, unum)
)

select * from final
